"""The PettingZoo door: conformance tests, seeding, rewards, episodes, rendering, bad input."""
import pickle
import warnings

import numpy as np
import pettingzoo
import pytest
from packaging.version import Version
from gymnasium import spaces
from pettingzoo.test import (api_test, max_cycles_test, parallel_api_test, parallel_seed_test,
                             render_test)
from pettingzoo.utils.conversions import parallel_to_aec

import envs  # noqa: F401  (registers horde/waterworld_horde-v0)
from envs import horde_env
from envs.horde_env import ARBITER, LearnerInfo, WaterWorldHordeEnv
from envs.waterworld import GameParams, WaterWorldEnv

# api_test compares every agent's spaces and observations with the first agent's: a Box
# arbiter beside Discrete learners of three sizes (0-d observations) draws exactly these.
EXPECTED_API_WARNINGS = {
    "The class of observation spaces is different between two agents",
    "Agents have different observation space sizes",
    "Observations have different number of dimensions",
    # A learner observing cell 0 (the top-left cell; for an object-vector learner of one
    # creep, its one stream there) sees an all-zero array: a valid observation, which
    # api_test warns about whenever its random play happens to put it there.
    "Observation numpy array is all zeros.",
}


def random_actions(env, rng):
    """Every live agent's action from ``rng`` (arbiter and learners alike)."""
    thrusts = rng.integers(0, 4, size=len(env.agents)).tolist()
    return dict(zip(env.agents, thrusts))


def chase(arbiter_obs):
    """Thrust towards the first GOOD creep (away from a BAD one): wins boards quickly."""
    x, y = arbiter_obs[:2]
    creeps = arbiter_obs[4:].reshape(-1, 3)
    good = creeps[creeps[:, 2] > 0]
    cx, cy, _ = good[0] if len(good) else creeps[0]
    dx, dy = (cx - x, cy - y) if len(good) else (x - cx, y - cy)
    return (2 if dx > 0 else 1) if abs(dx) > abs(dy) else (3 if dy > 0 else 0)


def plain(out):
    """A step's (or reset's) dicts as plain Python values, comparable with ==."""
    converted = []
    for d in out:
        row = {}
        for agent, v in d.items():
            if isinstance(v, np.ndarray):
                v = (v.dtype.str, v.shape, v.tolist())
            elif isinstance(v, dict):
                v = {k: (x.tolist() if isinstance(x, np.ndarray) else x) for k, x in v.items()}
            row[agent] = v
        converted.append(row)
    return converted


def test_588_agents_named_and_looked_up():
    env = WaterWorldHordeEnv()
    assert len(env.possible_agents) == 588
    assert env.possible_agents[0] == ARBITER
    assert env.possible_agents[1:] == [f"learner_{i}" for i in range(587)]
    assert env.learner_label("learner_12") == "N7[0,3]"
    assert env.agent_name("N7[0,3]") == "learner_12"
    assert env.learner_location("learner_12") == (7, 0, 3)
    assert env.learner_location("N23[22,22]") == (23, 22, 22)
    assert env.agent_name("N23[22,22]") == "learner_586"
    assert env.map_agents(3) == [f"learner_{i}" for i in range(9)]
    with pytest.raises(ValueError, match="unknown learner"):
        env.learner_location("N5[0,0]")


def test_spaces_built_once_with_the_right_types():
    env = WaterWorldHordeEnv()
    gym_env = WaterWorldEnv()
    arb = env.observation_space(ARBITER)
    assert arb is env.observation_space(ARBITER) and isinstance(arb, spaces.Box)
    assert arb == gym_env.observation_space
    assert env.action_space(ARBITER) == spaces.Discrete(4)
    for name, n in (("learner_0", 3), ("learner_9", 7), ("learner_586", 23)):
        assert env.observation_space(name) is env.observation_space(name)
        assert env.observation_space(name) == spaces.Discrete(n * n)
        assert env.action_space(name) is env.action_space(name)
        assert env.action_space(name) == spaces.Discrete(4)
    assert WaterWorldHordeEnv(noop=True).action_space(ARBITER) == spaces.Discrete(5)


def test_parallel_api_test_200_cycles_588_agents():
    env = WaterWorldHordeEnv()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(env, num_cycles=200)
    assert [str(w.message) for w in caught] == []


def test_aec_api_test_only_expected_warnings():
    env = parallel_to_aec(WaterWorldHordeEnv())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        api_test(env, num_cycles=10)
    messages = {str(w.message) for w in caught}
    assert messages - EXPECTED_API_WARNINGS == set()


def test_max_cycles_test():
    max_cycles_test(horde_env)


def test_render_test_and_frames():
    import matplotlib

    matplotlib.use("Agg")
    render_test(lambda render_mode=None: horde_env.env(render_mode=render_mode))
    env = WaterWorldHordeEnv(render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    plain_frame = env.render()
    assert plain_frame.shape == (250, 250, 3) and plain_frame.dtype == np.uint8
    env.render_grid = "N7"
    grid_frame = env.render()
    env.render_arrow = (1.0, 0.0)
    arrow_frame = env.render()
    assert not np.array_equal(plain_frame, grid_frame)
    assert not np.array_equal(grid_frame, arrow_frame)
    env.render_grid = 23  # any map, not only the env's
    assert not np.array_equal(env.render(), arrow_frame)


def test_same_seed_same_500_steps_different_seed_differs():
    def trajectory(seed, steps=500):
        env = WaterWorldHordeEnv()
        rng = np.random.default_rng(1000 + seed)
        outs = [plain(env.reset(seed=seed))]
        for _ in range(steps):
            outs.append(plain(env.step(random_actions(env, rng))))
        return outs

    a, b, c = trajectory(3), trajectory(3), trajectory(4)
    assert a == b
    assert a[0] != c[0]  # reset observations differ
    assert sum(x != y for x, y in zip(a, c)) > 400


def test_pettingzoo_parallel_seed_test():
    """PettingZoo's seed test on two 588-agent envs, to truncation at 200 cycles.

    PettingZoo 1.27's test stopped after one step; 1.28 steps until every agent is done,
    which at the env's default ``max_cycles`` (150,000) takes hours: give it a short episode.
    """
    cycles = []

    def short_env():
        env = WaterWorldHordeEnv(max_cycles=200)
        cycles.append(env)
        return env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_seed_test(short_env)
    assert [str(w.message) for w in caught] == []
    # both envs were stepped: from 1.28 on to truncation, under 1.27 one step
    stepped = 200 if Version(pettingzoo.__version__) >= Version("1.28") else 1
    assert [env._cycles for env in cycles] == [stepped, stepped]


def test_reset_with_the_same_seed_replays_and_no_seed_continues():
    env = WaterWorldHordeEnv()
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = [random_actions(env, rng) for _ in range(50)]
    first = [plain(env.reset(seed=9))] + [plain(env.step(a)) for a in actions]
    second = [plain(env.reset(seed=9))] + [plain(env.step(a)) for a in actions]
    assert first == second
    third = plain(env.reset())  # no seed: the generator goes on, a new board
    assert third[0][ARBITER] != first[0][0][ARBITER]


def test_game_is_the_gymnasium_envs_for_the_same_seed():
    """Same kernels, same generator: the arbiter sees exactly the Gymnasium env's game."""
    # One creep, chased: boards are won and dealt dead often, so resets are exercised too.
    env, gym_env = WaterWorldHordeEnv(num_creeps=1), WaterWorldEnv(num_creeps=1)
    obs, _ = env.reset(seed=5)
    gobs, _ = gym_env.reset(seed=5)
    assert np.array_equal(obs[ARBITER], gobs)
    rng = np.random.default_rng(5)
    resets = dead = 0
    for t in range(3000):
        a = chase(obs[ARBITER]) if t % 3 else int(rng.integers(4))
        obs, rew, term, trunc, info = env.step({ARBITER: a})
        gobs, grew, _, _, ginfo = gym_env.step(a)
        assert np.array_equal(obs[ARBITER], gobs) and rew[ARBITER] == grew
        arb = info[ARBITER]
        for key in ("captured_good", "captured_bad", "board_reset", "transition"):
            assert arb[key] == ginfo[key]
        assert np.array_equal(arb["player_before_reset"], ginfo["player_before_reset"])
        resets += arb["board_reset"]
        dead += not arb["transition"]
    assert resets > dead > 0


def test_learner_observations_rewards_and_infos():
    env = WaterWorldHordeEnv(num_creeps=1)  # chased: frequent board resets and dead boards
    obs, infos = env.reset(seed=2)
    assert set(infos) == set(env.possible_agents) and infos[ARBITER] == {}
    rng = np.random.default_rng(2)
    ms = env.mapset
    paid_total = 0
    resets = dead = 0
    for _ in range(2000):
        actions = random_actions(env, rng)
        actions[ARBITER] = chase(obs[ARBITER])
        obs, rew, term, trunc, infos = env.step(actions)
        arb = infos[ARBITER]
        cells = ms.cells(*obs[ARBITER][:2])
        next_cells = ms.cells(*arb["player_before_reset"][:2])
        for m, n in enumerate(env.resolutions):
            names = env.map_agents(n)
            values = [obs[a] for a in names]
            assert all(isinstance(v, np.ndarray) and v.shape == () and v.dtype == np.int64
                       and not v.flags.writeable for v in values)
            assert {int(v) for v in values} == {int(cells[m])}
            assert env.observation_space(names[0]).contains(values[0])
            info = infos[names[0]]
            assert isinstance(info, LearnerInfo)
            assert info == {"next_cell": int(next_cells[m]), "transition": arb["transition"],
                            "board_reset": arb["board_reset"]}
            paid = [a for a in names if rew[a] != 0.0]
            if arb["transition"]:  # one learner per map: the one whose cell the body entered
                assert paid == [names[next_cells[m]]] and rew[paid[0]] == 1.0
                paid_total += 1
            else:  # a dead board: nothing moved, nobody is paid
                assert paid == []
        resets += arb["board_reset"]
        dead += not arb["transition"]
        if arb["board_reset"]:  # s' is the post-move cell, the observation the new board's
            assert np.array_equal(obs[ARBITER][:2], [125.0, 125.0])
    assert resets > dead > 0 and paid_total == (2000 - dead) * 3
    assert infos[ARBITER]["learner_actions"].shape == (587,)


def test_learner_actions_recorded_never_applied():
    a, b = WaterWorldHordeEnv(), WaterWorldHordeEnv()
    a.reset(seed=1)
    b.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(100):
        acts = random_actions(a, rng)
        out_a = a.step(acts)
        out_b = b.step({ARBITER: acts[ARBITER]})  # learners silent
        assert np.array_equal(out_a[0][ARBITER], out_b[0][ARBITER])
        assert np.array_equal(out_a[4][ARBITER]["learner_actions"],
                              [acts[f"learner_{i}"] for i in range(587)])
        assert (out_b[4][ARBITER]["learner_actions"] == -1).all()
    partial = a.step({ARBITER: 0, "learner_3": 2, "learner_58": 1})
    recorded = partial[4][ARBITER]["learner_actions"]
    assert recorded[3] == 2 and recorded[58] == 1 and (np.delete(recorded, [3, 58]) == -1).all()


def test_learner_infos_are_read_only_and_shared_safely():
    env = WaterWorldHordeEnv()
    _, infos = env.reset(seed=0)
    info = infos["learner_0"]
    with pytest.raises(TypeError, match="read-only"):
        info["next_cell"] = 3
    with pytest.raises(TypeError, match="read-only"):
        info.update(x=1)
    assert dict(info) == info and type(dict(info)) is dict
    assert pickle.loads(pickle.dumps(info)) == info


def make_dead_board_env(ending="continuing"):
    """One creep: a seed whose first board deals it BAD, i.e. a board without GOOD creeps."""
    for seed in range(100):
        env = WaterWorldHordeEnv(resolutions=(3, 7), num_creeps=1, ending=ending)
        obs, _ = env.reset(seed=seed)
        if obs[ARBITER][6] < 0:
            return env, obs
    raise AssertionError("no seed deals a BAD creep")  # pragma: no cover


def test_dead_board_pays_no_learner_and_is_no_transition():
    env, obs = make_dead_board_env()
    before = obs[ARBITER][:4].copy()  # x, y, vx, vy
    obs, rew, term, trunc, infos = env.step({ARBITER: 2})
    arb = infos[ARBITER]
    assert arb["transition"] is False and arb["board_reset"] is True
    assert np.array_equal(arb["player_before_reset"], before)  # nothing moved
    assert all(v == 0.0 for v in rew.values())
    assert all(infos[a]["transition"] is False for a in env.learner_names)
    assert not any(term.values()) and env.agents


def test_episodic_ending_terminates_every_agent():
    env, _ = make_dead_board_env(ending="episodic")
    obs, rew, term, trunc, infos = env.step({ARBITER: 0})
    assert all(term.values()) and set(term) == set(env.possible_agents)
    assert not any(trunc.values()) and env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({ARBITER: 0})
    # A won board: the last step is a transition and pays its learners.
    env = WaterWorldHordeEnv(resolutions=(3,), num_creeps=1, ending="episodic")
    rng = np.random.default_rng(0)
    for seed in range(50):
        obs, _ = env.reset(seed=seed)
        while env.agents:
            obs, rew, term, trunc, infos = env.step({ARBITER: int(rng.integers(4))})
        if infos[ARBITER]["transition"]:
            assert rew[ARBITER] == 1.0 + 5.0 and all(term.values())
            assert sum(rew[a] for a in env.learner_names) == 1.0
            break
    else:  # pragma: no cover
        raise AssertionError("no won board in 50 seeds")


def test_truncation_at_max_cycles_for_all_agents():
    env = pettingzoo.make("parallel", "horde/waterworld_horde-v0", resolutions=(3, 7),
                          max_cycles=30)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for t in range(30):
        obs, rew, term, trunc, infos = env.step(random_actions(env, rng))
        assert all(trunc.values()) == (t == 29) and not any(term.values())
    assert env.agents == [] and set(trunc) == set(env.possible_agents)
    assert WaterWorldHordeEnv().max_cycles == 150_000


def test_registered_in_both_registries_with_keywords():
    env = pettingzoo.make("parallel", "horde/waterworld_horde-v0", resolutions=(3, 7, 23))
    assert isinstance(env, WaterWorldHordeEnv) and len(env.possible_agents) == 588
    small = pettingzoo.make("parallel", "horde/waterworld_horde-v0", resolutions=(5,),
                            width=256, height=256, num_creeps=5, reward_win=0.0)
    assert small.params == GameParams(width=256, height=256, num_creeps=5, reward_win=0.0)
    assert len(small.possible_agents) == 26
    aec = pettingzoo.make("aec", "horde/waterworld_horde-v0", resolutions="N3+N7")
    aec.reset(seed=0)
    assert aec.num_agents == 59 and aec.agent_selection == ARBITER


def test_pickle_round_trip_continues_identically():
    env = WaterWorldHordeEnv(resolutions=(3, 7, 23))
    env.reset(seed=4)
    rng = np.random.default_rng(4)
    for _ in range(100):
        env.step(random_actions(env, rng))
    clone = pickle.loads(pickle.dumps(env))
    assert pickle.loads(pickle.dumps(WaterWorldHordeEnv())).possible_agents == env.possible_agents
    for _ in range(200):
        acts = random_actions(env, rng)
        out = clone.step(acts)
        assert plain(env.step(acts)) == plain(out)
    assert not any(out[0][a].flags.writeable for a in clone.learner_names)


@pytest.mark.parametrize("resolutions", [(0,), (3, 3), (), "N3+N3", (2.5,), (1000,)])
def test_bad_resolutions_are_refused(resolutions):
    with pytest.raises(ValueError, match="resolution|map"):
        WaterWorldHordeEnv(resolutions=resolutions)


def test_bad_actions_and_calls_are_refused():
    env = WaterWorldHordeEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step({ARBITER: 0})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="unknown agent.*'learner_999'"):
        env.step({ARBITER: 0, "learner_999": 1})
    full = dict.fromkeys(env.agents, 0)
    full.pop("learner_5")
    full["player_0"] = 0
    with pytest.raises(ValueError, match="unknown agent.*'player_0'"):
        env.step(full)
    with pytest.raises(ValueError, match="must hold 'arbiter_0'"):
        env.step({"learner_0": 1})
    for bad in (4, -1, 1.5, True, None, "2"):
        with pytest.raises(ValueError, match="arbiter_0"):
            env.step({ARBITER: bad})
    for bad in (4, -1):
        acts = dict.fromkeys(env.agents, 0)
        acts["learner_7"] = bad
        with pytest.raises(ValueError, match="learner_7.*out of range"):
            env.step(acts)
        with pytest.raises(ValueError, match="learner_7.*out of range"):
            env.step({ARBITER: 0, "learner_7": bad})
    with pytest.raises(ValueError, match="learner_8"):
        env.step({ARBITER: 0, "learner_8": 1.5})
    with pytest.raises(ValueError, match="actions must be a dict"):
        env.step([0])
    assert env.cycles == 0  # nothing above was played
    env.step({ARBITER: np.int32(3), "learner_1": np.array(2)})  # numpy integers are fine
    with pytest.raises(ValueError, match="unknown agent"):
        env.observation_space("learner_587")
    with pytest.raises(ValueError, match="render_mode"):
        WaterWorldHordeEnv(render_mode="ansi")
    with pytest.raises(ValueError, match="render_grid"):
        WaterWorldHordeEnv(render_grid=0)
    with pytest.raises(ValueError, match="max_cycles"):
        WaterWorldHordeEnv(max_cycles=0)
    with pytest.raises(ValueError, match="ending"):
        WaterWorldHordeEnv(ending="sometimes")


@pytest.mark.parametrize("bad", ["1", True, 2.7, np.float64(1.0), np.bool_(True), "x"])
def test_learner_actions_follow_one_rule_on_both_paths(bad):
    """The same value is refused whether every learner answers (one pass) or one alone."""
    env = WaterWorldHordeEnv(resolutions=(3, 7))
    env.reset(seed=0)
    every = dict.fromkeys(env.agents, 0)
    every["learner_7"] = bad
    with pytest.raises(ValueError, match="learner_7.*integer"):
        env.step(every)
    with pytest.raises(ValueError, match="learner_7.*integer"):
        env.step({ARBITER: 0, "learner_7": bad})
    assert env.cycles == 0
    for good in (np.int64(1), np.uint8(3), np.array(2), 0):
        every["learner_7"] = good
        env.step(every)
        assert env.learner_actions[7] == int(good)
        env.step({ARBITER: 0, "learner_7": good})
        assert env.learner_actions[7] == int(good)


def test_cell_of_maps_body_and_creeps_without_subtracting_the_radius():
    env = WaterWorldHordeEnv(resolutions=(7,))
    obs, _ = env.reset(seed=0)
    ex, ey = env.params.extent
    assert env.cell_of(0.0, 0.0, "N7") == 0 and env.cell_of(ex, ey, 7) == 48
    for x, y, _ in obs[ARBITER][4:].reshape(-1, 3):
        col, row = min(int(x / ex * 7), 6), min(int(y / ey * 7), 6)
        assert env.cell_of(x, y, "N7") == row * 7 + col
    assert env.cell_of(*obs[ARBITER][:2], "N7") == int(obs["learner_0"])


VELOCITY_MAPS = "N3+N7v3+N5v2"


def test_velocity_maps_pass_the_parallel_and_aec_api_tests():
    env = WaterWorldHordeEnv(maps=VELOCITY_MAPS, velocity_max=300.0)
    assert len(env.possible_agents) == 1 + 9 + 49 + 25
    assert env.observation_space(env.agent_name("N7v3[0,0]")) == spaces.Discrete(49 * 9)
    assert env.observation_space(env.agent_name("N5v2[4,4]")) == spaces.Discrete(25 * 4)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(env, num_cycles=200)
    assert [str(w.message) for w in caught] == []
    aec = parallel_to_aec(WaterWorldHordeEnv(maps=VELOCITY_MAPS))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        api_test(aec, num_cycles=10)
    assert {str(w.message) for w in caught} - EXPECTED_API_WARNINGS == set()
    assert pettingzoo.make("parallel", "horde/waterworld_horde-v0", maps="N7v3+N23").maps == "N7v3+N23"


def test_velocity_maps_same_seed_same_steps_and_states_follow_the_body():
    def trajectory(seed, steps=300):
        env = WaterWorldHordeEnv(maps=VELOCITY_MAPS, num_creeps=2, velocity_max=300.0)
        rng = np.random.default_rng(seed)
        outs = [plain(env.reset(seed=seed))]
        for _ in range(steps):
            out = env.step(random_actions(env, rng))
            x, y, vx, vy = out[4][ARBITER]["player_before_reset"]
            # learner observations are the map's state s = cell * V² + velocity cell
            vcol = min(max(int(np.floor((vx + 300.0) / 600.0 * 3)), 0), 2)
            vrow = min(max(int(np.floor((vy + 300.0) / 600.0 * 3)), 0), 2)
            name = env.agent_name("N7v3[3,3]")
            assert out[4][name]["next_cell"] == env.cell_of(x, y, 7) * 9 + vrow * 3 + vcol
            paid = [a for a in env.map_agents("N7v3") if out[1][a] == 1.0]
            assert paid == ([env.map_agents("N7v3")[env.cell_of(x, y, 7)]]
                            if out[4][ARBITER]["transition"] else [])
            outs.append(plain(out))
        return outs

    a, b = trajectory(5), trajectory(5)
    assert a == b


def test_object_vector_maps_pass_the_api_tests_and_pay_their_streams():
    env = WaterWorldHordeEnv(maps="N3+O5v2", num_creeps=3)
    assert env.observation_space(env.agent_name("O5v2[2,2]")) == spaces.MultiDiscrete([100] * 3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(env, num_cycles=200)
    assert [str(w.message) for w in caught] == []
    aec = parallel_to_aec(WaterWorldHordeEnv(maps="O3+N2", num_creeps=1))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        api_test(aec, num_cycles=10)
    assert {str(w.message) for w in caught} - EXPECTED_API_WARNINGS == set()
    # each O learner is paid the number of streams that entered its cell, after the step;
    # the env has the learners the map keeps: all 25 (object_vector_keep=2), or the centre one
    env = WaterWorldHordeEnv(maps="O5", num_creeps=4, object_vector_keep=2)
    centre = WaterWorldHordeEnv(maps="O5", num_creeps=4)
    assert centre.possible_agents == [ARBITER, "learner_0"] and len(env.possible_agents) == 26
    assert centre.learner_label("learner_0") == "O5[2,2]" == env.learner_label("learner_12")
    env.reset(seed=3)
    centre.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(300):
        actions = random_actions(env, rng)
        obs, rewards, _, _, infos = env.step(actions)
        c_obs, c_rewards, _, _, c_infos = centre.step({ARBITER: actions[ARBITER]})
        body, seen = infos[ARBITER]["player_before_reset"], infos[ARBITER]["eois_before_reset"]
        cells = [min(max(int(np.floor((x - body[0] + 238) / 476 * 5)), 0), 4) +
                 5 * min(max(int(np.floor((y - body[1] + 238) / 476 * 5)), 0), 4)
                 for x, y in seen]
        name = env.agent_name("O5[2,2]")
        assert infos[name]["next_cell"].tolist() == cells
        paid = np.array([rewards[a] for a in env.map_agents("O5")])
        expect = np.bincount(cells, minlength=25) if infos[ARBITER]["transition"] else 0 * paid
        assert paid.tolist() == list(map(float, expect))
        assert c_rewards["learner_0"] == rewards[name] and c_rewards[ARBITER] == rewards[ARBITER]
        assert c_obs["learner_0"].tolist() == obs[name].tolist()
    with pytest.raises(ValueError, match="object_vector_keep=-1"):
        WaterWorldHordeEnv(maps="O5", object_vector_keep=-1)


def test_maps_and_resolutions_are_checked():
    with pytest.raises(ValueError, match="listed twice"):
        WaterWorldHordeEnv(maps="N7v3+N7v3")
    with pytest.raises(ValueError, match="velocity cells per axis"):
        WaterWorldHordeEnv(maps="N7v0")
    with pytest.raises(ValueError, match="velocity_max"):
        WaterWorldHordeEnv(maps="N7v3", velocity_max=0)
    assert WaterWorldHordeEnv(resolutions="N3+N7").maps == "N3+N7"
