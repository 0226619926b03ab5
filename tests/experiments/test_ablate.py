"""horde ablate: causes as data, the sweep machinery's one task pool, the table of claims per cause."""
import numpy as np
import pytest

from experiments import store
from experiments.jobs import ablate, batch
from experiments.jobs.ablate import Cause, parse_cause

AGENTS = {"single-res": ("brownian", "N10", "N30"), "multi-res": ("N3", "N7", "N23", "N3+N7+N23")}


def test_causes_parse_to_canonical_names():
    assert parse_cause("baseline") == Cause()
    assert parse_cause("fps=41.667").name == "fps=41.667"
    assert parse_cause("fps=25").name == "fps=25.0"
    assert parse_cause("reward_win=0").overrides == (("reward_win", 0.0),)
    c = parse_cause("frame_skip=2+learn_on=CELL_CHANGE")
    assert c.name == "frame_skip=2+learn_on=cell_change" and c.keys == {"frame_skip", "learn_on"}
    assert parse_cause("frame_skip=2").combine(parse_cause("fps=25")).name == "frame_skip=2+fps=25.0"
    v = parse_cause("velocity")
    assert v.agent("N3+N7+N23") == "N3v3+N7v3+N23v3" and v.agent("brownian") == "brownian"
    assert v.plain("N3v3+N7v3+N23v3") == "N3+N7+N23"
    assert set(ablate.DEFAULT_CAUSES) == {"frame_skip=2", "frame_skip=3", "fps=41.667", "fps=33.333",
                                          "fps=25", "learn_on=cell_change", "reward_win=0",
                                          "velocity"}


@pytest.mark.parametrize("text, words", [
    ("frames=2", "'frames=2' is neither KEY=VALUE"),
    ("frame_skip=2+frame_skip=3", "frame_skip given twice"),
    ("frame_skip=two", "expected an integer"),
    ("", "expected 'baseline'"),
])
def test_bad_causes_are_named(text, words):
    with pytest.raises(ValueError, match=words):
        parse_cause(text)


def test_bad_values_and_combinations_are_refused_before_ray(monkeypatch, tmp_path):
    monkeypatch.setattr(batch, "init_ray", lambda *a, **k: pytest.fail("Ray was started"))
    with pytest.raises(ValueError, match="change the same parameter"):
        parse_cause("fps=25").combine(parse_cause("fps=41.667"))
    for cause, words in [("frame_skip=0", "cause frame_skip=0: frame_skip=0 must be an integer >= 1"),
                         ("fps=0", "cause fps=0.0: fps=0.0 must be a number > 0"),
                         ("learn_on=sometimes", "learn_on='sometimes' must be one of step, cell_change")]:
        with pytest.raises(ValueError, match=words):
            ablate.run_ablation((cause,), tmp_path / "a", runs=1, steps=100, progress=False)
    assert not (tmp_path / "a").exists()


def test_the_velocity_cause_swaps_place_maps_for_place_x_velocity_maps():
    to_v, back = ablate.AGENT_TRANSFORMS["velocity"]
    assert to_v("N3+N7+N23") == "N3v3+N7v3+N23v3" and back("N3v3+N7v3+N23v3") == "N3+N7+N23"
    assert to_v("brownian") == "brownian"
    assert "velocity" in ablate.DEFAULT_CAUSES


def test_points_carry_the_cause():
    bases = ablate.base_configs(runs=3, steps=500, agents=AGENTS)
    pts = ablate.points_of([Cause(), parse_cause("frame_skip=3+learn_on=cell_change")], bases)
    assert [p.name for p in pts] == ["baseline/single-res", "baseline/multi-res",
                                     "frame_skip=3+learn_on=cell_change/single-res",
                                     "frame_skip=3+learn_on=cell_change/multi-res"]
    cfg = pts[3].cfg
    assert (cfg.frame_skip, cfg.learn_on, cfg.runs, cfg.steps, cfg.agents) == (
        3, "cell_change", 3, 500, AGENTS["multi-res"])
    assert pts[0].cfg == bases["single-res"]


def _row(cause, verdicts, **numbers):
    return {"cause": cause, "present": True, "per_decision": {"verdicts": verdicts, **numbers}}


def test_moved_claims_and_the_pair():
    no = ["does not hold"] * 5
    base = _row("baseline", no, c5={"ratio": 1.15, "ci95": [1.1, 1.2]}, c3={"ratio": 7.0, "ci95": [3, 8]})
    # "move": the change of the distance to the paper, with the CI of that change itself
    nearer = _row("fps=25.0", no, c5={"ratio": 1.6, "ci95": [1.5, 1.7], "move": [0.3, 0.2, 0.4]},
                  c3={"ratio": 6.0, "ci95": [2, 9], "move": [0.15, -0.2, 0.5]})
    holds = _row("frame_skip=2", ["does not hold", "does not hold", "holds", "does not hold", "inconclusive"],
                 c5={"ratio": 1.0, "ci95": [0.9, 1.05], "move": [-0.1, -0.2, 0.0]})
    same_key = _row("fps=41.667", ["holds"] + no[1:])
    assert ablate.moved_claims(nearer, base) == [5]  # the CI of claim 5's gain is above 0; claim 3's holds 0
    assert ablate.moved_claims(holds, base) == [3, 5]  # verdicts rose
    assert ablate.moved_claims(holds, base, towards=False) == []
    away = _row("x", no, c5={"ratio": 0.5, "ci95": [0.4, 0.6], "move": [-0.6, -0.7, -0.5]})
    assert ablate.moved_claims(away, base, towards=False) == [5]
    # disjoint intervals of cause and baseline decide nothing: only the CI of the change does
    disjoint = _row("y", no, c5={"ratio": 1.6, "ci95": [1.5, 1.7], "move": [0.3, -0.05, 0.65]})
    assert ablate.moved_claims(disjoint, base) == [] and ablate.moved_claims(disjoint, base, towards=False) == []
    # frame_skip=2 moves most; fps=41.667 is next but shares nothing with it ... fps=25 too:
    # ties go to the list order, and a pair never changes one parameter twice
    assert ablate.pick_pair([base, nearer, holds, same_key]) == ("frame_skip=2", "fps=25.0")
    assert ablate.pick_pair([base, same_key, nearer]) is None  # both change fps


def test_ablation_end_to_end_resume_and_report(ray_session, tmp_path, monkeypatch, capsys):
    out = tmp_path / "abl"
    starts = []
    real_init = batch.init_ray
    monkeypatch.setattr(batch, "init_ray", lambda *a, **k: starts.append(1) or real_init(*a, **k))
    kw = dict(runs=2, steps=600, agents=AGENTS, extra=("learn_on=cell_change+reward_win=0",), progress=False)
    outcome, pair = ablate.run_ablation(("frame_skip=2", "learn_on=cell_change"), out, **kw)
    assert pair == "frame_skip=2+learn_on=cell_change"
    assert starts == [1, 1]  # the single causes in one task pool, then the pair stage
    n_agents = sum(len(a) for a in AGENTS.values())
    assert outcome.done == 5 * n_agents * 2 and not outcome.failed
    meta = ablate.read_ablation(out)
    assert meta["causes"] == ["baseline", "frame_skip=2", "learn_on=cell_change",
                              "frame_skip=2+learn_on=cell_change", "learn_on=cell_change+reward_win=0.0"]
    assert meta["pair"] == pair
    # each (cause, experiment) is an ordinary results directory with the cause's config
    cfg = store.manifest_config(out / "frame_skip=2" / "multi-res")
    assert cfg.frame_skip == 2 and cfg.agents == AGENTS["multi-res"]
    # common random numbers: Brownian motion does not learn, so learn_on leaves its games alone
    b0 = store.load_agent(out / "baseline" / "single-res", "brownian")["reward"]
    b1 = store.load_agent(out / "learn_on=cell_change" / "single-res", "brownian")["reward"]
    assert np.array_equal(b0, b1) and b0.shape == (2, 600)
    assert store.load_run(store.run_path(out / "frame_skip=2" / "single-res", "N10", 0))["frames"] > 1100

    rep, paths = ablate.write_ablation_report(out)
    rows = {r["cause"]: r for r in rep["rows"]}
    assert rows["frame_skip=2"]["seconds_per_decision"] == pytest.approx(0.04)
    assert rows["frame_skip=2"]["equal_time_decisions"] == 300
    assert rows["baseline"]["equal_time_decisions"] == 600
    assert rows["frame_skip=2"]["game_seconds_per_run"] > 1.9 * rows["baseline"]["game_seconds_per_run"]
    assert len(rows["baseline"]["per_decision"]["verdicts"]) == 5
    text = (out / "ablate-report.md").read_text()
    assert "## Per second of game time" in text and "| frame_skip=2+learn_on=cell_change |" in text
    assert (out / "ablate.png").stat().st_size > 10_000 and len(paths) == 3

    # resumable: the same request finds everything on disk, starts no Ray
    monkeypatch.setattr(batch, "init_ray", lambda *a, **k: pytest.fail("Ray was started"))
    again, pair2 = ablate.run_ablation(("frame_skip=2", "learn_on=cell_change"), out, **kw)
    assert (again.done, again.skipped, pair2) == (0, outcome.done, pair)
    # another configuration in the same directory is refused, naming the field
    with pytest.raises(ValueError, match="steps: 600 -> 700"):
        ablate.run_ablation(("frame_skip=2",), out, **dict(kw, steps=700))


def test_cli_lists_the_causes(capsys):
    from experiments.cli import main

    with pytest.raises(SystemExit):
        main(["ablate", "--help"])
    text = capsys.readouterr().out
    assert "velocity" in text and "place x velocity maps" in text and "fps=41.667" in text


def _agents(spec, runs=40, steps=3000, seeds=None):
    """AgentData with +1 rewards at rate p per step (one fixed stream per agent name)."""
    from experiments.analysis.report import AgentData

    out = {}
    for name, p in spec.items():
        rng = np.random.Generator(np.random.PCG64(sum(map(ord, name))))
        r = (rng.random((runs, steps)) < p).astype(np.int8)
        out[name] = AgentData(name, r, "synthetic", seeds=None if seeds is None else np.arange(runs) + seeds)
    return out


def test_claim_moves_test_the_change_itself():
    base = _agents({"N3+N7+N23": 0.012, "N7": 0.01})           # claim 5's ratio 1.2
    nearer = _agents({"N3+N7+N23": 0.03, "N7": 0.01})          # 3.0: much nearer 3.5
    same = _agents({"N3+N7+N23": 0.012, "N7": 0.01})
    mv = ablate.claim_moves(nearer, base, draws=300)["c5"]
    assert mv[0] > 0 and mv[1] > 0, mv
    mv = ablate.claim_moves(same, base, draws=300)["c5"]
    assert mv[0] == pytest.approx(0) and mv[1] < 0 < mv[2], mv
