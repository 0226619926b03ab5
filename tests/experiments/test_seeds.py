"""Run seeds depend only on (experiment seed, agent, run index)."""
import subprocess
import sys

from experiments.seeds import run_seed


def test_seed_is_a_pure_function():
    assert run_seed(0, "N7", 3) == run_seed(0, "N7", 3)
    seeds = {run_seed(s, a, i) for s in (0, 1) for a in ("N3", "N7", "brownian") for i in range(20)}
    assert len(seeds) == 2 * 3 * 20
    assert all(0 <= s < 2 ** 63 for s in seeds)


def test_seed_is_stable_across_processes():
    code = "from experiments.seeds import run_seed; print(run_seed(5, 'N3+N7+N23', 17))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={"PYTHONHASHSEED": "123"}).stdout
    assert int(out) == run_seed(5, "N3+N7+N23", 17)
