"""Long runs read per block (experiments.analysis.blocks): the block table, last vs best, the
never-unlearns verdicts, the report's section, the figure; the long preset; diagnose == run."""
import numpy as np
import pytest

from envs.waterworld.params import GameParams
from experiments import config, store
from experiments.analysis import blocks
from experiments.analysis.report import build_report, to_markdown
from experiments.jobs.run import run
from experiments.jobs.unlearning import diagnose, per_block
from experiments.seeds import run_seed
from experiments.views.plots import plot_blocks
from horde.agents import AgentConfig


def _runs(per_block_reward, runs=20, block=1000, noise=3, seed=0):
    """int8[R, B * block]: run r pays about per_block_reward[j] in block j (1s in random steps)."""
    rng = np.random.default_rng(seed)
    out = np.zeros((runs, len(per_block_reward) * block), dtype=np.int8)
    for r in range(runs):
        for j, level in enumerate(per_block_reward):
            n = max(0, int(level + rng.integers(-noise, noise + 1)))
            out[r, j * block + rng.choice(block, n, replace=False)] = 1
    return out


def test_block_rewards_sum_whole_blocks_and_drop_the_tail():
    r = np.zeros((2, 2500), dtype=np.int8)
    r[0, 10], r[0, 1500], r[1, 2400], r[1, 999] = 1, -1, 1, 1
    b = blocks.block_rewards(r, 1000)
    assert b.tolist() == [[1.0, -1.0], [1.0, 0.0]]
    s = blocks.agent_blocks(r, 1000)
    assert s["tail_steps"] == 500 and len(s["blocks"]) == 2
    assert blocks.agent_blocks(r[:, :1999], 1000) is None  # one whole block: nothing to compare


def test_a_falling_agent_unlearns_and_a_steady_one_does_not():
    falling = blocks.agent_blocks(_runs([100, 300, 300, 200, 150]), 1000)
    assert falling["best_earlier_block"] in (2, 3)
    lvb = falling["last_vs_best"]
    assert lvb["ci95"][1] < 0 and -160 < lvb["estimate"] < -140 and 0.45 < lvb["ratio"] < 0.55
    assert falling["never_unlearns"]["verdict"] == blocks.NOT_MET
    v = {t["block"]: t["verdict"] for t in falling["never_unlearns"]["tests"]}
    assert v[2] == v[3] == blocks.MET and v[4] == v[5] == blocks.NOT_MET
    steady = blocks.agent_blocks(_runs([100, 200, 300, 300, 300]), 1000)
    assert steady["never_unlearns"]["verdict"] == blocks.MET  # 300 >= 0.95 * 300, CI clear
    # within the 5% band but too noisy to tell: inconclusive, never "met"
    close = blocks.agent_blocks(_runs([100, 100, 98], runs=6, noise=20, seed=2), 1000)
    assert close["never_unlearns"]["verdict"] == blocks.INCONCLUSIVE


def test_the_best_earlier_block_is_chosen_again_in_every_draw():
    """Two equal earlier blocks: choosing the best inside the bootstrap makes the
    difference's interval lower than against one fixed block."""
    b = blocks.block_rewards(_runs([300, 300, 290], runs=10, noise=30, seed=4), 1000)
    d, lo, hi = blocks.against_best_earlier(b, 2)
    fixed = [b[:, 2].mean() - b[:, k].mean() for k in (0, 1)]
    assert d == pytest.approx(min(fixed))
    assert lo < d < hi


def test_report_and_plot_read_runs_of_any_length(tmp_path):
    cfg = config.build_config("long", set_items=["agents=N7,N10", "runs=3", "steps=300000"])
    store.prepare_dir(tmp_path, cfg)
    rng = np.random.default_rng(1)
    for agent, levels in (("N7", (900, 700)), ("N10", (1000, 1100))):
        for i in range(3):
            r = np.zeros(300_000, dtype=np.int8)
            for j, level in enumerate(levels):
                r[j * 150_000 + rng.choice(150_000, level + i, replace=False)] = 1
            store.write_run(tmp_path, agent, i, reward=r, good=0, bad=0, resets=0,
                            seed=run_seed(cfg.seed, agent, i), seconds=0.0)
    rep = build_report([tmp_path])
    assert set(rep["blocks"]) == {"N7", "N10"}
    assert rep["blocks"]["N7"]["blocks"][0]["mean"] == pytest.approx(901.0)
    assert rep["blocks"]["N7"]["never_unlearns"]["verdict"] == blocks.NOT_MET
    assert rep["blocks"]["N10"]["never_unlearns"]["verdict"] == blocks.MET
    md = to_markdown(rep)
    assert "## Reward per 150,000-step block" in md and "| N7 | 3 | 901<br>[" in md
    paths = plot_blocks(build_report.__globals__["load_results"]([tmp_path]), tmp_path / "fig")
    assert [p.name for p in paths] == ["blocks.png", "blocks.pdf"] and paths[0].stat().st_size > 1000


def test_the_long_preset():
    cfg = config.PRESETS["long"]
    assert (cfg.runs, cfg.steps) == (20, 1_500_000)
    assert {"N7", "N10", "N3+N7+N23", "N7v3", "N7v3+N10v3", "N23v3"} <= set(cfg.agents)
    config.validate(cfg)


@pytest.mark.parametrize("cfg", [AgentConfig("N3+N7v3"),
                                 AgentConfig("N7", alpha_schedule="visits", alpha_min=0.02)])
def test_diagnose_plays_the_fast_loops_run_bit_for_bit(cfg):
    r = run(GameParams(), cfg, 20_000, 5, keep_agent=True)
    d = diagnose(GameParams(), cfg, 20_000, 5, block=5_000, keep_agent=True)
    assert np.array_equal(r.reward, d["reward"]) and np.array_equal(r.agent.q, d["agent"].q)
    if cfg.alpha_schedule == "constant":  # the fast loop counts nothing then; diagnose does
        assert r.agent.counts.sum() == 0
        assert d["agent"].counts.sum() == len(cfg.maps) * r.agent.steps
    else:
        assert np.array_equal(r.agent.counts, d["agent"].counts)
    pb = per_block(d, 5_000)
    assert pb["reward"].sum() == r.reward.sum() and pb["good"].sum() == r.good
    assert pb["transitions"].sum() == r.agent.steps
    assert np.all((0 <= pb["wall"]) & (pb["wall"] <= 1)) and np.all(pb["corner"] <= pb["wall"])
    assert np.all(pb["td_entered"] > 0)  # arriving pays 1 more than a learner expected
    assert np.all((0 <= pb["into_wall"]) & (pb["into_wall"] <= 1))
    assert np.all((0 < pb["good_on_board"]) & (pb["good_on_board"] <= 8))
    assert np.all(pb["reach"] > 0) and np.all(pb["reach"] < 1)  # far values below near ones
    # frozen after the first block: the tables stop changing, the counts do not
    f = diagnose(GameParams(), cfg, 20_000, 5, block=5_000, keep_agent=True, freeze_after=1)
    pf = per_block(f, 5_000)
    assert np.all(pf["drift"][1:] == 0) and pf["drift"][0] > 0
    assert np.array_equal(f["reward"][:5_000], r.reward[:5_000])
    # or goes on at a smaller constant alpha; a BAD creep weighed 0 changes the arbiter only
    g = per_block(diagnose(GameParams(), cfg, 10_000, 5, block=5_000, freeze_after=1,
                           then_alpha=0.001), 5_000)
    assert 0 < g["drift"][1] < pb["drift"][1]
    w = diagnose(GameParams(), cfg, 5_000, 5, block=5_000, bad_weight=0.0)
    assert not np.array_equal(w["reward"], r.reward[:5_000])


def test_the_long_run_goal_has_three_parts_each_judged_by_its_interval():
    steady = _runs([300] * 10, runs=8, noise=5, seed=3)
    oracle = _runs([500], runs=8, noise=5, seed=4)
    const = _runs([320], runs=8, noise=5, seed=5)
    g = blocks.long_run_goal(steady, const, oracle, paired=False, block=1000)
    assert g["never_unlearns"]["verdict"] == blocks.MET
    t = g["tenth_block_vs_oracle"]
    assert 0.55 < t["estimate"] < 0.65 and t["verdict"] == blocks.MET  # 300 / 500 >= 0.5
    f = g["first_block_vs_constant"]
    assert f["ci95"][1] < 0 and f["verdict"] == blocks.NOT_MET  # 300 < 320: it loses
    assert g["verdict"] == blocks.NOT_MET
    # paired by run: the same runs' first blocks against themselves differ by exactly 0
    same = blocks.long_run_goal(steady, steady, oracle, paired=True, block=1000)
    assert same["first_block_vs_constant"]["ci95"] == [0.0, 0.0]
    assert same["first_block_vs_constant"]["verdict"] == blocks.MET
    with pytest.raises(ValueError, match="ten blocks"):
        blocks.long_run_goal(steady[:, :5000], const, oracle, paired=False, block=1000)


def test_horde_blocks_prints_rows_and_refuses_a_goal_without_its_bars(tmp_path, capsys):
    from experiments.cli import main

    cfg = config.build_config("long", set_items=["agents=N7", "runs=2", "steps=300000"])
    store.prepare_dir(tmp_path, cfg)
    for i in range(2):
        r = np.zeros(300_000, dtype=np.int8)
        r[::1000] = 1
        store.write_run(tmp_path, "N7", i, reward=r, good=0, bad=0, resets=0,
                        seed=run_seed(cfg.seed, "N7", i), seconds=0.0)
    assert main(["blocks", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f"| {tmp_path.name} | N7 | 2 | 150 | 150 |" in out
    assert main(["blocks", "--goal", f"{tmp_path}:N7"]) == 2
    assert "--goal needs --constant DIR:AGENT and --oracle DIR:AGENT" in capsys.readouterr().err
