"""Sweeps: grid parsing and errors before Ray, one Ray job over all points, resume, refusal, the summary."""
import json
import shutil

import pytest

from experiments import cli, store
from experiments.analysis import report
from experiments.jobs import batch, sweep

GRID = [("alpha", (0.1, 0.3)), ("scale", ("area", "one"))]
AGENTS = ("N7", "N3+N7+N23")
POINTS = ["alpha=0.1,scale=area", "alpha=0.1,scale=one", "alpha=0.3,scale=area", "alpha=0.3,scale=one"]
ARGV = ["sweep", "--grid", "alpha=0.1,0.3", "--grid", "scale=area,one", "--agents", ",".join(AGENTS),
        "--runs", "2", "--steps", "2000", "--seed", "3", "--no-progress"]


@pytest.fixture
def main(monkeypatch):
    monkeypatch.setattr(cli, "COMMAND_MODULES", ["experiments.jobs.sweep", "experiments.analysis.report"])
    return cli.main


@pytest.fixture
def no_ray(monkeypatch):
    monkeypatch.setattr(batch, "init_ray", lambda *a, **k: pytest.fail("Ray was started"))


def _base(**kw):
    return sweep.build_base("multi-res", overrides=dict(dict(agents=AGENTS, runs=2, steps=2000, seed=3), **kw),
                            grid=GRID)


def _arrays(out):
    """{point/agent/run_i: (reward bytes, seed, good, bad, resets)}: every result array of every run file.

    The files themselves also hold the run's wall time (``seconds``) and zip
    timestamps, so a re-run file equals the original in these, not in every byte.
    """
    res = {}
    for p in sorted(d for d in out.iterdir() if (d / store.MANIFEST).is_file()):
        for agent in store.list_agents(p):
            for i in store.list_runs(p, agent):
                d = store.load_run(store.run_path(p, agent, i))
                res[f"{p.name}/{agent}/run_{i}"] = (d["reward"].tobytes(), d["seed"], d["good"], d["bad"],
                                                    d["resets"])
    return res


# --------------------------------------------------------------------------- grid and config
def test_parse_grid_types_defaults_and_names():
    assert sweep.parse_grid([]) == [("alpha", (0.03, 0.1, 0.3)), ("gamma", (0.9, 0.95)),
                                    ("scale", ("area", "n", "one"))]
    g = sweep.parse_grid(["alpha=.1, 0.30", "scale=AREA,one", "terminate=true,0", "num_creeps=4,8"])
    assert g == [("alpha", (0.1, 0.3)), ("scale", ("area", "one")), ("terminate", (True, False)),
                 ("num_creeps", (4, 8))]
    assert sweep.point_name({"alpha": 0.1, "terminate": False, "num_creeps": 4, "scale": "n"}) == \
        "alpha=0.1,terminate=false,num_creeps=4,scale=n"
    points = sweep.grid_points(_base(), sweep.parse_grid(["alpha=0.1,0.3", "scale=area,one"]))
    assert [p.name for p in points] == POINTS  # last key fastest
    assert points[1].cfg.alpha == 0.1 and points[1].cfg.scale == "one" and points[1].cfg.agents == AGENTS
    # default sweep: the 18 points, agents and runs
    base = sweep.build_base("multi-res", grid=sweep.parse_grid([]))
    assert (base.agents, base.runs, base.steps) == (("N3", "N7", "N23", "N3+N7+N23"), 20, 150_000)
    assert len(sweep.grid_points(base, sweep.parse_grid([]))) == 18


@pytest.mark.parametrize("items, words", [
    (["bogus=1,2"], ["'bogus' is not a grid key", "alpha"]),
    (["agents=N7"], ["'agents' is not a grid key", "--agents"]),
    (["seed=1,2"], ["'seed' is not a grid key"]),
    (["alpha=0.1,lots"], ["--grid alpha", "'lots'", "number"]),
    (["alpha"], ["--grid 'alpha'", "KEY=V1,V2"]),
    (["alpha="], ["empty value"]),
    (["alpha=0.1,,0.3"], ["empty value"]),
    (["alpha=0.1,0.10"], ["listed twice: 0.1"]),
    (["alpha=0.1", "alpha=0.3"], ["given twice"]),
    (["terminate=maybe"], ["terminate", "boolean"]),
])
def test_bad_grid_is_named(items, words):
    with pytest.raises(ValueError) as err:
        sweep.parse_grid(items)
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize("item, words", [
    ("alpha=0.1,2", ["--grid alpha=2.0", "(0, 1]"]),
    ("scale=area,bogus", ["--grid scale=bogus", "area, n, one"]),
    ("steps=0,10", ["--grid steps=0", "must be >= 1"]),
])
def test_bad_grid_value_is_named(item, words):
    with pytest.raises(ValueError) as err:
        sweep.grid_points(_base(), sweep.parse_grid([item]))
    for w in words:
        assert w in str(err.value)


def test_gridded_key_may_not_be_set_too():
    with pytest.raises(ValueError, match="alpha is both in --grid and in --set"):
        sweep.build_base("multi-res", set_items=["alpha=0.2"], grid=GRID)
    assert sweep.build_base("multi-res", set_items=["gamma=0.95"], grid=GRID).gamma == 0.95


@pytest.mark.parametrize("extra, words", [
    (["--grid", "bogus=1"], ["horde sweep: error", "'bogus' is not a grid key"]),
    (["--grid", "gamma=0.9,high"], ["--grid gamma", "'high'"]),
    (["--grid", "gamma=0.9,1.5"], ["--grid gamma=1.5", "[0, 1]"]),
    (["--agents", "N7,Q3"], ["unknown agent 'Q3'"]),
    (["--set", "alpha=0.2"], ["alpha is both in --grid and in --set"]),
    (["--workers", "0"], ["--workers=0"]),
])
def test_cli_errors_before_ray(main, no_ray, tmp_path, capsys, extra, words):
    rc = main(ARGV + ["--out", str(tmp_path / "s")] + extra)
    err = capsys.readouterr().err
    assert rc == 2, err
    for w in words:
        assert w in err
    assert not (tmp_path / "s").exists()  # nothing written either


def test_survival_counts():
    vs = ["holds", "holds (partial: N10 missing)", "does not hold", "inconclusive",
          "inconclusive (runs of different lengths: N7: 5, N3: 6)", "inconclusive (agents missing: N3)"]
    s = sweep.survival(vs)
    assert (s["points"], s["holds"], s["does_not_hold"], s["inconclusive"], s["missing"]) == (6, 2, 1, 2, 1)
    assert s["summary"] == "holds at 2 of 6 points (does not hold at 1, inconclusive at 2, agents missing at 1)"
    assert not s["survives"]
    assert sweep.survival(["holds"] * 3) == {"points": 3, "holds": 3, "does_not_hold": 0, "inconclusive": 0,
                                               "missing": 0, "survives": True,
                                               "summary": "holds at 3 of 3 points"}
    assert sweep.survival(["inconclusive (agents missing: N3)"] * 2, "N3")["summary"] == \
        "not in this sweep (needs N3)"


# --------------------------------------------------------------------------- through Ray
def test_sweep_end_to_end_resume_and_report(ray_session, main, tmp_path, capsys, monkeypatch):
    out = tmp_path / "s"
    starts = []
    real_init = batch.init_ray
    monkeypatch.setattr(batch, "init_ray", lambda *a, **k: starts.append(1) or real_init(*a, **k))
    assert main(ARGV + ["--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "sweep of 4 points: 16 runs done, 0 already on disk, 0 failed" in text
    assert "claim 5: holds at" in text and "claim 4: not in this sweep (needs N3, N23)" in text
    assert starts == [1]  # all points' runs in one Ray job

    # layout: one ordinary results directory per point, sweep.json beside them
    meta = sweep.read_sweep(out)
    assert meta["grid"] == [["alpha", [0.1, 0.3]], ["scale", ["area", "one"]]]
    assert [p["dir"] for p in meta["points"]] == POINTS
    assert "alpha" not in meta["base"] and meta["base"]["agents"] == list(AGENTS)
    for name in POINTS:
        cfg = store.manifest_config(out / name)
        assert (cfg.alpha, cfg.scale) == (float(name[6:9]), name.split("scale=")[1])
        assert [store.list_runs(out / name, a) for a in AGENTS] == [[0, 1], [0, 1]]
    files = _arrays(out)
    assert len(files) == 16
    # common random numbers: the same seeds at every point; a one-map agent ignores the map scale
    for agent in AGENTS:
        for i in (0, 1):
            assert len({files[f"{p}/{agent}/run_{i}"][1] for p in POINTS}) == 1
    assert files[f"{POINTS[0]}/N7/run_1"] == files[f"{POINTS[1]}/N7/run_1"]
    assert files[f"{POINTS[0]}/N7/run_1"][0] != files[f"{POINTS[2]}/N7/run_1"][0]  # alpha matters

    # resume: a deleted and a truncated run file are reproduced, nothing else re-runs
    store.run_path(out / POINTS[2], "N3+N7+N23", 1).unlink()
    p = store.run_path(out / POINTS[3], "N7", 0)
    p.write_bytes(p.read_bytes()[:50])
    base = _base()
    resumed = sweep.run_sweep(base, GRID, out, progress=False)
    assert (resumed.done, resumed.skipped, resumed.failed) == (2, 14, {})
    assert _arrays(out) == files
    again = sweep.run_sweep(base, GRID, out, progress=False)
    assert (again.done, again.skipped) == (0, 16)

    # the summary: 4 points x 2 agents, every claim of report.py, verdicts counted over the points
    rep = sweep.build_sweep_report(out)
    assert [p["dir"] for p in rep["points"]] == POINTS
    assert all(list(p["agents"]) == list(AGENTS) and p["agents"]["N7"]["runs"] == 2 for p in rep["points"])
    assert [c["claim"] for c in rep["claims"]] == [1, 2, 3, 4, 5, 6]
    assert rep["claims"][5]["summary"].startswith("not in this sweep (needs the moving-rewards sweep")
    direct = [report.claim5(report.load_results([out / name]))["verdict"] for name in POINTS]
    c5 = rep["claims"][4]
    assert c5["points"] == 4 and c5["holds"] == direct.count("holds")
    assert c5["holds"] + c5["does_not_hold"] + c5["inconclusive"] == 4
    assert c5["summary"].startswith(f"holds at {direct.count('holds')} of 4 points")
    assert [t["test"] for t in c5["tests"]] == ["total(N3+N7+N23) / total(N7)"]  # the n/a one is left out
    assert c5["tests"][0]["holds"] == c5["holds"]
    for c in rep["claims"][:4]:
        assert c["summary"].startswith("not in this sweep (needs ") and c["missing"] == 4 and c["tests"] == []
    assert [p["claims"][4]["verdict"] for p in rep["points"]] == direct
    md = sweep.sweep_to_markdown(rep)
    assert "| 5 | Multi-resolution gives about 3.5 times" in md and "| alpha | scale | claim 5 |" in md
    assert md.count("| N3+N7+N23 | 2 |") == 4
    assert (out / "sweep-report.md").read_text().strip() == md  # written by the command
    # a difference between points gets its own CI, paired over run index (the same seeds at every point)
    rng = rep["ranges"]["N7"]
    assert rng["highest"][0] >= rng["lowest"][0] and rng["paired"] is True
    assert rng["diff"] == pytest.approx(rng["highest"][0] - rng["lowest"][0])
    assert rng["verdict"] in ("differ", "inconclusive") and len(rng["ci95"]) == 2
    assert "highest − lowest" in md and "tested by its own 95% CI" in md and "not seed noise" not in md

    assert main(["sweep-report", str(out), "--format", "json"]) == 0
    parsed = json.loads(capsys.readouterr().out)
    assert parsed["claims"][4]["holds"] == c5["holds"] and len(parsed["points"]) == 4
    # `horde report` on the sweep root is refused (its points would be merged), on a point it works
    assert main(["report", str(out)]) == 2
    assert "horde sweep-report" in capsys.readouterr().err
    assert main(["report", str(out / POINTS[0])]) == 0


def test_sweep_refuses_and_extends(ray_session, tmp_path, monkeypatch):
    out = tmp_path / "s"
    base = _base()
    sweep.run_sweep(base, GRID, out, progress=False)
    before = _arrays(out)
    monkeypatch.setattr(batch, "init_ray", lambda *a, **k: pytest.fail("Ray was started"))
    with pytest.raises(ValueError, match="steps: 2000 -> 3000"):
        sweep.run_sweep(_base(steps=3000), GRID, out, progress=False)
    with pytest.raises(ValueError, match="sweep over alpha, scale; requested alpha, gamma"):
        sweep.run_sweep(base, [("alpha", (0.1,)), ("gamma", (0.9,))], out, progress=False)
    with pytest.raises(ValueError, match="experiment directory"):
        sweep.run_sweep(base, GRID, out / POINTS[0], progress=False)
    stray = tmp_path / "stray"
    shutil.copytree(out / POINTS[0], stray / POINTS[0])
    with pytest.raises(ValueError, match="no sweep.json"):
        sweep.run_sweep(base, GRID, stray, progress=False)
    assert sweep.read_sweep(out)["grid"] == [["alpha", [0.1, 0.3]], ["scale", ["area", "one"]]]

    # a new grid value extends the sweep: only the new points run, the old files stay
    monkeypatch.undo()
    ext = sweep.run_sweep(base, [("alpha", (0.03,)), ("scale", ("area", "one"))], out, progress=False)
    assert (ext.done, ext.skipped) == (8, 0)
    meta = sweep.read_sweep(out)
    assert meta["grid"] == [["alpha", [0.1, 0.3, 0.03]], ["scale", ["area", "one"]]]
    assert [p["dir"] for p in meta["points"]] == POINTS + ["alpha=0.03,scale=area", "alpha=0.03,scale=one"]
    now = _arrays(out)
    assert {k: v for k, v in now.items() if not k.startswith("alpha=0.03")} == before
    assert len(sweep.build_sweep_report(out)["points"]) == 6


def test_failed_runs_are_named_by_point(ray_session, tmp_path):
    out = tmp_path / "s"
    base = _base(agents=("N7",), runs=1)
    grid = [("alpha", (0.1, 0.3))]
    (out / "alpha=0.3" / "N7").parent.mkdir(parents=True)
    (out / "alpha=0.3" / "N7").write_text("not a directory")  # every write of that point's N7 runs fails
    # a point directory without manifest but no run files either is not "results": allowed
    outcome = sweep.run_sweep(base, grid, out, progress=False)
    assert outcome.done == 1 and sorted(outcome.failed) == ["alpha=0.3/N7/run_0"]


def test_a_test_is_counted_across_points_by_its_key_not_its_point_specific_label(monkeypatch):
    # claim 1's near-zero test names its bound, which differs between points: the sweep must
    # still count it as one test ("holds at 1 of 2"), not as two tests missing half the time.
    from experiments.jobs import sweep as sw

    def claim(bound, verdict):
        return {"claim": 1, "statement": "s", "criterion": "c", "verdict": verdict,
                "tests": [{"test": f"near zero ({bound})", "key": "near zero", "verdict": verdict,
                           "estimate": 1.0, "ci95": [0.0, 2.0]}]}

    pts = {"a": claim(11.3, "holds"), "b": claim(9.8, "does not hold")}
    monkeypatch.setattr(sw, "read_sweep", lambda out: {
        "grid": [], "base": {}, "points": [{"dir": d, "values": {}} for d in pts]})
    monkeypatch.setattr(sw, "point_report", lambda d: {"agents": {}, "claims": [pts[d.name]]})
    rep = sw.build_sweep_report("/nonexistent")
    (test,) = rep["claims"][0]["tests"]
    assert test["test"] == "near zero"
    assert (test["holds"], test["points"]) == (1, 2)


def test_a_claim_cell_shows_a_ratio_never_reached_as_infinite():
    """Claim 3 where N70 never reaches the level: the ratio is infinite, which is a value, not n/a."""
    inf = float("inf")
    cell = sweep._claim_cell({"verdict": "does not hold", "tests": [
        {"test": "steps to 0.0038 per step: N70 / N10 within [0.667, 1.5]", "estimate": inf, "ci95": [2.5, inf],
         "verdict": "does not hold", "digits": 2}]})
    assert cell == "does not hold: ∞ [2.50, ∞]"
