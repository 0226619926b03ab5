"""Is ``import envs`` / ``import horde`` this project's package, or a folder of the same name?

The repository's top-level packages have generic names (``envs``, ``horde``,
``experiments``), so a folder of that name that Python finds first — one in the
current directory under ``python -m`` / ``python -c`` / Jupyter, or on
PYTHONPATH — takes the name.  A folder with ``__init__.py`` always wins; an
empty one wins too under an editable install (setuptools' editable finder is
consulted after the current directory's namespace packages).  Then
``import envs`` registers nothing and ``gymnasium.make("horde/WaterWorld-v0")``
fails with "Namespace horde not found".  :func:`shadowed` finds this without
importing anything (``importlib.util.find_spec``) and says which folder took
which name; the ``horde`` CLI refuses to start with that message.
"""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
"""The folder that holds this project's ``horde/``, ``envs/`` and ``experiments/``."""

CHECKED = ("horde", "envs")
"""Names whose package's own ``__init__`` matters (``envs`` registers the envs); a
shadowed ``experiments`` cannot reach this code at all."""


def _where(name: str):
    """(``__init__.py`` or None, search locations) of what ``import name`` gives, without importing it."""
    mod = sys.modules.get(name)
    if mod is not None:
        return getattr(mod, "__file__", None), list(getattr(mod, "__path__", []) or [])
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        spec = None
    if spec is None:
        return None, []
    origin = spec.origin if spec.has_location else None
    return origin, list(spec.submodule_search_locations or [])


def shadowed(names: tuple[str, ...] = CHECKED, root: Path = ROOT) -> list[str]:
    """One message per name in ``names`` that does not import this project's package (under ``root``)."""
    problems = []
    for name in names:
        origin, locations = _where(name)
        mine = root / name / "__init__.py"
        if origin is not None and Path(origin).resolve() == mine.resolve():
            continue
        if origin is None and not locations:
            what = "nothing (no such module)"
        elif origin is None:
            what = f"the folder {', '.join(map(str, locations))} (no __init__.py: a namespace package)"
        else:
            what = f"{Path(origin).parent}"
        problems.append(
            f"`import {name}` gives {what}, not this project's {name} package ({mine.parent}): a folder "
            f"named {name}/ earlier on sys.path (the current directory, PYTHONPATH) takes the name; "
            f"run from another directory or rename that folder")
    return problems


if __name__ == "__main__":  # pragma: no cover - `python -m experiments.shadowing`
    found = shadowed()
    print("\n".join(found) if found else f"horde, envs: this project's packages ({ROOT})")
    sys.exit(1 if found else 0)
