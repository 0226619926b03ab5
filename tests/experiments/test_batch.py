"""Batch jobs: one run without Ray, a small experiment through real local Ray, resume, workers."""
import dataclasses

import numpy as np
import pytest

from experiments import store
from experiments.jobs import batch
from experiments.config import ExperimentConfig, validate
from experiments.seeds import run_seed

CFG = validate(ExperimentConfig(name="tiny", agents=("brownian", "N3", "N3+N7"), runs=3, steps=1500, seed=7))


def _arrays(out):
    """{relative path: (reward bytes, seed, good, bad, resets)} of every run file under out."""
    res = {}
    for agent in store.list_agents(out):
        for i in store.list_runs(out, agent):
            d = store.load_run(store.run_path(out, agent, i))
            res[f"{agent}/run_{i}"] = (d["reward"].tobytes(), d["seed"], d["good"], d["bad"], d["resets"])
    return res


def test_execute_run_without_ray(tmp_path):
    rc = CFG.run_config("N3")
    seed = run_seed(CFG.seed, "N3", 0)
    meta = batch.execute_run(rc, 0, seed, tmp_path)
    d = store.load_run(tmp_path / "N3" / "run_0.npz")
    assert d["reward"].shape == (1500,) and d["seed"] == seed
    assert meta["total"] == int(d["reward"].sum()) and meta["agent"] == "N3"
    mtime = (tmp_path / "N3" / "run_0.npz").stat().st_mtime_ns
    assert batch.execute_run(rc, 0, seed, tmp_path) == meta  # idempotent: not run again
    assert (tmp_path / "N3" / "run_0.npz").stat().st_mtime_ns == mtime
    from experiments.jobs.run import run
    ref = run(rc.game_params(), rc.agent_config(), rc.steps, seed)
    assert np.array_equal(ref.reward, d["reward"])


def test_plan_orders_costliest_first_and_groups_short_runs(tmp_path):
    cfg = dataclasses.replace(CFG, agents=("N3", "N90"), runs=20, steps=150_000)
    tasks, skipped = batch.plan(cfg, tmp_path)
    assert skipped == 0 and tasks[0].agent == "N90" and len(tasks[0].runs) == 1
    assert sorted(i for t in tasks if t.agent == "N3" for i in t.runs) == list(range(20))
    assert any(len(t.runs) > 1 for t in tasks if t.agent == "N3")
    assert tasks[0].memory > 8100 ** 2 * 16


def test_small_experiment_end_to_end(ray_session, tmp_path, capsys):
    out = tmp_path / "full"
    outcome = batch.run_experiment(CFG, out, progress=False)
    assert (outcome.done, outcome.skipped, outcome.failed) == (9, 0, {})
    files = _arrays(out)
    assert sorted(files) == sorted(f"{a}/run_{i}" for a in CFG.agents for i in range(3))
    assert store.read_manifest(out)["config"]["steps"] == 1500
    rows = batch.summarize(out)
    assert [r["agent"] for r in rows] == list(CFG.agents) and all(r["runs"] == 3 for r in rows)
    assert batch.report_outcome(outcome, CFG) == 0
    text = capsys.readouterr().out
    assert "N3+N7" in text and "95% CI" in text

    # interrupted (a subset of agents and runs, one run file truncated) then resumed == uninterrupted
    part = tmp_path / "part"
    batch.run_experiment(dataclasses.replace(CFG, agents=("N3+N7",), runs=2), part, progress=False)
    p = store.run_path(part, "N3+N7", 1)
    p.write_bytes(p.read_bytes()[:100])
    resumed = batch.run_experiment(CFG, part, progress=False)
    assert (resumed.done, resumed.skipped) == (8, 1)
    assert _arrays(part) == files
    again = batch.run_experiment(CFG, part, progress=False)
    assert (again.done, again.skipped) == (0, 9)

    # one run in flight at a time == two
    one = tmp_path / "one"
    batch.run_experiment(CFG, one, workers=1, progress=False, min_task_seconds=0)
    assert _arrays(one) == files


def test_failed_run_is_named(ray_session, tmp_path):
    cfg = dataclasses.replace(CFG, agents=("N3",), runs=2)
    store.prepare_dir(tmp_path, cfg)
    (tmp_path / "N3").write_text("not a directory")  # every write of an N3 run fails
    outcome = batch.run_experiment(cfg, tmp_path, progress=False)
    assert sorted(outcome.failed) == ["N3/run_0", "N3/run_1"]
    assert all("Error" in e for e in outcome.failed.values())
    assert batch.report_outcome(outcome, cfg) == 1


def test_different_config_refused_before_ray(tmp_path, monkeypatch):
    store.prepare_dir(tmp_path, CFG)
    monkeypatch.setattr(batch, "init_ray", lambda *a, **k: pytest.fail("Ray started"))
    with pytest.raises(ValueError, match="steps: 1500 -> 99"):
        batch.run_experiment(dataclasses.replace(CFG, steps=99), tmp_path, progress=False)
