"""The oracle as an agent kind: three doors, the config's grammar and refusals, the job, the reports.

The controller itself is tested on hand-made boards in tests/envs/test_oracle.py.
"""
import dataclasses

import numpy as np
import pytest

from envs.horde_env import WaterWorldHordeEnv
from envs.waterworld import GameParams, WaterWorldEnv
from experiments import cli, config, store
from experiments.analysis import baseline_report, ceiling, report
from experiments.baseline_config import OracleParams
from experiments.jobs import batch, oracle_run
from experiments.jobs.pettingzoo_policy import OraclePolicy, play
from experiments.seeds import run_seed


def _gym_door(game, params, steps, seed):
    env = WaterWorldEnv(params=game)
    obs, info = env.reset(seed=seed)
    agent = oracle_run.make_oracle(env, params)
    agent.begin(info)
    rewards = np.zeros(steps, dtype=np.int8)
    for t in range(steps):
        a = agent.act(obs)
        nxt, r, _, _, info = env.step(a)
        agent.learn(obs, a, nxt, info, reward=r)
        obs = nxt
        rewards[t] = r
    return rewards, env, agent


@pytest.mark.parametrize("game, params, seed", [
    (GameParams(), OracleParams(), 3),
    # frame_skip 2, rewards swapped mid-run (the oracle must follow what pays), 3 creeps (wins)
    (GameParams(num_creeps=3, frame_skip=2, swap_rewards_at=700), OracleParams(horizon=20, targets=2), 4),
])
def test_three_doors_give_the_same_reward_trace(game, params, seed):
    steps = 1500
    fast = oracle_run.run(game, params, steps, seed)
    rewards, env, agent = _gym_door(game, params, steps, seed)
    assert np.array_equal(fast.reward, rewards)
    assert (fast.good, fast.bad, fast.resets) == (env.state.good, env.state.bad, env.state.resets)
    penv = WaterWorldHordeEnv(resolutions=(1,), params=game, max_cycles=steps)
    trace = play(penv, OraclePolicy(penv, params), steps, seed=seed)
    assert np.array_equal(trace, fast.reward.astype(np.float64))
    # it plays: the comparison is not of idle traces; after a swap it earns from the other kind
    swap = game.swap_rewards_at or steps
    assert fast.reward[:swap].sum() > 20 and fast.reward[swap:].sum() >= (20 if swap < steps else 0)
    if game.swap_rewards_at is not None:
        assert tuple(agent.w) == (game.reward_bad, game.reward_good)


def test_the_oracle_beats_brownian_motion_by_far_and_is_deterministic():
    a = oracle_run.run(GameParams(), None, 3000, 5)
    b = oracle_run.run(GameParams(), None, 3000, 5)
    assert np.array_equal(a.reward, b.reward) and a.reward.sum() > 150  # random play: about 2
    assert not np.array_equal(oracle_run.run(GameParams(), None, 3000, 6).reward, a.reward)
    assert oracle_run.run(GameParams(), OracleParams(motion=False), 3000, 5).reward.sum() != a.reward.sum()


def test_agent_grammar_and_config():
    assert config.validate_agent_name("oracle") == "oracle" and config.agent_kind("oracle") == "oracle"
    assert config.table_bytes("oracle") == 0 and config.agent_maps("oracle") == []
    assert "oracle" in config.PRESETS["baselines"].agents
    cfg = config.build_config("baselines", overrides={"agents": ("oracle",)},
                              set_items=["oracle.horizon=30", "oracle.motion=false"])
    assert (cfg.oracle.horizon, cfg.oracle.motion) == (30, False)
    # beside another agent the agents' fields are that agent's, and the oracle ignores them
    config.build_config("baselines", overrides={"agents": ("oracle", "N3")}, set_items=["alpha=0.05"])
    assert "oracle.horizon" in batch.RUN_EPILOG and "refuses them when it runs alone" in batch.RUN_EPILOG
    # results written before the group existed resume (a missing group reads as its defaults)
    old = {k: v for k, v in config.ExperimentConfig().to_dict().items() if k != "oracle"}
    assert config.diff_configs(old, config.ExperimentConfig().to_dict()) == []
    assert config.diff_configs(old, config.apply(config.ExperimentConfig(), {"oracle.horizon": 9}).to_dict())


@pytest.mark.parametrize("agents, item, match", [
    (("oracle",), "alpha=0.05", r"alpha=0.05: the oracle is the only agent and it learns nothing"),
    (("oracle",), "mono.alpha=0.2", r"mono.alpha=0.2: the oracle is the only agent"),
    (("oracle",), "priorities=learned", r"priorities='learned': the oracle is the only agent"),
    (("N3",), "oracle.horizon=5", r"oracle.horizon=5: no agent of this experiment is the oracle"),
    (("oracle",), "oracle.horizon=0", r"oracle.horizon=0 must be an integer in \[1, 10000\]"),
    (("oracle",), "oracle.discount=1.5", r"oracle.discount=1.5 must be in \(0, 1\]"),
    (("oracle",), "oracle.repulsion_range=0", r"oracle.repulsion_range=0.0 must be a number > 0"),
    (("oracle",), "oracle.targets=-1", r"oracle.targets=-1 must be an integer in \[0, 100\]"),
    (("oracle",), "oracle.motion=maybe", r"expected a boolean"),
])
def test_bad_input_is_refused(agents, item, match):
    with pytest.raises(ValueError, match=match):
        config.build_config("baselines", overrides={"agents": agents}, set_items=[item])


def test_bad_run_arguments():
    with pytest.raises(ValueError, match="params must be an OracleParams"):
        oracle_run.run(GameParams(), {"horizon": 3}, 10, 0)
    with pytest.raises(ValueError, match="seed must be an int >= 0"):
        oracle_run.run(GameParams(), None, 10, -1)
    with pytest.raises(ValueError, match="four thrusts"):
        oracle_run.run(GameParams(noop=True), None, 10, 0)


def test_cli_runs_and_resumes(ray_session, tmp_path, capsys):
    out = tmp_path / "o"
    argv = ["run", "baselines", "--agents", "oracle", "--runs", "2", "--steps", "2000",
            "--workers", "1", "--no-progress", "--out", str(out)]
    assert cli.main(argv) == 0
    first = store.load_agent(out, "oracle")
    assert first["reward"].shape == (2, 2000) and np.isfinite(first["cpu_seconds"]).all()
    seed = run_seed(0, "oracle", 1)
    assert np.array_equal(first["reward"][1], oracle_run.run(GameParams(), None, 2000, seed).reward)
    capsys.readouterr()
    assert cli.main(argv) == 0  # resumed: nothing left to run
    assert "0 runs done, 2 already on disk" in capsys.readouterr().out
    assert np.array_equal(store.load_agent(out, "oracle")["reward"], first["reward"])
    assert cli.main(argv[:-2] + ["--set", "gamma=0.5", "--out", str(tmp_path / "x")]) == 2
    assert "gamma=0.5: the oracle is the only agent" in capsys.readouterr().err


def test_play_through_the_gymnasium_door(capsys):
    from experiments.views import play as play_view

    r = play_view.play("oracle", steps=400, seed=2, progress=False)
    assert r["agent"] == "oracle" and r["reward"] == oracle_run.run(GameParams(), None, 400, 2).reward.sum()
    assert cli.main(["play", "--agent", "oracle", "--steps", "50", "--quiet"]) == 0
    assert "oracle: 50 steps" in capsys.readouterr().out


def _results(tmp_path, agents, runs=3, steps=600):
    out = tmp_path / "r"
    cfg = dataclasses.replace(config.PRESETS["baselines"], agents=agents, runs=runs, steps=steps)
    store.prepare_dir(out, cfg)
    for agent in agents:
        for i in range(runs):
            batch.execute_run(cfg.run_config(agent), i, run_seed(cfg.seed, agent, i), out)
    return out


def test_reports_give_the_percentage_of_the_oracle(tmp_path, capsys):
    out = _results(tmp_path, ("brownian", "oracle"))
    rep = report.build_report([out])
    o = store.load_agent(out, "oracle")["reward"].sum(axis=1, dtype=np.int64)
    b = store.load_agent(out, "brownian")["reward"].sum(axis=1, dtype=np.int64)
    assert rep["agents"]["brownian"]["pct_of_oracle"] == pytest.approx(100 * b.mean() / o.mean())
    lo, hi = rep["agents"]["brownian"]["pct_of_oracle_ci95"]
    assert lo < rep["agents"]["brownian"]["pct_of_oracle"] < hi
    assert rep["agents"]["oracle"]["pct_of_oracle"] == pytest.approx(100.0)
    assert "pct_of_oracle" in rep["definitions"]
    md = report.to_markdown(rep)
    assert "% of oracle [95% CI] |" in md and "| oracle | 3 | 600 |" in md
    # the claims are about learning agents: the oracle is not one of claim 1's "neoRL agents"
    assert all("oracle" not in t["test"] for t in rep["claims"][0]["tests"])
    assert cli.main(["baselines-report", str(out)]) == 0
    text = capsys.readouterr().out
    assert "% of oracle [95% CI] |" in text and "| oracle | default | 3 |" in text
    assert ceiling.format_pct(ceiling.pct_of_oracle(o, o)).startswith("100.0%")
    # a neoRL setting names the fields set beyond the paper's four, so such runs get their own row
    cfg = config.PRESETS["modalities"]
    assert baseline_report.setting_of(cfg, "N7v3+O11v5") == "alpha=0.1, gamma=0.9, epsilon=0.0, scale=area"
    assert baseline_report.setting_of(config.apply(cfg, {"object_vector_weight": 0.03}), "N7v3+O11v5").endswith(
        ", object_vector_weight=0.03")
    assert baseline_report.setting_of(config.apply(cfg, {"oracle.horizon": 9}), "oracle") == "horizon=9"
    # without the oracle's runs, no such column
    assert "% of oracle" not in report.to_markdown(report.build_report([_results(tmp_path / "n", ("brownian",))]))


def test_percentage_of_the_oracle_is_the_ratio_of_means_with_a_bootstrap_interval():
    rng = np.random.default_rng(0)
    oracle, agent = rng.normal(1000, 50, 40), rng.normal(300, 30, 40)
    est, lo, hi = ceiling.pct_of_oracle(agent, oracle)
    assert est == pytest.approx(100 * agent.mean() / oracle.mean())
    assert lo < est < hi and hi - lo < 5  # about ±1.5 points at these spreads
    assert np.isnan(ceiling.pct_of_oracle([], oracle)[0]) and ceiling.format_pct((np.nan,) * 3) == "n/a"
