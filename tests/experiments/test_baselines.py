"""Baselines (docs/baselines.md): mono-N<n>'s loop, the config groups, the job machinery, SB3's adapter.

The SB3 tests need the optional extra (``pip install -e ".[baselines]"``) and are
skipped, saying so, without it; everything else runs in the default install.
"""
import dataclasses

import numpy as np
import pytest

from envs.waterworld.core import CKIND, CX, CY, DEAD_BOARD, PLAY_ON, deal_board, game_step
from envs.waterworld.params import GameParams
from experiments import config, store
from experiments.jobs import batch, mono_run
from experiments.baseline_config import DQNParams, MonoParams, tuning_set_items
from experiments.seeds import run_seed
from horde import mono
from horde.agents import agent_generator

GP = GameParams()


# --------------------------------------------------------------------------- mono-N<n>
def _plain_mono_run(n, params, steps, seed):
    """The loop of experiments.jobs.mono_run written out in Python around the same kernels."""
    kp = GP.kernel_params()
    game_rng = np.random.Generator(np.random.PCG64(seed))
    player = np.zeros(4)
    creeps = np.zeros((GP.num_creeps, 7))
    deal_board(kp, player, creeps, game_rng)
    rng = agent_generator(seed)
    q = mono.allocate_table(n)
    ex, ey = GP.extent
    buf = np.zeros(4)
    rewards = []
    for _ in range(steps):
        rows = np.ascontiguousarray(creeps[:, [CX, CY, CKIND]])
        s = mono.joint_state(player[0], player[1], rows, n, ex, ey)
        a = mono.mono_action(q, s, params.epsilon, rng, buf)
        reward, _g, _b, status = game_step(kp, player, creeps, a, game_rng)
        if status != DEAD_BOARD:
            rows = np.ascontiguousarray(creeps[:, [CX, CY, CKIND]])
            s2 = mono.joint_state(player[0], player[1], rows, n, ex, ey)
            mono.q_learning_update(q, s, a, np.float32(reward), s2, np.float32(params.alpha),
                                   np.float32(params.gamma))
        if status != PLAY_ON:
            deal_board(kp, player, creeps, game_rng)
        rewards.append(int(reward))
    return np.array(rewards, dtype=np.int8), q


def test_mono_loop_matches_the_plain_loop_bit_for_bit():
    params = MonoParams(alpha=0.3, gamma=0.9, epsilon=0.05)
    res = mono_run.run(GP, "mono-N3", params, 3000, 11, keep_table=True)
    ref_reward, ref_q = _plain_mono_run(3, params, 3000, 11)
    assert np.array_equal(res.reward, ref_reward) and res.agent.tobytes() == ref_q.tobytes()
    assert res.agent.any()  # it learnt something: the comparison is not between two zero tables


def test_mono_run_is_deterministic_and_depends_on_the_seed():
    a = mono_run.run(GP, "mono-N7", MonoParams(), 5000, 4)
    b = mono_run.run(GP, "mono-N7", MonoParams(), 5000, 4)
    c = mono_run.run(GP, "mono-N7", MonoParams(), 5000, 5)
    assert np.array_equal(a.reward, b.reward) and (a.good, a.bad, a.resets) == (b.good, b.bad, b.resets)
    assert not np.array_equal(a.reward, c.reward)
    assert a.reward.sum() == a.good - a.bad + 5 * int(np.count_nonzero(a.reward >= 4))


@pytest.mark.parametrize("kwargs, match", [
    (dict(agent="N7"), "named 'mono-N<k>'"),
    (dict(agent="mono-N0"), r"integer in \[1, 20\]"),
    (dict(agent="mono-N25"), r"integer in \[1, 20\]"),
    (dict(params=MonoParams(alpha=0.0)), r"mono.alpha=0.0 must be in \(0, 1\]"),
    (dict(params=MonoParams(epsilon=2.0)), r"mono.epsilon=2.0 must be in \[0, 1\]"),
    (dict(params=DQNParams()), "must be a MonoParams"),
    (dict(steps=-1), "steps must be an int >= 0"),
    (dict(seed=-3), "seed must be an int >= 0"),
])
def test_mono_run_bad_input(kwargs, match):
    args = dict(game_params=GP, agent="mono-N7", params=MonoParams(), steps=10, seed=0) | kwargs
    with pytest.raises(ValueError, match=match):
        mono_run.run(**args)


# --------------------------------------------------------------------------- config
def test_dotted_fields_are_parsed_against_their_types():
    cfg = config.build_config("baselines", set_items=[
        "dqn.learning_rate=5e-4", "ppo.n_steps=512", "ppo.linear_schedule=true", "mono.alpha=0.2",
        "dqn.net_arch=256,256"])
    assert cfg.dqn.learning_rate == 5e-4 and cfg.ppo.n_steps == 512 and cfg.ppo.linear_schedule is True
    assert cfg.mono.alpha == 0.2 and cfg.dqn.net_arch == "256,256"
    assert cfg.dqn.gamma == DQNParams().gamma  # the rest of the group untouched
    assert config.from_dict(cfg.to_dict()) == cfg  # a manifest round trip
    for agent in config.PRESETS["baselines"].agents:
        config.validate_agent_name(agent)


@pytest.mark.parametrize("item, match", [
    ("dqn.learning_rate=fast", r"dqn.learning_rate='fast': expected a number"),
    ("ppo.n_steps=1.5", r"ppo.n_steps='1.5': expected an integer"),
    ("dqn.nope=1", r"unknown config key 'dqn.nope'; valid keys of dqn: dqn.learning_rate"),
    ("dqn=1", r"'dqn' is a group of fields: set one of dqn.learning_rate"),
    ("mono.gamma=1.5", r"mono.gamma=1.5 must be in \[0, 1\]"),
    ("dqn.net_arch=64,x", r"net_arch='64,x': expected comma-separated layer widths"),
    ("agents=mono-N21", r"mono resolution N must be an integer in \[1, 20\]"),
    ("agents=mono-7", r"unknown agent 'mono-7'.*'mono-N<k>', 'dqn', 'ppo'"),
])
def test_bad_baseline_settings_are_refused(item, match):
    with pytest.raises(ValueError, match=match):
        config.build_config("baselines", set_items=[item])


def test_toml_tables_and_old_manifests(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[dqn]\nlearning_rate = 0.001\ntrain_freq = 16\n[ppo]\nn_epochs = 4\n")
    cfg = config.build_config("baselines", toml_path=p)
    assert (cfg.dqn.learning_rate, cfg.dqn.train_freq, cfg.ppo.n_epochs) == (0.001, 16, 4)
    # a manifest written before the groups existed resumes (missing group = its defaults) ...
    old = {k: v for k, v in config.ExperimentConfig().to_dict().items() if k not in ("mono", "dqn", "ppo")}
    assert config.diff_configs(old, config.ExperimentConfig().to_dict()) == []
    # ... but a changed group field is a difference
    diffs = config.diff_configs(old, config.apply(config.ExperimentConfig(), {"dqn.gamma": 0.9}).to_dict())
    assert len(diffs) == 1 and diffs[0].startswith("dqn:")


def test_tuning_set_items_reach_the_config():
    cfg = config.build_config("baselines", set_items=tuning_set_items("ppo", "cartpole"))
    assert (cfg.ppo.n_steps, cfg.ppo.n_epochs, cfg.ppo.linear_schedule) == (256, 20, True)
    with pytest.raises(ValueError, match="no tuning dqn/nope"):
        tuning_set_items("dqn", "nope")


# --------------------------------------------------------------------------- jobs
CFG = config.validate(dataclasses.replace(config.PRESETS["baselines"], agents=("brownian", "mono-N3", "N3"),
                                          runs=2, steps=1500, seed=3))


def test_execute_run_of_mono_writes_cpu_seconds(tmp_path):
    rc = CFG.run_config("mono-N3")
    seed = run_seed(CFG.seed, "mono-N3", 1)
    meta = batch.execute_run(rc, 1, seed, tmp_path)
    d = store.load_run(store.run_path(tmp_path, "mono-N3", 1))
    ref = mono_run.run(GP, "mono-N3", CFG.mono, 1500, seed)
    assert np.array_equal(d["reward"], ref.reward) and meta["total"] == int(ref.reward.sum())
    assert 0.0 <= d["cpu_seconds"] < 5.0
    assert batch.task_memory("mono-N3") > 3 ** 6 * 16 and batch.task_memory("dqn") > batch.task_memory("N3")
    with pytest.raises(ValueError, match="--checkpoint saves neoRL agents only"):
        batch.execute_run(rc, 0, seed, tmp_path / "c", checkpoint=True)


def test_baselines_job_through_ray(ray_session, tmp_path):
    out = tmp_path / "b"
    outcome = batch.run_experiment(CFG, out, progress=False)
    assert (outcome.done, outcome.failed) == (6, {})
    agent = store.load_agent(out, "mono-N3")
    assert agent["reward"].shape == (2, 1500) and np.isfinite(agent["cpu_seconds"]).all()
    again = batch.run_experiment(CFG, out, progress=False)
    assert (again.done, again.skipped) == (0, 6)
    one = tmp_path / "one"  # one run in flight at a time == two
    batch.run_experiment(CFG, one, workers=1, progress=False, min_task_seconds=0)
    for a in CFG.agents:
        assert np.array_equal(store.load_agent(one, a)["reward"], store.load_agent(out, a)["reward"])


# --------------------------------------------------------------------------- SB3
SB3_REASON = "Stable-Baselines3 is the optional extra: pip install -e '.[baselines]'"


def test_sb3_agents_without_the_extra_fail_before_ray(tmp_path, monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "stable_baselines3", None)  # as if not installed
    monkeypatch.setattr(batch, "init_ray", lambda *a, **k: pytest.fail("Ray started"))
    cfg = config.build_config("baselines", overrides={"agents": ("dqn",), "runs": 1, "steps": 10})
    with pytest.raises(ValueError, match=r'pip install -e "\.\[baselines\]"'):
        batch.run_experiment(cfg, tmp_path / "x", progress=False)
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("agent", ["dqn", "ppo"])
def test_sb3_run_through_the_results_layout(ray_session, tmp_path, agent):
    pytest.importorskip("stable_baselines3", reason=SB3_REASON)
    from experiments.jobs import sb3

    cfg = config.build_config("baselines", overrides={"agents": (agent,), "runs": 1, "steps": 2000},
                              set_items=["ppo.n_steps=512"])
    out = tmp_path / agent
    outcome = batch.run_experiment(cfg, out, progress=False)
    assert (outcome.done, outcome.failed) == (1, {})
    d = store.load_run(store.run_path(out, agent, 0))
    assert d["reward"].shape == (2000,) and d["reward"].dtype == np.int8 and d["cpu_seconds"] > 0.0
    assert int(d["reward"].sum()) == d["good"] - d["bad"] + 5 * int(np.count_nonzero(d["reward"] >= 4))
    # the same seed in this process gives the same trace (the seeds rule, nothing else)
    rc = cfg.run_config(agent)
    again = sb3.run(rc.game_params(), agent, getattr(rc, agent), 2000, d["seed"])
    assert np.array_equal(again.reward, d["reward"])


@pytest.mark.parametrize("agent", ["dqn", "ppo"])
def test_sb3_run_under_moving_rewards_swaps_at_the_step(agent):
    """A swapped SB3 run equals its control (same seed) up to the swap, and pays the other
    kind after it: a GOOD capture costs reward_bad from then on."""
    pytest.importorskip("stable_baselines3", reason=SB3_REASON)
    from experiments.jobs import sb3

    hp = DQNParams() if agent == "dqn" else dataclasses.replace(config.PPOParams(), n_steps=512)
    swap, steps, seed = 1000, 2000, 3
    ctl = sb3.run(GP, agent, hp, steps, seed)
    sw = sb3.run(dataclasses.replace(GP, swap_rewards_at=swap), agent, hp, steps, seed)
    assert np.array_equal(sw.reward[:swap], ctl.reward[:swap])
    assert not np.array_equal(sw.reward[swap:], ctl.reward[swap:])


def test_sb3_observation_is_scaled_to_about_unit_range():
    pytest.importorskip("stable_baselines3", reason=SB3_REASON)
    from experiments.jobs import sb3

    env, recorder = sb3.make_env(GP, 500)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    seen = [obs]
    for _ in range(500):
        obs, *_ = env.step(int(rng.integers(4)))
        seen.append(obs)
    seen = np.array(seen)
    assert seen.dtype == np.float32 and np.abs(seen).max() <= 1.0 + 1e-6
    assert np.abs(seen[:, :2]).max() > 0.3  # positions use the range
    assert recorder.t == 500


# --------------------------------------------------------------------------- report
def test_baselines_report_names_settings_and_draws(tmp_path, capsys):
    from experiments import cli
    from experiments.analysis import baseline_report

    cfg = config.build_config("baselines", set_items=tuning_set_items("dqn", "cartpole"))
    assert baseline_report.setting_of(cfg, "dqn") == "cartpole"
    assert baseline_report.setting_of(cfg, "ppo") == "default"
    assert baseline_report.setting_of(config.apply(cfg, {"ppo.n_epochs": 3}), "ppo") == "custom"
    out = tmp_path / "r"
    small = dataclasses.replace(CFG, agents=("brownian", "mono-N3"), runs=2, steps=800)
    for agent in small.agents:
        store.prepare_dir(out, small)
        for i in range(2):
            batch.execute_run(small.run_config(agent), i, run_seed(small.seed, agent, i), out)
    fig = tmp_path / "f.png"
    assert cli.main(["baselines-report", str(out), "--figure", str(fig)]) == 0
    text = capsys.readouterr().out
    assert "| mono-N3 | alpha=0.3, gamma=0.9, epsilon=0.0 | 2 |" in text and "GOOD / BAD caught" in text and fig.stat().st_size > 10_000
    assert cli.main(["baselines-report", str(tmp_path / "none")]) == 2


def test_sweep_base_takes_dotted_set_items():
    from experiments.jobs import sweep

    base = sweep.build_base("baselines", set_items=["mono.alpha=0.2", "dqn.batch_size=64"])
    assert (base.mono.alpha, base.dqn.batch_size) == (0.2, 64)
