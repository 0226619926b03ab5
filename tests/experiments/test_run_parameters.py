"""The candidate causes as run parameters: the three doors agree under non-default values,
defaults keep today's results bit for bit, bad values are refused before any work."""
import hashlib

import numpy as np
import pytest

from envs.horde_env import WaterWorldHordeEnv
from envs.waterworld import WaterWorldEnv
from envs.waterworld.params import GameParams
from experiments import config, store
from experiments.jobs import batch
from experiments.jobs.pettingzoo_policy import HordePolicy, play
from experiments.jobs.run import run
from horde.agents import AgentConfig, make_agent

# Non-default values of every parameter at once (fps 41.667: dt = 24 ms).
GAME = dict(frame_skip=2, fps=41.667, reward_win=0.0)
AGENT = AgentConfig(name="N3+N7", learn_on="cell_change", alpha=0.2)


def _gym_door(game, agent_config, steps, seed, num_creeps=8):
    env = WaterWorldEnv(num_creeps=num_creeps, **game)
    obs, _ = env.reset(seed=seed)
    agent = make_agent(agent_config, env.params.extent, seed)
    rewards = np.zeros(steps, dtype=np.int8)
    frames = 0
    for t in range(steps):
        a = agent.act(obs)
        nxt, r, _, _, info = env.step(a)
        agent.learn(obs, a, nxt, info)
        obs = nxt
        rewards[t] = r
        frames += info["frames"]
    return rewards, frames, env, agent


@pytest.mark.parametrize("creeps, seed", [(8, 3), (1, 4)])  # one creep: many wins cut decisions short
def test_three_doors_agree_under_non_default_values(creeps, seed):
    steps = 3000
    fast = run(GameParams(num_creeps=creeps, **GAME), AGENT, steps, seed, keep_agent=True)
    rewards, frames, env, agent = _gym_door(GAME, AGENT, steps, seed, creeps)
    assert np.array_equal(fast.reward, rewards)
    assert np.array_equal(fast.agent.q, agent.q) and fast.agent.steps == agent.steps
    assert fast.frames == frames and (fast.good, fast.bad, fast.resets) == (
        env.state.good, env.state.bad, env.state.resets)
    # PettingZoo: the env takes the same game parameters, the policy the same agent config
    penv = WaterWorldHordeEnv(resolutions=AGENT.resolutions, num_creeps=creeps, **GAME)
    policy = HordePolicy(penv, AGENT, seed=seed)
    trace = play(penv, policy, steps, seed=seed)
    assert np.array_equal(trace, fast.reward.astype(np.float64))
    assert np.array_equal(policy.agent.q, fast.agent.q) and policy.agent.steps == fast.agent.steps
    assert fast.reward.any()
    # each board reset (a win or a dead board) cuts one decision short, by one or two frames
    assert 2 * steps - 2 * fast.resets <= fast.frames <= 2 * steps - (fast.resets > 0)
    if creeps == 1:
        assert fast.resets >= 5 and fast.agent.steps < steps  # dead boards taught nothing


def test_the_parameters_change_the_run():
    base = run(GameParams(), AgentConfig("N7"), 3000, 1, keep_agent=True)
    for game, agent in [(dict(frame_skip=2), {}), (dict(fps=41.667), {}), ({}, dict(learn_on="cell_change"))]:
        other = run(GameParams(**game), AgentConfig("N7", **agent), 3000, 1, keep_agent=True)
        assert not np.array_equal(other.agent.q, base.agent.q), (game, agent)
    assert base.frames == 3000 - 0  # one frame per decision (no dead board in this run)


# Digests of runs made with the code before these parameters existed (commit 7130be1):
# run(GameParams(), AgentConfig(name), 20000, 11, keep_agent=True) -> sha256[:16] of the
# reward trace and of the tables.
TODAY = {"brownian": ("76d3986213b20d04", None),
         "N7": ("1b72d39524c9ead2", "b40f414373312cad"),
         "N3+N7+N23": ("e7469c4200526e69", "5584410bbe1a582d")}


def _digest(game, agent, name):
    r = run(GameParams(**game), AgentConfig(name, **agent), 20000, 11, keep_agent=True)
    q = None if name == "brownian" else hashlib.sha256(r.agent.q.tobytes()).hexdigest()[:16]
    return hashlib.sha256(r.reward.tobytes()).hexdigest()[:16], q


@pytest.mark.parametrize("game, agent", [
    ({}, {}),
    (dict(frame_skip=1), {}),
    (dict(fps=50.0), {}),
    (dict(reward_win=5.0), {}),
    ({}, dict(learn_on="step")),
    ({}, dict(alpha_schedule="constant")),
    ({}, dict(alpha_schedule="constant", alpha_min=0.05, alpha_power=0.9)),
], ids=["all-defaults", "frame_skip=1", "fps=50.0", "reward_win=5", "learn_on=step",
        "alpha_schedule=constant", "constant-ignores-its-parameters"])
@pytest.mark.parametrize("name", ["N7", "N3+N7+N23", "brownian"])
def test_every_default_keeps_todays_results(game, agent, name):
    assert _digest(game, agent, name) == TODAY[name]


def test_config_fields_set_toml_and_manifest(tmp_path):
    cfg = config.build_config("multi-res", set_items=["frame_skip=3", "fps=41.667", "learn_on=cell_change",
                                                      "reward_win=0"])
    rc = cfg.run_config("N7")
    assert rc.game_params() == GameParams(frame_skip=3, fps=41.667, reward_win=0.0)
    assert rc.agent_config().learn_on == "cell_change"
    toml = tmp_path / "c.toml"
    toml.write_text('fps = 25\nframe_skip = 2\nlearn_on = "cell_change"\n')
    t = config.build_config("multi-res", toml_path=toml)
    assert (t.fps, t.frame_skip, t.learn_on) == (25.0, 2, "cell_change") and isinstance(t.fps, float)
    assert config.from_dict(cfg.to_dict()) == cfg
    # a manifest written before the fields existed reads as their defaults: resumable
    old = {k: v for k, v in config.PRESETS["multi-res"].to_dict().items() if k not in ("frame_skip", "learn_on")}
    old["fps"] = 50
    assert config.diff_configs(old, config.PRESETS["multi-res"].to_dict()) == []
    assert config.diff_configs(old, cfg.to_dict())  # but not as another configuration


# A non-default step-size schedule (docs/long-runs.md), with a map of several streams.
VISITS = dict(alpha_schedule="visits", alpha=0.3, alpha_min=0.02, alpha_power=0.7, alpha_delay=5.0)


@pytest.mark.parametrize("name, extra", [("N3+N7v3", {}), ("N3+O7", {}),
                                         ("N3+N7", dict(learn_on="cell_change"))])
def test_three_doors_agree_under_the_visits_schedule(name, extra):
    steps, seed = 3000, 6
    cfg = AgentConfig(name=name, **VISITS, **extra)
    fast = run(GameParams(), cfg, steps, seed, keep_agent=True)
    rewards, _, _, agent = _gym_door({}, cfg, steps, seed)
    assert np.array_equal(fast.reward, rewards)
    assert np.array_equal(fast.agent.q, agent.q) and np.array_equal(fast.agent.counts, agent.counts)
    penv = WaterWorldHordeEnv(maps=name)
    policy = HordePolicy(penv, cfg, seed=seed)
    trace = play(penv, policy, steps, seed=seed)
    assert np.array_equal(trace, fast.reward.astype(np.float64))
    assert np.array_equal(policy.agent.q, fast.agent.q)
    assert np.array_equal(policy.agent.counts, fast.agent.counts)
    # the schedule made a difference, and the counts are those of the updates made
    const = run(GameParams(), AgentConfig(name=name, alpha=0.3, **extra), steps, seed,
                keep_agent=True)
    assert not np.array_equal(const.agent.q, fast.agent.q)
    assert fast.agent.counts.max() > 10 and fast.reward.any()  # the step sizes decayed


def test_schedule_fields_set_toml_and_manifest(tmp_path):
    cfg = config.build_config("multi-res", set_items=["alpha_schedule=visits", "alpha_min=0.005",
                                                      "alpha_power=0.75", "alpha_delay=40"])
    ac = cfg.run_config("N7").agent_config()
    assert (ac.alpha_schedule, ac.alpha_min, ac.alpha_power, ac.alpha_delay) == (
        "visits", 0.005, 0.75, 40.0)
    toml = tmp_path / "c.toml"
    toml.write_text('alpha_schedule = "visits"\nalpha_min = 0.005\nalpha_power = 0.75\n'
                    'alpha_delay = 40\n')
    assert config.build_config("multi-res", toml_path=toml) == cfg
    assert config.from_dict(cfg.to_dict()) == cfg
    # manifests written before the schedule existed read as the constant default: resumable
    old = {k: v for k, v in config.PRESETS["multi-res"].to_dict().items()
           if k not in ("alpha_schedule", "alpha_min", "alpha_power", "alpha_delay")}
    assert config.diff_configs(old, config.PRESETS["multi-res"].to_dict()) == []
    assert any(d.startswith("alpha_schedule") for d in config.diff_configs(old, cfg.to_dict()))
    # the run parameters' defaults are the agent's
    assert {k: getattr(config.RunParameters(), k) for k in VISITS if k != "alpha"} == {
        k: getattr(AgentConfig(), k) for k in VISITS if k != "alpha"} | {"alpha_schedule": "constant"}
    store.prepare_dir(tmp_path / "out", cfg)
    assert store.manifest_config(tmp_path / "out") == cfg


@pytest.mark.parametrize("item, words", [
    ("alpha_power=0", r"alpha_power=0.0 must be in \(0, 1\]"),
    ("alpha_schedule=visits,alpha_min=0.2", r"alpha_min=0.2 must be in \[0, alpha\] \(alpha=0.1\)"),
    ("alpha_schedule=later", "alpha_schedule='later' must be one of constant, visits"),
    ("alpha_min=-1", r"alpha_min=-1.0 must be in \[0, alpha\]"),
    ("alpha_delay=0", "alpha_delay=0.0 must be a number >= 1"),
])
def test_bad_schedules_are_refused_by_the_config(item, words):
    with pytest.raises(ValueError, match=words):
        config.build_config("multi-res", set_items=item.split(","))


@pytest.mark.parametrize("item, words", [
    ("frame_skip=0", "frame_skip=0 must be an integer >= 1"),
    ("fps=0", "fps=0.0 must be a number > 0"),
    ("learn_on=sometimes", "learn_on='sometimes' must be one of step, cell_change"),
    ("frame_skip=two", "frame_skip='two': expected an integer"),
])
def test_bad_values_are_refused_by_the_config(item, words):
    with pytest.raises(ValueError, match=words):
        config.build_config("multi-res", set_items=[item])


def test_int8_bound_counts_the_frames():
    with pytest.raises(ValueError, match="frame_skip \\* num_creeps"):
        config.build_config("multi-res", set_items=["frame_skip=20"])
    with pytest.raises(ValueError, match="frame_skip \\* num_creeps"):
        run(GameParams(frame_skip=20), AgentConfig("N3"), 10, 0)


def test_run_files_record_frames(tmp_path):
    cfg = config.build_config("multi-res", set_items=["frame_skip=2", "steps=500", "runs=1", "agents=N3"])
    store.prepare_dir(tmp_path, cfg)
    batch.execute_run(cfg.run_config("N3"), 0, 5, tmp_path)
    d = store.load_run(store.run_path(tmp_path, "N3", 0))
    assert d["frames"] == run(cfg.run_config("N3").game_params(), AgentConfig("N3"), 500, 5).frames
    assert 900 < d["frames"] <= 1000


def test_bad_scale_weighs_bad_creeps_in_every_door_and_defaults_to_the_method():
    from horde.agents import initial_priorities
    from horde.checkpoint import load, save

    steps, seed = 3000, 8
    cfg = AgentConfig(name="N3+N7v3", bad_scale=0.25)
    assert initial_priorities(cfg, GameParams()) == (1.0, -0.25)
    assert initial_priorities(AgentConfig("N7"), GameParams()) == (1.0, -1.0)
    fast = run(GameParams(), cfg, steps, seed, keep_agent=True)
    assert fast.agent.w.tolist() == [1.0, -0.25]
    rewards, _, _, agent = _gym_door({}, cfg, steps, seed)
    assert np.array_equal(fast.reward, rewards) and np.array_equal(fast.agent.q, agent.q)
    penv = WaterWorldHordeEnv(maps="N3+N7v3")
    policy = HordePolicy(penv, cfg, seed=seed)
    assert np.array_equal(play(penv, policy, steps, seed=seed), fast.reward.astype(np.float64))
    # it changes the run; 1 is the method's rule, bit for bit
    base = run(GameParams(), AgentConfig(name="N3+N7v3"), steps, seed, keep_agent=True)
    assert not np.array_equal(base.reward, fast.reward)
    same = run(GameParams(), AgentConfig(name="N3+N7v3", bad_scale=1.0), steps, seed, keep_agent=True)
    assert np.array_equal(base.reward, same.reward) and np.array_equal(base.agent.q, same.agent.q)
    # checkpoints keep it
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        back = load(save(fast.agent, f"{d}/a.npz"))
    assert back.config.bad_scale == 0.25 and back.w.tolist() == [1.0, -0.25]
    # refused out of range, and with priorities that are not static
    with pytest.raises(ValueError, match=r"bad_scale=-1.*out of range"):
        AgentConfig("N7", bad_scale=-1)
    with pytest.raises(ValueError, match="static priorities only"):
        AgentConfig("N7", bad_scale=0.5, priorities="learned")
    with pytest.raises(ValueError, match="bad_scale"):
        config.validate(config.build_config("multi-res", set_items=["bad_scale=0.5",
                                                                     "priorities=oracle"]))
