"""Session set-up shared by every test directory."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session", autouse=True)
def _compile_later_kernels_on_the_other_core():
    """Fill numba's cache for the kernels later test files need, in a second process
    (tests/_warm_kernels.py), while the first tests run; wait for it at the end so that no
    process outlives the session. Its failure fails nothing: the tests compile on their own."""
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0", MPLBACKEND="Agg")
    # -P: the script's folder (tests/, which holds a tests/envs) is not put on sys.path
    proc = subprocess.Popen([sys.executable, "-P", str(ROOT / "tests" / "_warm_kernels.py")], cwd=ROOT,
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    yield
    try:
        proc.wait(timeout=120)
    except subprocess.TimeoutExpired:
        proc.kill()
