"""Claims report: verdict logic on synthetic results, missing agents, JSON shape."""
import json
import math

import numpy as np
import pytest

from experiments.analysis import report as R
from experiments import store
from experiments.config import ExperimentConfig
from experiments.seeds import run_seed  # a run file holds its own seed, or it is refused


def synth(name, p_good, p_bad=0.0, tau=1.0, runs=30, steps=20_000, seed=0):
    """int8 rewards: +1 with prob p_good * (1 - exp(-t / tau)), -1 with prob p_bad, per step."""
    rng = np.random.Generator(np.random.PCG64([seed, sum(map(ord, name))]))
    t = np.arange(steps)
    pg = p_good * (1 - np.exp(-t / tau))
    r = (rng.random((runs, steps)) < pg).astype(np.int8) - (rng.random((runs, steps)) < p_bad).astype(np.int8)
    return R.AgentData(name, r, "synthetic")


def test_verdict_rules():
    assert R.combine(["holds", "holds"]) == "holds"
    assert R.combine(["holds", "inconclusive"]) == "inconclusive"
    assert R.combine(["inconclusive", "does not hold", "holds"]) == "does not hold"
    assert R.combine([]) == "inconclusive"
    assert R._within_verdict(3.0, 4.0, 2.625, 4.375) == "holds"
    assert R._within_verdict(1.1, 1.2, 2.625, 4.375) == "does not hold"
    assert R._within_verdict(2.0, 3.0, 2.625, 4.375) == "inconclusive"
    assert R._within_verdict(float("nan"), 3.0, 2.625, 4.375) == "inconclusive"
    a, b = np.array([10.0, 11, 12, 13]), np.array([1.0, 2, 1, 2])
    assert R.greater("a", a, "b", b, "x")["verdict"] == "holds"
    assert R.greater("b", b, "a", a, "x")["verdict"] == "does not hold"
    assert R.greater("a", a, "a", a + 0.1, "x")["verdict"] == "inconclusive"


def test_claim1_holds_and_fails():
    data = {"brownian": synth("brownian", 0.01, 0.01), "N10": synth("N10", 0.02, 0.002, tau=500),
            "N50": synth("N50", 0.03, 0.002, tau=3000)}
    c = R.claim1(data)
    assert c["verdict"] == "holds", c
    data["N50"] = synth("N50", 0.01, 0.01)  # no better than Brownian motion
    assert R.claim1(data)["verdict"] in ("does not hold", "inconclusive")
    data["N50"] = synth("N50", 0.005, 0.01)
    assert R.claim1(data)["verdict"] == "does not hold"


def test_claim2_ordering():
    data = {"N10": synth("N10", 0.02, tau=200), "N30": synth("N30", 0.03, tau=2000),
            "N50": synth("N50", 0.04, tau=5000)}
    c = R.claim2(data)
    assert c["verdict"].startswith("holds"), c
    assert "partial" in c["verdict"] and "N70" in c["verdict"]
    data["N50"] = synth("N50", 0.01, tau=5000)
    assert R.claim2(data)["verdict"].startswith("does not hold")


def test_claim3_speed_ratio():
    """Steps to a level common to both (half the better final rate), censored, Kaplan-Meier medians."""
    same = {"N10": synth("N10", 0.02, tau=8000, steps=80_000), "N70": synth("N70", 0.02, tau=8000, steps=80_000)}
    c = R.claim3(same)
    assert c["verdict"] == "holds", c["tests"]
    assert c["tests"][0]["level"] == pytest.approx(0.5 * max(a.last10().mean() for a in same.values()))
    slow = {"N10": synth("N10", 0.02, tau=2000, steps=80_000), "N70": synth("N70", 0.02, tau=30000, steps=80_000)}
    c = R.claim3(slow)
    assert c["verdict"] == "does not hold" and c["tests"][0]["estimate"] > 2, c["tests"]
    # a higher plateau reached later is not "as fast": the level is the better agent's, for both
    high = {"N10": synth("N10", 0.01, tau=2000, steps=80_000), "N70": synth("N70", 0.04, tau=2000, steps=80_000)}
    t = R.claim3(high)["tests"][0]
    assert t["steps"]["N10"] == math.inf and t["never"]["N10"] > 15 and t["estimate"] == 0.0, t


def test_claims_4_and_5():
    data = {"N3": synth("N3", 0.004, tau=200), "N7": synth("N7", 0.006, tau=800),
            "N23": synth("N23", 0.008, tau=3000), "N3+N7+N23": synth("N3+N7+N23", 0.021, tau=300)}
    assert R.claim4(data)["verdict"] == "holds", R.claim4(data)
    c5 = R.claim5(data)
    assert c5["verdict"] == "holds" and 2.625 < c5["tests"][0]["ci95"][0] < c5["tests"][0]["ci95"][1] < 4.375, c5
    data["N3+N7+N23"] = synth("N3+N7+N23", 0.007, tau=800)
    assert R.claim4(data)["verdict"] == "does not hold"
    assert R.claim5(data)["verdict"] == "does not hold"


def test_missing_agents_are_inconclusive_not_errors():
    data = {"N7": synth("N7", 0.01)}
    for claim in R.CLAIMS:
        c = claim(data)
        assert c["verdict"].startswith("inconclusive (agents missing"), c


def test_different_lengths_are_inconclusive():
    data = {"N7": synth("N7", 0.01, steps=1000), "N3+N7+N23": synth("N3+N7+N23", 0.03, steps=2000)}
    assert "different lengths" in R.claim5(data)["verdict"]


def test_single_run_gives_nan_not_crash():
    data = {"N7": synth("N7", 0.01, runs=1), "N3+N7+N23": synth("N3+N7+N23", 0.03, runs=1)}
    assert R.claim5(data)["verdict"] == "inconclusive"
    json.loads(R.to_json({"agents": {"N7": R.agent_stats(data["N7"])}, "claims": [R.claim5(data)]}))


def test_report_from_disk_json_and_markdown(tmp_path):
    cfg = ExperimentConfig(name="synthetic", agents=("N7", "N3+N7+N23"), runs=5, steps=3000)
    store.prepare_dir(tmp_path / "multi", cfg)
    for name, p in (("N7", 0.01), ("N3+N7+N23", 0.035)):
        a = synth(name, p, runs=5, steps=3000, tau=100)
        for i in range(5):
            store.write_run(tmp_path / "multi", name, i, reward=a.reward[i], good=1, bad=0, resets=0,
                            seed=run_seed(0, name, i), seconds=0.0)
    rep = R.build_report([tmp_path])  # a parent of results directories works too
    doc = json.loads(R.to_json(rep))
    assert set(doc) >= {"agents", "claims"}
    s = doc["agents"]["N7"]
    for k in ("runs", "total_mean", "total_ci95", "last10_per_step"):
        assert k in s
    assert s["runs"] == 5 and len(doc["claims"]) == 6
    assert [c["claim"] for c in doc["claims"]] == [1, 2, 3, 4, 5, 6]
    assert doc["claims"][5]["verdict"].startswith("inconclusive (agents missing: the moving-rewards sweep")
    assert doc["claims"][0]["verdict"].startswith("inconclusive (agents missing: brownian")
    md = R.to_markdown(rep)
    assert "## Claim 5" in md and "| N3+N7+N23 | 5 | 3000 |" in md
    with pytest.raises(ValueError, match="no results directory"):
        R.build_report([tmp_path / "multi" / "N7"])


def _write_dir(out, agents, runs, steps, p=0.01):
    cfg = ExperimentConfig(name="synthetic", agents=tuple(agents), runs=runs, steps=steps)
    store.prepare_dir(out, cfg)
    for name in agents:
        a = synth(name, p, runs=runs, steps=steps, tau=100)
        for i in range(runs):
            store.write_run(out, name, i, reward=a.reward[i], good=1, bad=0, resets=0, seed=run_seed(0, name, i), seconds=0.0)


def test_report_refuses_two_sources_of_one_agent_naming_both(tmp_path):
    """A 1 x 5 N7 next to a 4 x 2,000 N7 under one parent: no silent first-wins, both named."""
    _write_dir(tmp_path / "a-tiny", ["N7"], 1, 5)
    _write_dir(tmp_path / "b-real", ["N7", "N3"], 4, 2000)
    with pytest.raises(ValueError) as e:
        R.build_report([tmp_path])
    msg = str(e.value)
    assert "N7 in" in msg and "a-tiny (1 runs x 5 steps)" in msg and "b-real (4 runs x 2,000 steps)" in msg
    assert "N3 in" not in msg
    with pytest.raises(ValueError, match="N7 in"):  # the same when both are named
        R.build_report([tmp_path / "a-tiny", tmp_path / "b-real"])
    assert R.build_report([tmp_path / "b-real"])["agents"]["N7"]["runs"] == 4
    assert R.build_report([tmp_path / "b-real", tmp_path / "b-real"])["agents"]["N7"]["runs"] == 4


def test_report_finds_experiments_at_any_depth_and_names_what_it_skipped(tmp_path, capsys):
    _write_dir(tmp_path / "quick" / "single-res", ["brownian", "N10"], 2, 300)
    _write_dir(tmp_path / "deep" / "er" / "multi-res", ["N7", "N3+N7+N23"], 2, 300)
    _write_dir(tmp_path / "sw" / "point-1", ["N7"], 2, 300)  # a sweep's point: same agents
    (tmp_path / "sw" / "sweep.json").write_text("{}")
    orphan = tmp_path / "loose"
    store.write_run(orphan, "N23", 0, reward=np.zeros(300, np.int8), good=0, bad=0, resets=0, seed=0,
                    seconds=0.0)
    rep = R.build_report([tmp_path])
    assert set(rep["agents"]) == {"brownian", "N10", "N7", "N3+N7+N23"}
    assert sorted(rep["sources"]["read"]) == sorted(
        str(tmp_path / p) for p in ("quick/single-res", "deep/er/multi-res"))
    skipped = rep["sources"]["skipped"]
    assert set(skipped) == {str(tmp_path / "sw"), str(orphan)}
    assert "sweep" in skipped[str(tmp_path / "sw")] and "no manifest" in skipped[str(orphan)]
    md = R.to_markdown(rep)
    assert "Skipped: " in md and str(orphan) in md
    from experiments import cli

    assert cli.main(["report", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert f"horde report: skipped {orphan}: run files but no manifest.json" in err


def test_each_verdict_states_the_size_of_its_runs(tmp_path):
    data = {"N7": synth("N7", 0.01, runs=4, steps=2000), "N3+N7+N23": synth("N3+N7+N23", 0.03, runs=4, steps=2000)}
    c = dict(R.claim5(data), **R.run_size(R.claim5(data), data))
    assert c["runs_steps"] == {"N3+N7+N23": [4, 2000], "N7": [4, 2000]}
    assert not c["size_matches_paper"]
    assert c["size"] == "4 runs x 2,000 steps; the paper's claims are about 100 runs x 150,000 steps"
    data["N7"] = synth("N7", 0.01, runs=1, steps=2000)
    assert R.run_size(R.claim5(data), data)["size"].startswith("N3+N7+N23 4 x 2,000; N7 1 x 2,000 (runs x steps)")
    big = R.AgentData("N7", np.zeros((100, 150_000), np.int8), "x")
    full = {"N7": big, "N3+N7+N23": R.AgentData("N3+N7+N23", big.reward, "x")}
    s = R.run_size({"claim": 5}, full)
    assert s == {"runs_steps": {"N3+N7+N23": [100, 150_000], "N7": [100, 150_000]},
                 "size": "100 runs x 150,000 steps", "size_matches_paper": True}
    _write_dir(tmp_path / "m", ["N7", "N3+N7+N23"], 3, 500)
    md = R.to_markdown(R.build_report([tmp_path / "m"]))
    heads = [ln for ln in md.splitlines() if ln.startswith("## Claim 5: ")]
    assert heads and heads[0].endswith("** (3 runs x 500 steps; the paper's claims are about 100 runs x "
                                       "150,000 steps)"), heads


def test_report_help_says_markdown_is_the_default(capsys):
    from experiments import cli

    with pytest.raises(SystemExit):
        cli.main(["report", "--help"])
    assert "(default: markdown)" in " ".join(capsys.readouterr().out.split())


def _paper_like(runs=30, steps=40_000):
    """Every agent of both experiments, synthetic, ordered roughly as the measured ones."""
    spec = {"brownian": (0.012, 0.0115, 1), "N10": (0.03, 0.01, 2000), "N30": (0.03, 0.01, 6000),
            "N50": (0.025, 0.01, 9000), "N70": (0.02, 0.01, 12000), "N90": (0.015, 0.01, 15000),
            "N3": (0.015, 0.01, 500), "N7": (0.025, 0.01, 1500), "N23": (0.035, 0.01, 8000),
            "N3+N7+N23": (0.03, 0.01, 1500)}
    return {n: synth(n, pg, pb, tau=tau, runs=runs, steps=steps) for n, (pg, pb, tau) in spec.items()}


def test_each_claim_has_its_rows_its_rule_and_alternative_readings():
    data = _paper_like()
    rep = {"agents": {}, "claims": [c(data) for c in R.CLAIMS[:5]]}
    for c in rep["claims"]:
        assert c["rule"] and c["tests"], c["claim"]
        assert all({"test", "estimate", "ci95", "verdict"} <= set(t) for t in c["tests"])
        assert c["alternatives"], f"claim {c['claim']} has no alternative reading"
        for alt in c["alternatives"]:
            assert alt["reading"] and alt["why"] and alt["tests"]
            assert alt["kept"] >= 0 and alt["verdict"] in ("holds", "does not hold", "inconclusive")
            if any(t["verdict"] == "does not hold" for t in alt["tests"]):
                assert alt["verdict"] == "does not hold"
            if alt["verdict"] == "holds":
                assert all(t["verdict"] in ("holds", "n/a") for t in alt["tests"])
    md = R.to_markdown(rep)
    assert md.count("Rule: the claim") == 5 and md.count("Alternative readings") == 5
    assert md.count("**the claim under this reading**") == sum(len(c["alternatives"]) for c in rep["claims"])
    c3 = rep["claims"][2]
    assert [t["test"].split(":")[0] for t in c3["tests"][1:]] == ["(for information) N10", "(for information) N70"]
    assert "never reached" in c3["tests"][1]["test"]


def test_claim1_says_when_the_alternative_reading_flips_the_verdict():
    """Brownian drifts: 10% of the best agent's total covers it, 10% of the weakest's does not."""
    data = {"brownian": synth("brownian", 0.012, 0.01, runs=50), "N10": synth("N10", 0.06, 0.01, tau=200, runs=50),
            "N90": synth("N90", 0.016, 0.01, tau=200, runs=50)}
    c = R.claim1(data)
    assert c["verdict"] == "does not hold", c["tests"]
    near = c["tests"][-1]
    assert near["key"].endswith("of the weakest neoRL total") and near["verdict"] == "does not hold"
    best, drift, far = c["alternatives"]
    assert best["verdict"] == "holds" and "best" in best["reading"]
    assert drift["verdict"] == "does not hold"  # a drift above 0 is not "around 0" read literally
    assert far["verdict"] == "does not hold"  # N90 is not 10 times Brownian
    md = R.to_markdown({"agents": {}, "claims": [c]})
    assert "The verdict changes under: 'around 0' against the best agent (N10)" in md


def test_agent_rows_have_the_censored_speed_measure_and_early_reward(tmp_path):
    _write_dir(tmp_path / "e", ["N7", "N3"], 6, 40_000)
    rep = R.build_report([tmp_path / "e"])
    n7, n3 = rep["agents"]["N7"], rep["agents"]["N3"]
    assert n7["speed_level"] == n3["speed_level"] > 0  # one level for the agents of one directory
    assert n7["reward_10k"] == pytest.approx(R.load_results([tmp_path / "e"])["N7"].first(10_000).mean())
    assert 0 <= n7["never_reached"] <= 6 and "steps_to_level" in n7 and "t50_steps" not in n7
    md = R.to_markdown(rep)
    assert "steps to the level (median)" in md and "never reached" in md
    short = R.agent_stats(synth("N7", 0.01, steps=5_000))
    assert math.isnan(short["reward_30k"]) and math.isnan(short["steps_to_level"])


def test_runs_are_paired_only_when_their_seeds_agree():
    a = synth("N7", 0.01, runs=4)
    b = synth("N10", 0.01, runs=4)
    assert not R.paired(a, b)  # seeds unknown
    a.seeds, b.seeds = np.arange(4), np.arange(4)
    assert R.paired(a, b)
    b.seeds = np.arange(4) + 1
    assert not R.paired(a, b)
