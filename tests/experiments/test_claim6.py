"""Claim 6's verdicts on hand-made reward curves: recovery against static priorities and mono."""
import numpy as np

from experiments.jobs.moving_rewards import agent_label
from experiments.analysis.report import HOLDS, INCONCLUSIVE, NOT_HOLDS, AgentData, claim6

T, SWAP, R = 40_000, 20_000, 6


def _curves(recover_at: int | None, level: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """(swapped, control) int8[R, T]: the control pays ``level`` per step; the swapped runs pay
    nothing from the swap until ``recover_at`` steps after it (never if None), then the same."""
    rng = np.random.default_rng(0)
    ctl = (rng.random((R, T)) < level).astype(np.int8)
    sw = ctl.copy()
    stop = T if recover_at is None else SWAP + recover_at
    sw[:, SWAP:stop] = 0
    return sw, ctl


def _data(spec: dict[tuple[str, str], int | None]) -> dict[str, AgentData]:
    data = {}
    for (agent, pri), rec in spec.items():
        sw, ctl = _curves(rec)
        for control, reward in ((False, sw), (True, ctl)):
            name = agent_label(agent, pri, control)
            data[name] = AgentData(name, reward, "mem", None if control else SWAP)
    return data


def _tests(c6):
    return {t["key"]: t for t in c6["tests"] if "key" in t}


def test_learned_priorities_against_a_monolithic_learner_that_never_recovers():
    c6 = claim6(_data({("N7", "static"): None, ("N7", "oracle"): 0, ("N7", "learned"): 500,
                       ("mono-N7", "static"): None}))
    t = _tests(c6)
    assert t["recovery (learned) <= 1/10 recovery (mono-N7)"]["verdict"] == HOLDS
    assert "never" in next(x["test"] for x in c6["tests"] if x.get("key", "").endswith("(mono-N7)"))
    assert c6["verdict"] == HOLDS  # oracle 0, learned finite while static and mono never recover


def test_learned_priorities_slower_than_a_tenth_of_mono_does_not_hold():
    c6 = claim6(_data({("N7", "static"): None, ("N7", "oracle"): 0, ("N7", "learned"): 6_000,
                       ("mono-N7", "static"): 8_000}))
    t = _tests(c6)
    mono = t["recovery (learned) <= 1/10 recovery (mono-N7)"]
    assert mono["verdict"] == NOT_HOLDS and mono["estimate"] > 800
    assert c6["verdict"] == NOT_HOLDS


def test_a_baseline_that_loses_nothing_at_the_swap_makes_the_comparison_inconclusive():
    """A learner that learned nothing (its swapped runs equal its control) has nothing to retrain."""
    c6 = claim6(_data({("N7", "static"): None, ("N7", "oracle"): 0, ("N7", "learned"): 0,
                       ("mono-N7", "static"): 0}))
    t = next(x for x in c6["tests"] if x.get("key") == "recovery (learned) <= 1/10 recovery (mono-N7)")
    assert t["verdict"] == INCONCLUSIVE and "loses nothing measurable" in t["test"]
    assert c6["verdict"] == INCONCLUSIVE
