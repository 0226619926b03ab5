"""Step-size schedules (horde.learners.step_size, visit): α on hand-made visit sequences
against a scalar reference, counts per map and state-thrust, checkpoints of the counts."""
import json
import math

import numpy as np
import pytest

from envs.waterworld.params import GameParams
from experiments.jobs.run import run
from horde.agents import AgentConfig, make_agent
from horde.checkpoint import CheckpointError, load, save
from horde.learners import (CONSTANT, VISITS, allocate_tables, learn_streams, schedule_params,
                            step_size, visit_counts, visit_step_sizes)
from horde.maps import Board, MapArrays
from horde.modality import with_keep


def reference_alpha(schedule, alpha, alpha_min, alpha_power, n, alpha_delay=1.0):
    """The schedules as written in the docs, in plain Python floats, rounded to float32."""
    if schedule == "constant":
        return np.float32(alpha)
    if alpha_delay == 1.0:
        return np.float32(max(alpha_min, alpha * n ** -alpha_power))
    return np.float32(max(alpha_min, alpha * (1 + (n - 1) / alpha_delay) ** -alpha_power))


class ScalarVisitLearner:
    """One place-map learner that counts its own (s, a) and takes the schedule's α (float32)."""

    def __init__(self, cells, target, schedule, alpha, alpha_min, alpha_power, gamma=0.9):
        self.q = np.zeros((cells, 4), dtype=np.float32)
        self.n = np.zeros((cells, 4), dtype=np.int64)
        self.target, self.gamma = target, np.float32(gamma)
        self.args = (schedule, alpha, alpha_min, alpha_power)

    def update(self, s, a, s_t):
        self.n[s, a] += 1
        alpha = reference_alpha(*self.args, int(self.n[s, a]))
        c = np.float32(1.0 if s_t == self.target else 0.0)
        y = c + self.gamma * (np.float32(1.0) - c) * np.max(self.q[s_t])
        self.q[s, a] = self.q[s, a] + alpha * (y - self.q[s, a])


@pytest.mark.parametrize("alpha, alpha_min, alpha_power", [(0.1, 0.01, 0.5), (0.5, 0.0, 1.0),
                                                           (1.0, 0.2, 0.3), (0.3, 0.3, 0.9)])
def test_step_size_against_the_scalar_formula(alpha, alpha_min, alpha_power):
    sp = schedule_params(alpha, alpha_min, alpha_power)
    a32 = np.float32(alpha)
    for n in [1, 2, 3, 4, 10, 99, 100, 101, 12345, 10 ** 6, 2 ** 40]:
        got = step_size(VISITS, a32, sp, n)
        assert float(np.float32(got)) == got  # a float32 value (numba returns it as a float)
        assert got == reference_alpha("visits", alpha, alpha_min, alpha_power, n), n
        assert step_size(CONSTANT, a32, sp, n) == a32
    assert step_size(VISITS, a32, sp, 1) == a32  # the first update of a pair takes α itself
    for delay in (2.0, 30.0, 1000.0):
        sd = schedule_params(alpha, alpha_min, alpha_power, delay)
        for n in [1, 2, 29, 30, 31, 1000, 10 ** 6]:
            assert step_size(VISITS, a32, sd, n) == reference_alpha(
                "visits", alpha, alpha_min, alpha_power, n, delay), (delay, n)
        # the delay keeps α near α₀ for n << n₀: (1 + 1/n₀)^-p at n = 2
        assert step_size(VISITS, a32, sd, 2) >= step_size(VISITS, a32, sp, 2)
    # the floor: α₀ n^-p falls below alpha_min at n > (α₀ / alpha_min)^(1/p)
    if alpha_min > 0:
        n_floor = math.ceil((alpha / alpha_min) ** (1 / alpha_power)) + 1
        assert step_size(VISITS, a32, sp, n_floor) == np.float32(alpha_min)


def test_visits_on_a_hand_made_sequence_count_per_state_and_thrust():
    """Repeated, interleaved (s, a): each pair has its own count, in the order given."""
    counts = np.zeros((2, 4 * 9), dtype=np.int64)
    maps = np.array([0, 0, 0, 1, 0, 0, 1, 0], dtype=np.int64)
    states = np.array([4, 4, 5, 4, 4, 5, 4, 4], dtype=np.int64)
    out = np.zeros(maps.size, dtype=np.float32)
    sp = schedule_params(0.4, 0.05, 1.0)
    visit_step_sizes(counts, maps, states, 2, VISITS, np.float32(0.4), sp, out)
    # (map, s) -> n: (0,4): 1,2,3,4 at positions 0,1,4,7; (0,5): 1,2; (1,4): 1,2
    n = [1, 2, 1, 1, 3, 2, 2, 4]
    assert out.tolist() == [reference_alpha("visits", 0.4, 0.05, 1.0, k) for k in n]
    assert counts[0, 4 * 4 + 2] == 4 and counts[0, 5 * 4 + 2] == 2 and counts[1, 4 * 4 + 2] == 2
    assert counts.sum() == maps.size
    visit_step_sizes(counts, maps[:1], states[:1], 3, VISITS, np.float32(0.4), sp, out[:1])
    assert out[0] == np.float32(0.4) and counts[0, 4 * 4 + 3] == 1  # another thrust: n = 1


@pytest.mark.parametrize("schedule", ["visits", "constant"])
def test_learn_streams_takes_the_schedules_alpha_as_scalar_learners_do(schedule):
    """A hand-made visit sequence through the compiled update of two maps against scalar
    learners that count their own visits."""
    rng = np.random.default_rng(7)
    arrays = MapArrays("N2+N3", Board(), num_eois=1)  # visits: counted; constant: not
    q = allocate_tables(arrays.specs)
    counts = visit_counts(arrays.specs)
    y = np.zeros(arrays.max_targets, dtype=np.float32)
    alpha, amin, power = 0.6, 0.07, 0.8
    code = CONSTANT if schedule == "constant" else VISITS
    sp = schedule_params(alpha, amin, power)
    refs = [[ScalarVisitLearner(n * n, k, schedule, alpha, amin, power) for k in range(n * n)]
            for n in (2, 3)]
    st_tm1, kt_tm1, nst = arrays.stream_buffers()
    st_t, kt_t, _ = arrays.stream_buffers()
    nst[:] = 1
    s = [0, 0]
    for _ in range(400):
        a = int(rng.integers(4))
        # few states, so every pair is visited many times and the step size decays
        nxt = [int(rng.integers(4)), int(rng.integers(9))]
        for m in range(2):
            st_tm1[m, 0] = kt_tm1[m, 0] = s[m]
            st_t[m, 0] = kt_t[m, 0] = nxt[m]
        learn_streams(q, arrays.mi, st_tm1, kt_tm1, a, st_t, kt_t, nst, np.float32(alpha),
                      np.float32(0.9), True, y, False, counts, code, sp)
        for m in range(2):
            for r in refs[m]:
                r.update(s[m], a, nxt[m])
        s = nxt
    for m, n in enumerate((2, 3)):
        table = q[arrays.qoff[m]:arrays.qoff[m + 1]].reshape(n * n, 4, n * n)
        for k, r in enumerate(refs[m]):
            assert np.array_equal(table[:, :, k], r.q), (m, k)
        if schedule == "visits":
            assert np.array_equal(counts[m, :n * n * 4].reshape(n * n, 4), refs[m][0].n)
    assert counts.sum() == (800 if schedule == "visits" else 0)


def test_a_map_with_several_streams_counts_each_stream_in_order():
    """O<m>: every creep's stream is one update; stream j reads the counts stream j-1 left."""
    arrays = MapArrays(with_keep("O3", 1), Board(), num_eois=3)  # all 9 learners
    q = allocate_tables(arrays.specs)
    counts = visit_counts(arrays.specs)
    y = np.zeros(arrays.max_targets, dtype=np.float32)
    st_tm1, kt_tm1, nst = arrays.stream_buffers(3)
    st_t, kt_t, _ = arrays.stream_buffers(3)
    nst[0] = 3
    st_tm1[0, :] = kt_tm1[0, :] = [4, 4, 1]  # two creeps at the same offset cell
    st_t[0, :] = kt_t[0, :] = [4, 3, 1]
    sp = schedule_params(0.5, 0.0, 1.0)
    ref = [ScalarVisitLearner(9, k, "visits", 0.5, 0.0, 1.0) for k in range(9)]
    learn_streams(q, arrays.mi, st_tm1, kt_tm1, 1, st_t, kt_t, nst, np.float32(0.5),
                  np.float32(0.9), True, y, False, counts, VISITS, sp)
    for j in range(3):
        for r in ref:
            r.update(int(st_tm1[0, j]), 1, int(st_t[0, j]))
    table = q.reshape(9, 4, 9)
    for k in range(9):
        assert np.array_equal(table[:, :, k], ref[k].q)
    assert counts[0, 4 * 4 + 1] == 2 and counts[0, 1 * 4 + 1] == 1 and counts.sum() == 3
    # the second stream in cell 4 learnt at α₀/2: the entered learner 3 holds 0.5 * 0.5 * 1
    assert table[4, 1, 3] == np.float32(0.25)


def test_constant_schedule_ignores_the_schedules_parameters_and_counts_nothing():
    base = run(GameParams(), AgentConfig("N3+N7"), 4000, 2, keep_agent=True).agent
    other = run(GameParams(), AgentConfig("N3+N7", alpha_min=0.05, alpha_power=0.9), 4000, 2,
                keep_agent=True).agent
    assert np.array_equal(base.q, other.q) and base.counts.sum() == other.counts.sum() == 0
    visits = run(GameParams(), AgentConfig("N3+N7", alpha_schedule="visits"), 4000, 2,
                 keep_agent=True).agent
    assert visits.counts.sum() == 2 * visits.steps  # one update per map per transition
    assert visits.visits("N7").shape == (49, 4) and visits.visits("N7").sum() == visits.steps


def test_the_visits_schedule_changes_the_run_and_its_counts_survive_a_checkpoint(tmp_path):
    cfg = AgentConfig("N3+N7v3", alpha_schedule="visits", alpha_min=0.02, alpha_power=0.6)
    res = run(GameParams(), cfg, 5000, 4, keep_agent=True)
    const = run(GameParams(), AgentConfig("N3+N7v3"), 5000, 4, keep_agent=True)
    assert not np.array_equal(res.agent.q, const.agent.q)
    a = load(save(res.agent, tmp_path / "a.npz"))
    assert a.config == cfg and np.array_equal(a.counts, res.agent.counts)
    assert a.counts.sum() == 2 * a.steps
    # a loaded agent goes on exactly as the saved one would: both learn the same next step
    env_obs = np.array([100.0, 100.0, 0.0, 0.0, 30.0, 40.0, 1.0], dtype=np.float64)
    nxt = env_obs.copy()
    nxt[0] += 3.0
    for agent in (a, res.agent):
        agent.learn(env_obs, 2, nxt, {"transition": True})
    assert np.array_equal(a.q, res.agent.q) and np.array_equal(a.counts, res.agent.counts)


def test_old_checkpoints_load_as_constant_with_zero_counts(tmp_path):
    agent = run(GameParams(), AgentConfig("N3"), 2000, 1, keep_agent=True).agent
    p = save(agent, tmp_path / "a.npz")
    # rewrite it as a version 2 file: no counts, no schedule fields in the config
    with np.load(p, allow_pickle=False) as z:
        meta, tables = json.loads(str(z["metadata"])), z["tables"]
    meta["format_version"] = 2
    for k in ("alpha_schedule", "alpha_min", "alpha_power", "alpha_delay"):
        del meta["agent"][k]
    del meta["counts_crc32"]
    old = tmp_path / "old.npz"
    with open(old, "wb") as f:
        np.savez(f, tables=tables, metadata=np.array(json.dumps(meta)))
    a = load(old)
    assert a.config.alpha_schedule == "constant" and a.counts.sum() == 0
    assert a.counts.shape == agent.counts.shape and np.array_equal(a.q, agent.q)
    # a version 3 file must carry its counts, and they must match their checksum
    meta["format_version"] = 3
    with open(old, "wb") as f:
        np.savez(f, tables=tables, metadata=np.array(json.dumps(meta)))
    with pytest.raises(CheckpointError, match="without visit counts"):
        load(old)
    with np.load(p, allow_pickle=False) as z:
        good = {k: z[k] for k in z.files}
    good["counts"] = good["counts"].copy()
    good["counts"][0, 0] += 1
    with open(old, "wb") as f:
        np.savez(f, **good)
    with pytest.raises(CheckpointError, match="counts do not match their checksum"):
        load(old)


@pytest.mark.parametrize("kwargs, words", [
    (dict(alpha_power=0.0), r"alpha_power=0.0 out of range \(0.0, 1.0\]"),
    (dict(alpha_power=1.5), "alpha_power=1.5 out of range"),
    (dict(alpha_schedule="visits", alpha=0.1, alpha_min=0.2), "alpha_min=0.2 is above alpha=0.1"),
    (dict(alpha_min=-0.1), "alpha_min=-0.1 out of range"),
    (dict(alpha_delay=0.5), r"alpha_delay=0.5 out of range \[1.0, "),
    (dict(alpha_schedule="sometimes"), "alpha_schedule='sometimes': must be one of 'constant', 'visits'"),
])
def test_bad_schedules_are_refused_by_the_agent_config(kwargs, words):
    with pytest.raises(ValueError, match=words):
        AgentConfig("N7", **kwargs)


def test_make_agent_takes_the_schedule():
    a = make_agent(AgentConfig("N7", alpha_schedule="visits", alpha=0.2, alpha_min=0.03,
                               alpha_power=0.4))
    assert a.schedule_code == VISITS and a.schedule_params.tolist() == [0.2, 0.03, 0.4, 10.0]
    d = AgentConfig("N7", alpha_schedule="visits")  # the defaults chosen on the selection seed
    assert (d.alpha, d.alpha_min, d.alpha_power, d.alpha_delay) == (0.1, 0.001, 1.0, 10.0)
    assert a.counts.shape == (1, 49 * 4) and a.counts.dtype == np.int64
