"""A folder named envs/ (or horde/) that Python finds first: the CLI names it instead of failing obscurely."""
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from experiments import shadowing

ROOT = Path(shadowing.__file__).resolve().parents[1]


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT), RAY_USAGE_STATS_ENABLED="0")


def test_this_checkout_is_not_shadowed():
    assert shadowing.shadowed() == []


def test_cli_refuses_to_start_naming_the_folder_that_took_envs(tmp_path):
    """An RL project's own envs/ package in the working directory: `python -m experiments.cli` says so."""
    (tmp_path / "envs").mkdir()
    (tmp_path / "envs" / "__init__.py").write_text("")
    p = subprocess.run([sys.executable, "-m", "experiments.cli", "report", "x"], cwd=tmp_path,
                       capture_output=True, text=True, env=_env(), timeout=60)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("horde: error: `import envs` gives "), p.stderr
    assert str(tmp_path / "envs") in lines[0] and str(ROOT / "envs") in lines[0]


def test_an_empty_envs_folder_under_an_editable_install_is_named(tmp_path):
    """The reported case: an empty envs/ in the working directory, the project installed editable.

    setuptools' editable finder is consulted after the folders on sys.path, so the empty folder
    becomes a namespace package `envs`, nothing registers horde/WaterWorld-v0 and gymnasium says
    only "Namespace horde not found". Simulated here with a finder of the same kind.
    """
    (tmp_path / "envs").mkdir()
    code = textwrap.dedent(f"""
        import importlib.machinery, sys
        root = {str(ROOT)!r}
        sys.path[:] = [{str(tmp_path)!r}] + [p for p in sys.path if p not in ("", root)]

        class Editable:  # like setuptools' __editable__ finder: our packages, found after sys.path
            @classmethod
            def find_spec(cls, name, path=None, target=None):
                if name.partition(".")[0] in ("horde", "envs", "experiments"):
                    return importlib.machinery.PathFinder.find_spec(name, path or [root])

        i = sys.meta_path.index(importlib.machinery.PathFinder)
        sys.meta_path.insert(i + 1, Editable)
        import envs, gymnasium
        try:
            gymnasium.make("horde/WaterWorld-v0")
        except gymnasium.error.NamespaceNotFound:
            print("NamespaceNotFound")
        from experiments import shadowing
        assert shadowing.__file__.startswith(root), shadowing.__file__
        print("\\n".join(shadowing.shadowed()))
        from experiments import cli
        sys.exit(cli.main(["report", "x"]))
        """)
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                       env=_env(), timeout=60)
    assert p.returncode == 2, p.stderr
    out = p.stdout.splitlines()
    assert out[0] == "NamespaceNotFound"  # the bug as a user meets it
    assert out[1].startswith(f"`import envs` gives the folder {tmp_path / 'envs'} (no __init__.py")
    assert p.stderr.strip().startswith("horde: error: `import envs` gives the folder"), p.stderr
