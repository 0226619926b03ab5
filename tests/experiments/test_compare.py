"""horde compare: a difference judged by its own bootstrap CI, paired when the seeds agree."""
import numpy as np
import pytest

from experiments import store
from experiments.analysis import compare as C
from experiments.cli import main
from experiments.config import ExperimentConfig
from experiments.seeds import run_seed


def _write(out, agent, rewards, experiment_seed=0):
    store.prepare_dir(out, ExperimentConfig(name="t", agents=(agent,), runs=len(rewards),
                                            steps=rewards.shape[1], seed=experiment_seed))
    for i, r in enumerate(rewards):
        store.write_run(out, agent, i, reward=r.astype(np.int8), good=0, bad=0, resets=0,
                        seed=run_seed(experiment_seed, agent, i), seconds=0.0)


def test_paired_when_the_seeds_agree_and_the_verdict_is_the_difference_ci(tmp_path):
    rng = np.random.Generator(np.random.PCG64(0))
    base = (rng.random((12, 40_000)) < 0.01).astype(np.int8)  # runs that differ a lot
    more = base.copy()
    more[:, ::500] = 1  # +80 per run, on top of each run's own level
    _write(tmp_path / "p0", "N7", base)
    _write(tmp_path / "p1", "N7", more)
    _write(tmp_path / "other", "N7", more[::-1], 5)  # other seeds: unpaired
    a, b, c = (C.load_side(f"{tmp_path / d}:N7") for d in ("p1", "p0", "other"))
    r = C.compare(a, b)
    assert r["paired"] and r["verdict"] == "a > b"
    d, lo, hi = r["difference"]
    assert d == pytest.approx(more.sum() / 12 - base.sum() / 12) and lo > 0
    u = C.compare(c, b)
    assert not u["paired"] and u["difference"][0] == pytest.approx(d)
    assert u["difference"][2] - u["difference"][1] > hi - lo  # pairing narrows the interval
    e = C.compare(b, b, "first10k")
    assert e["difference"] == (0.0, 0.0, 0.0) and e["verdict"] == "no difference measurable"
    assert C.goal(2.1, 2.5, 2.0) == "met" and C.goal(1.9, 2.5, 2.0) == "inconclusive"
    assert C.goal(1.2, 1.9, 2.0) == "not met"
    assert C.measure(base, "final").shape == (12,)
    assert C.measure(more, "window:0:1000").tolist() == more[:, :1000].sum(axis=1).tolist()
    with pytest.raises(ValueError, match="START < STOP"):
        C.measure(base, "window:5:5")
    with pytest.raises(ValueError, match="fewer than 30,000"):
        C.measure(base[:, :20_000], "first30k")


def test_cli(tmp_path, capsys):
    rng = np.random.Generator(np.random.PCG64(1))
    _write(tmp_path / "x", "N3", (rng.random((5, 12_000)) < 0.02).astype(np.int8))
    assert main(["compare", f"{tmp_path / 'x'}:N3", f"{tmp_path / 'x'}:N3", "--measure", "total",
                 "--measure", "first10k", "--ratio-goal", "1"]) == 0
    out = capsys.readouterr().out
    assert "a - b = 0 [0, 0] (paired bootstrap" in out and "goal a / b >= 1: met" in out
    assert main(["compare", f"{tmp_path / 'x'}:N3", f"{tmp_path / 'x'}:N3", "--window",
                 "2000:4000"]) == 0
    assert "reward in steps [2,000, 4,000)" in capsys.readouterr().out
    assert main(["compare", "nowhere:N3", f"{tmp_path / 'x'}:N3"]) == 2
    assert "not a results directory" in capsys.readouterr().err


def test_recovery_of_a_swapped_run_against_its_control(tmp_path, capsys):
    T, S = 20_000, 8_000
    ctl = np.zeros((4, T), np.int8)
    ctl[:, ::50] = 1
    sw = ctl.copy()
    sw[:, S:S + 2000] = 0  # nothing for 2,000 steps after the swap
    _write(tmp_path / "s", "N7", sw)
    _write(tmp_path / "c", "N7", ctl)
    _write(tmp_path / "o", "N7", ctl, 3)
    r = C.recovery_of(C.load_side(f"{tmp_path / 's'}:N7"), C.load_side(f"{tmp_path / 'c'}:N7"), S)
    assert r["recovery"] == (1460.0, 1460.0, 1460.0)  # at most 10 of 100 hits lost: t >= 1,451
    with pytest.raises(ValueError, match="did not play the same seeds"):
        C.recovery_of(C.load_side(f"{tmp_path / 's'}:N7"), C.load_side(f"{tmp_path / 'o'}:N7"), S)
    assert main(["compare", f"{tmp_path / 's'}:N7", f"{tmp_path / 'c'}:N7", "--recovery",
                 str(S)]) == 0
    assert "1,460 [1,460, 1,460] (paired bootstrap)" in capsys.readouterr().out
