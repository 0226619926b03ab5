"""Claims report: verdict logic on synthetic results, missing agents, JSON shape."""
import json

import numpy as np
import pytest

from experiments import report as R
from experiments import store
from experiments.config import ExperimentConfig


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
    same = {"N10": synth("N10", 0.02, tau=1000), "N70": synth("N70", 0.05, tau=1000)}
    assert R.claim3(same)["verdict"] == "holds", R.claim3(same)
    slow = {"N10": synth("N10", 0.02, tau=300), "N70": synth("N70", 0.05, tau=6000)}
    c = R.claim3(slow)
    assert c["verdict"] == "does not hold" and c["tests"][0]["estimate"] > 3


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
                            seed=i, seconds=0.0)
    rep = R.build_report([tmp_path])  # a parent of results directories works too
    doc = json.loads(R.to_json(rep))
    assert set(doc) >= {"agents", "claims"}
    s = doc["agents"]["N7"]
    for k in ("runs", "total_mean", "total_ci95", "last10_per_step"):
        assert k in s
    assert s["runs"] == 5 and len(doc["claims"]) == 5
    assert [c["claim"] for c in doc["claims"]] == [1, 2, 3, 4, 5]
    assert doc["claims"][0]["verdict"].startswith("inconclusive (agents missing: brownian")
    md = R.to_markdown(rep)
    assert "## Claim 5" in md and "| N3+N7+N23 | 5 | 3000 |" in md
    with pytest.raises(ValueError, match="no results directory"):
        R.build_report([tmp_path / "multi" / "N7"])
