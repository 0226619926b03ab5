"""Object-vector cells O<m> (horde.object_vector): names, the grid, the stream rule, the doors."""
import math

import numpy as np
import pytest

from envs.waterworld import WaterWorldEnv
from envs.waterworld.core import CKIND, CX, CY, CDX, CDY, CSPEED, DEAD_BOARD, env_step
from envs.waterworld.params import GameParams
from envs.waterworld.state import WaterWorldState
from experiments.jobs.run import run
from horde.agents import AgentConfig, make_agent
from horde.checkpoint import load, save
from envs.waterworld.params import board_radius
from horde.maps import Board, MapArrays, observe_eois, observe_streams
from horde.modality import modalities, parse_maps, with_keep

P = GameParams()
E = P.width - P.radius  # 238: the displacement grid's half-width


def cell(dx, dy, m, e_x=E, e_y=E):
    """The documented formula, in plain Python."""
    col = min(max(math.floor((dx + e_x) / (2 * e_x) * m), 0), m - 1)
    row = min(max(math.floor((dy + e_y) / (2 * e_y) * m), 0), m - 1)
    return row * m + col


def vcell(vx, vy, vmax, v):
    col = min(max(math.floor((vx + vmax) / (2 * vmax) * v), 0), v - 1)
    row = min(max(math.floor((vy + vmax) / (2 * vmax) * v), 0), v - 1)
    return row * v + col


@pytest.mark.parametrize("bad,match", [
    ("O10", "m=10 \\(even\\)"), ("O1", "m=1 \\(below 3\\)"), ("O11+O11", "O11 listed twice"),
    ("N7+O11v5+O11v5", "O11v5 listed twice"), ("O", "resolution is missing"), ("O0", "odd"),
])
def test_bad_names_are_refused_clearly(bad, match):
    with pytest.raises(ValueError, match=match):
        parse_maps(bad)
    with pytest.raises(ValueError, match="AgentConfig.name"):
        AgentConfig(bad)


def test_names_tables_and_board():
    assert "O" in modalities() and AgentConfig("n7+O11v5".replace("n", "N")).name == "N7+O11v5"
    o = parse_maps("O11v5")[0]
    assert (o.num_states, o.num_targets, o.table_floats) == (121 * 25, 121, 121 * 25 * 4 * 1)
    assert o.with_keep(5).table_floats == 121 * 25 * 4 * 121  # all learners kept
    assert board_radius(P.extent) == P.radius == Board(P.extent).radius
    for w in (100, 244, 246, 400):  # the rule, and the GameParams' own radius where given
        g = GameParams(width=w, height=w)
        assert make_agent(AgentConfig("O5"), g).radius == g.radius
    a = make_agent(AgentConfig("O5"), GameParams(width=400, height=300))
    assert a.mf[0, :2].tolist() == [400 - 19, 300 - 19]  # (W - r, H - r)


def test_streams_and_readout_are_the_documented_formula():
    arrays = MapArrays(with_keep("N3+O7+O5v3", 3), Board(P.extent, velocity_max=100.0),
                       num_eois=40)  # every learner kept: the column of a cell is the cell
    st, kt, nst = arrays.stream_buffers()
    es, ek = arrays.eoi_buffers()
    rng = np.random.default_rng(0)
    body = np.array([120.0, 30.0, 55.0, -80.0])
    eois = np.c_[rng.uniform(12, 238, (40, 2)), np.ones(40)]
    eois[0, :2] = body[:2]  # d = 0: the centre cell
    observe_streams(arrays.mi, arrays.mf, body, eois, st, kt, nst)
    observe_eois(arrays.mi, arrays.mf, eois, st, es, ek)
    assert nst.tolist() == [1, 40, 40]
    v = vcell(55.0, -80.0, 100.0, 3)
    for i, (x, y, _) in enumerate(eois):
        assert kt[1, i] == st[1, i] == cell(x - body[0], y - body[1], 7)
        assert kt[2, i] == cell(x - body[0], y - body[1], 5) and st[2, i] == kt[2, i] * 9 + v
    assert kt[1, 0] == 3 * 7 + 3 and kt[2, 0] == 2 * 5 + 2  # k0 holds d = 0
    assert es[1].tolist() == st[1].tolist() and es[2].tolist() == st[2].tolist()
    assert set(ek[1].tolist()) == {24} and set(ek[2].tolist()) == {12}  # every EoI reads k0


def _board(creeps_xy, kinds, player=(100.0, 100.0, 0.0, 0.0), speed=20.0):
    st = WaterWorldState.empty(GameParams(num_creeps=len(kinds)))
    st.player[:] = player
    for i, ((x, y), k) in enumerate(zip(creeps_xy, kinds)):
        st.creeps[i, CX], st.creeps[i, CY], st.creeps[i, CKIND] = x, y, k
        st.creeps[i, CDX], st.creeps[i, CDY], st.creeps[i, CSPEED] = 1.0, 0.0, speed
    return st


def _env_with(state, seed=0):
    env = WaterWorldEnv(num_creeps=state.creeps.shape[0])
    env.reset(seed=seed)
    env.set_state(state)
    return env


def test_a_caught_creep_is_seen_where_it_was_caught_then_starts_a_new_stream():
    # creep 0 (GOOD) sits in the player's box: caught by the step; creep 1 far away
    env = _env_with(_board([(105.0, 100.0), (200.0, 40.0), (30.0, 200.0)], [1.0, -1.0, 1.0]))
    before = env.state.creeps[:, :2].copy()
    obs = env.unwrapped._obs.copy()
    agent = make_agent(AgentConfig("O11", object_vector_keep=5), env, seed=0)  # all 121
    a = 2  # right
    nxt, r, _, _, info = env.step(a)
    assert info["captured_good"] == 1 and not info["board_reset"]
    seen = info["eois_before_reset"]
    body = info["player_before_reset"]
    assert seen[0].tolist() == before[0].tolist()  # where it was caught, not where it respawned
    assert nxt[4:6].tolist() != before[0].tolist()  # ... which the observation shows
    assert seen[1:].tolist() == nxt[7:].reshape(2, 3)[:, :2].tolist()  # the others post-move
    # the agent's last transition of creep 0 ends in the cell of the catch position
    q0 = agent.q.copy()
    agent.act(obs)
    s = [cell(x - obs[0], y - obs[1], 11) for x, y in before]
    s_t = [cell(x - body[0], y - body[1], 11) for x, y in seen]
    assert s_t[0] == 60  # the capture box is the centre cell
    agent.learn(obs, a, nxt, info)
    ref = q0.reshape(121, 4, 121).copy()
    for i in range(3):  # streams in creep order, the scalar rule in float32
        for k in range(121):
            c = np.float32(s_t[i] == k)
            y = c + np.float32(0.9) * (np.float32(1) - c) * ref[s_t[i], :, k].max()
            ref[s[i], a, k] += np.float32(0.1) * (y - ref[s[i], a, k])
    assert ref.tobytes() == agent.q.tobytes()
    assert ref[s[0], a, 60] == np.float32(0.1)  # the catch paid the centre learner
    # the respawned creep starts a new stream at the next step: s from its new position
    agent.act(nxt)
    assert agent._st[0, 0] == cell(nxt[4] - nxt[0], nxt[5] - nxt[1], 11)


def test_no_transition_crosses_a_board_reset_and_a_dead_board_gives_none():
    # the only GOOD creep is caught and its replacement is BAD (seed chosen): a win, reset
    for seed in range(50):
        env = _env_with(_board([(100.0, 100.0), (200.0, 40.0)], [1.0, -1.0]), seed=seed)
        before = env.state.creeps[:, :2].copy()
        obs = env.unwrapped._obs.copy()
        nxt, r, _, _, info = env.step(0)
        if info["board_reset"]:
            break
    assert info["board_reset"] and r == 1 + 5
    seen = info["eois_before_reset"]
    assert seen[0].tolist() == before[0].tolist()
    assert seen[1, 1] == before[1, 1] and seen[1, 0] == before[1, 0] + 20.0 / 50  # moved
    assert nxt[:2].tolist() == [125.0, 125.0]  # the new deal: the centre
    agent = make_agent(AgentConfig("O5", object_vector_keep=2), GameParams(num_creeps=2), seed=0)
    agent.act(obs)
    agent.learn(obs, 0, nxt, info)
    body = info["player_before_reset"]
    assert agent._kt_t[0, :2].tolist() == [cell(x - body[0], y - body[1], 5) for x, y in seen]
    # a dead board: no GOOD creep; the step moves nothing and teaches nothing
    env = _env_with(_board([(20.0, 20.0), (200.0, 40.0)], [-1.0, -1.0]))
    obs = env.unwrapped._obs.copy()
    nxt, r, _, _, info = env.step(0)
    assert not info["transition"] and info["board_reset"]
    assert info["eois_before_reset"].tolist() == [[20.0, 20.0], [200.0, 40.0]]
    q0 = agent.q.copy()
    assert agent.learn(obs, 0, nxt, info) is False and agent.q.tobytes() == q0.tobytes()


def test_env_step_seen_positions_on_a_dead_board_and_after_catches():
    kp = P.kernel_params()
    player = np.array([50.0, 50.0, 0.0, 0.0])
    creeps = np.zeros((2, 7))
    creeps[:, CKIND] = -1.0
    creeps[:, CX], creeps[:, CY] = (60.0, 150.0), (50.0, 150.0)
    obs, info, seen = np.zeros(10), np.zeros(6), np.full((2, 3), np.nan)
    _, status = env_step(kp, player, creeps, 0, np.random.default_rng(0), True, obs, info, seen)
    assert status == DEAD_BOARD and seen[:, :2].tolist() == [[60.0, 50.0], [150.0, 150.0]]


def _scalar_reference(name, steps, seed, creeps, keep):
    """An O<m>v<V> agent as a plain Python loop of m² scalar learners fed the same streams."""
    (spec,) = parse_maps(name)
    m, vv = spec.n, spec.v
    g = GameParams(num_creeps=creeps)
    env = WaterWorldEnv(params=g)
    obs, _ = env.reset(seed=seed)
    agent = make_agent(AgentConfig(name, velocity_max=300.0, object_vector_keep=keep), env, seed)
    q = np.zeros((m * m * vv * vv, 4, m * m), dtype=np.float32)
    alpha, gamma, one = np.float32(0.1), np.float32(0.9), np.float32(1.0)
    e_x, e_y = g.width - g.radius, g.height - g.radius

    def states(body, xy):
        v = vcell(body[2], body[3], 300.0, vv)
        ks = [cell(x - body[0], y - body[1], m, e_x, e_y) for x, y in xy]
        return [k * vv * vv + v for k in ks], ks

    for _ in range(steps):
        a = agent.act(obs)
        nxt, _, _, _, info = env.step(a)
        if info["transition"]:
            s, _ = states(obs[:4], obs[4:].reshape(-1, 3)[:, :2])
            s_t, k_t = states(info["player_before_reset"], info["eois_before_reset"])
            for i in range(creeps):
                for k in range(m * m):
                    c = np.float32(k_t[i] == k)
                    y = c + gamma * (one - c) * max(q[s_t[i], b, k] for b in range(4))
                    q[s[i], a, k] = q[s[i], a, k] + alpha * (y - q[s[i], a, k])
        agent.learn(obs, a, nxt, info)
        obs = nxt
    return q, agent


@pytest.mark.parametrize("name,creeps,seed,keep", [("O3v2", 3, 1, 1), ("O5", 2, 3, 2),
                                                   ("O5", 2, 3, 0), ("O5v2", 3, 2, 1)])
def test_o_learners_equal_a_loop_of_scalar_learners_bit_for_bit(name, creeps, seed, keep):
    q, agent = _scalar_reference(name, 1500, seed, creeps, keep)
    kept = list(agent.spec(name).learners)  # all m², the centre one, or a square around it
    assert q.any() and np.ascontiguousarray(q[:, :, kept]).tobytes() == agent.q.tobytes()
    fast = run(GameParams(num_creeps=creeps), AgentConfig(name, velocity_max=300.0,
                                                          object_vector_keep=keep), 1500, seed,
               keep_agent=True)
    assert fast.agent.q.tobytes() == agent.q.tobytes()


def test_q_field_reads_each_eoi_at_its_displacement_in_the_centre_column():
    a = run(GameParams(), AgentConfig("O7+N3", scale="one"), 4000, 2, keep_agent=True).agent
    eois = np.array([[60.0, 200.0, 1.0], [180.0, 30.0, -1.0]])
    f = a.q_field(eois, resolution=4, maps=["O7"])
    t = a.table("O7")
    for row in range(4):
        for col in range(4):
            bx, by = (col + 0.5) * 226 / 4, (row + 0.5) * 226 / 4
            ref = sum(w * t[cell(x - bx, y - by, 7), :, 0].astype(np.float64)
                      for x, y, w in eois)  # column 0: the centre learner, the one kept
            np.testing.assert_array_equal(f[row, col], ref)
    assert a.value_map("O7[3,3]").shape == (7, 7) and a.mapset.learner_label(0) == "O7[3,3]"
    assert a.mapset.learner_label(1) == "N3[0,0]"


def test_checkpoint_round_trip_keeps_the_radius(tmp_path):
    g = GameParams(width=246, height=246, num_creeps=3)  # extent 222, as W = 244's: r 12 not 11
    a = run(g, AgentConfig("N3+O5v2"), 3000, 2, keep_agent=True).agent
    assert a.radius == 12.0
    b = load(save(a, tmp_path / "o.npz"))
    assert b.q.tobytes() == a.q.tobytes() and b.radius == 12.0 and b.mf.tolist() == a.mf.tolist()


def test_api_door_needs_the_positions_after_the_step():
    env = WaterWorldEnv()
    obs, _ = env.reset(seed=0)
    agent = make_agent(AgentConfig("O5"), env, 0)
    a = agent.act(obs)
    nxt, _, _, _, info = env.step(a)
    with pytest.raises(ValueError, match="eois_before_reset"):
        agent.learn(obs, a, nxt, None)
    with pytest.raises(ValueError, match="must be float64\\[8, 2\\]"):
        agent.learn(obs, a, nxt, dict(info, eois_before_reset=np.zeros((3, 2))))


def test_inspect_draws_an_o_learner_over_the_displacement_grid_and_the_field(tmp_path):
    from experiments.views import inspection

    a = run(GameParams(), AgentConfig("N3+O5v2"), 3000, 1, keep_agent=True).agent
    fig = inspection.plot_learner(a, "O5v2[2,2]")
    ax = fig.axes[0]
    assert ax.get_xlim() == (-E, E) and ax.get_ylim() == (E, -E)  # d = creep - body, y down
    boxes = [p for p in ax.patches if p.get_linestyle() == "--"]
    assert [(b.get_x(), b.get_width()) for b in boxes] == [(-24.0, 48.0)]  # |d| < 2r
    assert len(fig.axes) == 4 + 1  # 2 x 2 velocity panels and the colour bar
    inspection.save_figure(fig, tmp_path / "l.png")
    v = inspection.map_values(a, "O5v2")  # only the centre learner is kept: other panels NaN
    assert np.isnan(v).sum() == 24 * 25 and not np.isnan(v[2, 2]).any() and v[2, 2].max() > 0
    inspection.save_figure(inspection.plot_map(a, "O5v2"), tmp_path / "m.png")
    f = inspection.superposed_field(a, ["100,100,+1", "30,200,-1"])
    assert f.per_map["O5v2"].shape == (5, 5, 4) and f.combined.shape == (5, 5, 4)
    np.testing.assert_array_equal(f.per_map["O5v2"] + a.q_field(f.eois, 5, maps=["N3"]),
                                  f.combined)


def test_object_vector_weight_scales_only_o_maps_and_zero_is_the_place_agent(tmp_path):
    a = run(GameParams(), AgentConfig("N7v3"), 8000, 6, keep_agent=True)
    b = run(GameParams(), AgentConfig("N7v3+O5", object_vector_weight=0.0), 8000, 6,
            keep_agent=True)
    assert np.array_equal(a.reward, b.reward) and a.reward.any()  # O5 learns but never steers
    assert a.agent.q.tobytes() == b.agent.table("N7v3").tobytes() and b.agent.table("O5").any()
    c = run(GameParams(), AgentConfig("N7v3+O5", object_vector_weight=0.25), 8000, 6,
            keep_agent=True).agent
    o5 = (226 * 5 / 476) ** 2  # the player's square over an O5 cell (476/5 px wide)
    assert c.scales.tolist() == [49.0, o5 * 0.25] and not np.array_equal(c.q[:a.agent.q.size],
                                                                          a.agent.q)
    d = load(save(c, tmp_path / "w.npz"))
    assert d.config.object_vector_weight == 0.25 and d.scales.tolist() == c.scales.tolist()
    with pytest.raises(ValueError, match="object_vector_weight=-1"):
        AgentConfig("O5", object_vector_weight=-1)


# --------------------------------------------------------------------------- kept learners
# Digests of the code that kept all m² learners (commit 7fc2e4e): run(GameParams(),
# AgentConfig(name, scale="one"), 4000, 3) -> sha256[:16] of the reward trace and, per map,
# of its table (object-vector maps: the centre learner's column k0). scale "one" weighs every
# map 1, so these hold whatever the scales of the maps are.
KEPT_ALL_DIGESTS = {
    "O11": ("fd290f26fe9dc2b6", ["1e30b9434c8b5c28"]),
    "O11v5": ("8fa1dd5d0e28cce0", ["29e2625f52a9f520"]),
    "N3+N7+N23+O11": ("afe30cd6c348cdbc", ["cd8935916bdc12b7", "5c151ebb1bab719f",
                                           "02d92c206939102a", "499d393a2d4f8374"]),
}


def _digests(agent, reward):
    import hashlib

    cols = []
    for sp in agent.specs:
        t = agent.table(sp.name)
        if sp.prefix == "O":
            t = t[:, :, agent.mapset.locate(f"{sp.name}[{sp.n // 2},{sp.n // 2}]")[1]].copy()
        cols.append(hashlib.sha256(t.tobytes()).hexdigest()[:16])
    return hashlib.sha256(reward.tobytes()).hexdigest()[:16], cols


@pytest.mark.parametrize("name", sorted(KEPT_ALL_DIGESTS))
def test_fewer_learners_same_rewards_and_centre_values_bit_for_bit(name):
    runs = {keep: run(GameParams(), AgentConfig(name, scale="one", object_vector_keep=keep), 4000,
                      3, keep_agent=True) for keep in (0, 2, 5)}
    # the centre learner alone (the default), a 5 x 5 square of them, all 121: the same run
    assert _digests(runs[0].agent, runs[0].reward) == KEPT_ALL_DIGESTS[name]
    for keep in (2, 5):
        assert _digests(runs[keep].agent, runs[keep].reward) == KEPT_ALL_DIGESTS[name]
    (spec,) = [sp for sp in runs[0].agent.specs if sp.prefix == "O"]
    tables = {keep: r.agent.table(spec.name) for keep, r in runs.items()}
    assert [t.shape[2] for t in tables.values()] == [1, 25, 121]
    assert runs[0].agent.num_learners == runs[5].agent.num_learners - 120
    # every kept learner is the same learner as in the full set: its column, bit for bit
    for j, k in enumerate(runs[2].agent.spec(spec.name).learners):
        assert tables[2][:, :, j].tobytes() == tables[5][:, :, k].tobytes()
    assert tables[0][:, :, 0].tobytes() == tables[5][:, :, 60].tobytes() and tables[0].any()
    # at the default scale too: the decisions read the centre learner only
    a, b = (run(GameParams(), AgentConfig(name, object_vector_keep=keep), 4000, 4,
                keep_agent=True) for keep in (0, 5))
    assert np.array_equal(a.reward, b.reward)
    assert a.agent.table(spec.name)[:, :, 0].tobytes() == b.agent.table(spec.name)[:, :, 60].tobytes()


def test_kept_learners_names_and_errors():
    full = parse_maps("O7v2")[0]
    assert (full.keep, full.num_learners, full.learners) == (0, 1, (24,))
    sq = full.with_keep(1)
    assert sq.learners == (16, 17, 18, 23, 24, 25, 30, 31, 32) and sq.column(24) == 4
    assert sq.column(0) is None and full.with_keep(99).keep == 3  # clipped: all 49
    assert full.with_keep(3).keeps_all and full.with_keep(3).column(10) == 10
    assert parse_maps("N7")[0].with_keep(4).keep == 0  # place maps keep every learner
    assert sq.table_floats == 49 * 4 * 4 * 9
    a = make_agent(AgentConfig("N3+O7", object_vector_keep=1), P)
    assert a.num_learners == 9 + 9 and a.mapset.learner_label("learner_13") == "O7[3,3]"
    assert a.mapset.learner_index("O7[2,4]") == 9 + 2 and a.mapset.target(11) == (1, 18)
    assert a.learner("O7[3,3]").shape == (49, 4) and a.value_map("O7[2,2]").shape == (7, 7)
    with pytest.raises(ValueError, match=r"'O7\[0,0\]' was not kept.*object_vector_keep.*e\.g\. 3"):
        a.mapset.learner_index("O7[0,0]")
    with pytest.raises(ValueError, match="object_vector_keep=-1"):
        AgentConfig("O7", object_vector_keep=-1)
    # the arbiter reads the centre column of whichever square is kept
    arrays = make_agent(AgentConfig("O7", object_vector_keep=1), P).arrays
    st, kt, nst = arrays.stream_buffers()
    es, ek = arrays.eoi_buffers()
    body = np.array([100.0, 100.0, 0.0, 0.0])
    eois = np.array([[100.0, 100.0, 1.0], [150.0, 100.0, 1.0], [10.0, 230.0, 1.0]])
    observe_streams(arrays.mi, arrays.mf, body, eois[:, :2].copy(), st, kt, nst)
    observe_eois(arrays.mi, arrays.mf, eois, st, es, ek)
    far = cell(10.0 - 100.0, 230.0 - 100.0, 7)
    assert kt[0, :3].tolist() == [4, 5, -1 - far] and ek[0, :3].tolist() == [4, 4, 4]


def test_an_old_checkpoint_with_all_learners_still_loads(tmp_path):
    import json

    a = run(GameParams(num_creeps=3), AgentConfig("N3+O5v2", object_vector_keep=2), 3000, 2,
            keep_agent=True).agent
    assert a.extent == (226.0, 226.0) and a.radius == 12.0
    path = save(a, tmp_path / "new.npz")
    # what the code before object_vector_keep wrote: every m² learner, no such field, format 2
    # (no visit counts)
    with np.load(path, allow_pickle=False) as z:
        meta, tables = json.loads(str(z["metadata"])), z["tables"]
    del meta["agent"]["object_vector_keep"]
    meta["format_version"] = 2
    for key in ("alpha_schedule", "alpha_min", "alpha_power", "alpha_delay"):
        meta["agent"].pop(key, None)
    np.savez(tmp_path / "old.npz", tables=tables, metadata=np.array(json.dumps(meta)))
    b = load(tmp_path / "old.npz")
    assert b.config.object_vector_keep == 2 and b.table("O5v2").shape == (100, 4, 25)
    # it steers as it did: that code scaled O5 by 25 (m²), carried into the weight
    assert b.scales[0] == 9.0 and b.scales[1] == pytest.approx(25.0, rel=1e-15)
    assert b.config.object_vector_weight == pytest.approx((2 * 238 / 226) ** 2, rel=1e-15)
    assert b.q.tobytes() == a.q.tobytes() and b.mapset.learner_label(9) == "O5v2[0,0]"
    c = load(save(make_agent(AgentConfig("O5"), P), tmp_path / "centre.npz"))
    assert c.config.object_vector_keep == 0 and c.q.size == 25 * 4


def test_every_map_is_scaled_by_its_receptive_field():
    # board area over cell area: N<n> n² exactly (so place maps steer as ever); an O<m> cell
    # is 2E/m wide (E = W - r = 238 px), so O<m> is ((W - 2r) m / 2E)², about (m / 2.1)²
    from horde.arbiter import map_scales

    board = Board(P.extent)
    o11 = (226 * 11 / 476) ** 2
    assert map_scales("N3+N7+O11+O11v5", "area", board).tolist() == [9.0, 49.0, o11, o11]
    assert map_scales("N7+O11", "n", board).tolist() == [7.0, math.sqrt(o11)]
    assert map_scales("N7+O11", "one", board).tolist() == [1.0, 1.0]
    wide = Board((400 - 38, 300 - 38), radius=19.0)  # 400 x 300: E = (381, 281)
    assert map_scales("O5", "area", wide)[0] == pytest.approx((362 * 5 / 762) * (262 * 5 / 562))
    a = make_agent(AgentConfig("N7v3+O11v5"), P)
    assert a.scales.tolist() == [49.0, o11] and 26 < o11 < 28  # O11 scales like an N5.2


def test_a_board_of_plain_numbers_without_a_radius_serves_place_maps_only():
    # horde knows no game's radius rule: off the default extent, r is a number the caller gives
    assert Board().radius == P.radius == 12.0 and Board((100.0, 100.0)).radius is None
    assert MapArrays("N5v2", Board((100.0, 100.0))).mf[0, :2].tolist() == [100.0, 100.0]
    with pytest.raises(ValueError, match="radius"):
        MapArrays("O5", Board((100.0, 100.0)))
    g = GameParams(width=124, height=124)
    assert MapArrays("O5", Board(g.extent, radius=board_radius(g.extent))).mf[0, :2].tolist() == \
        [124 - g.radius] * 2
