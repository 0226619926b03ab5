"""The layering of the packages, read from the source: every import, also those inside functions.

horde/ (the method) imports no env, no experiment, no env library and no Ray;
experiments/analysis/ imports no job (experiments/jobs/); the modality base module imports
none of its members; horde's own modules import each other without a cycle.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

RULES = [
    # (files, forbidden module prefixes, why)
    ("horde", ("envs", "experiments", "ray", "gymnasium", "pettingzoo", "minigrid", "mpe2",
               "pygame"), "the method knows no game, no experiment and no Ray"),
    ("experiments/analysis", ("experiments.jobs",),
     "the analysis reads results; what it shares with a job lives below the job"),
    ("horde/modalities/base.py", ("horde.modalities.place", "horde.modalities.object_vector",
                                  "horde.modalities.velocity", "horde.modalities.heading"),
     "the registry is filled by the package, not by the base module"),
]


def module_name(path: Path, root: Path = ROOT) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def imports(path: Path, root: Path = ROOT) -> list[tuple[int, str]]:
    """(line, module) of every import in the file, relative ones resolved; ``from a import b``
    gives ``a.b`` too (b may be a module)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    mod = module_name(path, root)
    package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out.append((node.lineno, target))
            out += [(node.lineno, f"{target}.{a.name}") for a in node.names if a.name != "*"]
    return out


def violations(files, forbidden, root: Path = ROOT) -> list[str]:
    found = []
    for path in files:
        for line, name in imports(path, root):
            if any(name == p or name.startswith(p + ".") for p in forbidden):
                found.append(f"{path.relative_to(root)}:{line} imports {name}")
    return found


def files_of(where: str) -> list[Path]:
    p = ROOT / where
    return [p] if p.is_file() else sorted(p.rglob("*.py"))


@pytest.mark.parametrize("where,forbidden,why", RULES, ids=[r[0] for r in RULES])
def test_no_forbidden_import(where, forbidden, why):
    files = files_of(where)
    assert files, f"no source under {where}"
    found = violations(files, forbidden)
    assert not found, f"{why}:\n" + "\n".join(found)


def test_the_reader_sees_imports_inside_functions_and_relative_ones(tmp_path):
    # the check can fail: a lazy import and a relative one are both found
    pkg = tmp_path / "horde" / "sub"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    bad = pkg / "bad.py"
    bad.write_text("import numpy\n\ndef f():\n    from envs.waterworld import GameParams\n"
                   "    from ..x import y\n")
    found = violations([bad], ("envs", "horde.x"), tmp_path)
    assert found == ["horde/sub/bad.py:4 imports envs.waterworld",
                     "horde/sub/bad.py:4 imports envs.waterworld.GameParams",
                     "horde/sub/bad.py:5 imports horde.x", "horde/sub/bad.py:5 imports horde.x.y"]


def test_horde_modules_import_each_other_without_a_cycle():
    files = files_of("horde")
    names = {module_name(p): p for p in files}
    graph = {}
    for mod, path in names.items():
        deps = set()
        for _, name in imports(path):
            while name and name not in names:
                name = name.rpartition(".")[0]
            if name and name != mod and not mod.startswith(name + "."):  # not its own package
                deps.add(name)
        graph[mod] = deps
    state, stack = {}, []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(d):] + [d]))
            if d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
