"""Can a window open here? ``--render human`` asks before it plays a single step.

Without a display a matplotlib window never appears: matplotlib falls back to a
backend that draws into memory (Agg), the env still renders every frame, and the
command crawls at a few steps per second with nothing on the screen.  So the commands
that offer ``--render human`` (``horde play``, ``horde pettingzoo``) refuse, in one
line, where no window can open: on Linux and the BSDs when neither ``DISPLAY`` nor
``WAYLAND_DISPLAY`` is set, and anywhere when matplotlib's backend is one that
draws no window (``MPLBACKEND=Agg``, ``pdf``, ...).
"""
from __future__ import annotations

import os
import sys
from typing import Mapping

NON_INTERACTIVE = ("agg", "cairo", "pdf", "pgf", "ps", "svg", "template")
"""matplotlib's built-in backends that draw into files or memory, never a window."""


def _configured_backend() -> str:
    """The backend matplotlib was told to use (MPLBACKEND or matplotlibrc), ``""`` if it picks one itself."""
    import matplotlib

    backend = matplotlib.rcParams._get_backend_or_none() if hasattr(matplotlib.rcParams, "_get_backend_or_none") \
        else matplotlib.rcParams.get("backend")
    return str(backend or "")


def window_problem(environ: Mapping[str, str] | None = None, platform: str | None = None,
                   backend: str | None = None) -> str | None:
    """Why no window can open here (one clause), or None if one can."""
    environ = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if platform.startswith(("linux", "freebsd", "openbsd", "netbsd")) and \
            not environ.get("DISPLAY") and not environ.get("WAYLAND_DISPLAY"):
        return "no display here (neither DISPLAY nor WAYLAND_DISPLAY is set)"
    backend = environ.get("MPLBACKEND") or (_configured_backend() if backend is None else backend)
    if backend.lower() in NON_INTERACTIVE:
        return f"matplotlib's backend is {backend}, which draws no window"
    return None


def require_window(render_mode: str | None) -> None:
    """ValueError (one line) if ``render_mode`` is ``human`` and no window can open here."""
    if render_mode != "human":
        return
    why = window_problem()
    if why:
        raise ValueError(f"--render human: {why}; run where a display is (or over ssh -X), set MPLBACKEND "
                         f"to a window backend such as TkAgg or QtAgg, or leave --render out")
