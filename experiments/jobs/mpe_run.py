"""Several hordes, one per agent, on a PettingZoo ParallelEnv (MPE): one run, every episode recorded.

The idea: a PettingZoo user puts one learner on each agent of a ParallelEnv, and so does
this runner — a ParallelEnv in, one policy per agent out, each acting on and learning from
its own transitions only (its adapter, ``envs.mpe.MPEAdapter``, fills its neutral
observation from its own observation and body). The hordes share nothing: not a table,
not a random generator, not a buffer. Horde j of run i of agent A under experiment seed S
draws from ``horde.agents.agent_generator(member_seed(S, A, i, j))``; the env is reset with
the run's seed (experiments.seeds.run_seed) once and then without a seed, so one seed fixes
every episode. A transition is learnt on every step, an episode's last included (its s'
is the world after the step, read before the reset).

An environment step is one step of the world, all agents acting: budgets and episode ends
count these (for PPO, whose vector env holds one slot per agent, that is SB3's
``num_timesteps`` / number of agents). An episode's return is the team's: the sum over
agents and steps of MPE2's rewards. Success is the adapter's (envs.mpe).

The job (``horde run mpe-simple``, ``mpe-spread``: experiments.config.MPE_PRESETS) maps
:func:`execute_runs` over the (agent, run) pairs not on disk through
``experiments.jobs.batch.dispatch`` (Ray, resumable, failures named): one episodic file per
run, ``OUT/<agent>/run_<i>.npz`` (experiments.episodes), and ``OUT/nav.json`` saying what ran
(the keys of experiments.jobs.nav_run's, plus ``rule`` and ``max_cycles``).
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from experiments import store
from experiments.episodes import (EpisodeLog, EpisodicJob, EpisodicResult, check_counts,
                                  episodes_complete, write_episodes)
from experiments.seeds import agent_key

EVAL_SEED_OFFSET = 1000
ENVS = ("simple_v3", "simple_spread_v4")
BASELINES = ("random", "ppo")


def member_seed(experiment_seed: int, agent: str, run: int, member: int) -> int:
    """Seed of MPE agent ``member``'s horde in run ``run`` of ``agent`` (0 <= s < 2**63): a pure
    function of the four, through numpy's SeedSequence as experiments.seeds.run_seed."""
    if min(experiment_seed, run, member) < 0:
        raise ValueError(f"seed, run and member must be >= 0, got {experiment_seed}, {run}, {member}")
    ss = np.random.SeedSequence(entropy=[int(experiment_seed), agent_key(agent)],
                                spawn_key=(int(run), int(member)))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


def make_env(name: str, max_cycles: int = 25):
    """The mpe2 ParallelEnv ``name`` (simple_v3, simple_spread_v4) with discrete actions."""
    if name not in ENVS:
        raise ValueError(f"env {name!r}: must be one of {', '.join(ENVS)}")
    if isinstance(max_cycles, bool) or not isinstance(max_cycles, int) or max_cycles < 1:
        raise ValueError(f"max_cycles={max_cycles!r}: must be an int >= 1")
    try:
        import mpe2
    except ImportError:
        raise ValueError(f"env {name!r} needs the mpe2 package: pip install -e '.[nav]'") from None
    import importlib

    mod = importlib.import_module(f"mpe2.{name}")
    return mod.parallel_env(max_cycles=max_cycles, continuous_actions=False)


def adapters_for(env, rule: str = "all", actions=None) -> list:
    """One MPEAdapter per agent of ``env`` (in ``possible_agents`` order); actions: the MPE
    actions the policies choose among (default envs.mpe.ACTIONS, the four moves)."""
    from envs.mpe import MPEAdapter

    return [MPEAdapter(env, a, rule=rule, actions=actions) for a in env.possible_agents]


def make_members(agent, adapters, seeds) -> list:
    """One policy per adapter: ``random``, a horde's name (each at AgentConfig's defaults with
    the adapter's velocity range), or a list of AgentConfigs, one per adapter."""
    from experiments.jobs.nav_run import RandomPolicy
    from horde.agents import AgentConfig
    from horde.navigation import make_navigator

    if agent == "random":
        return [RandomPolicy(ad, s) for ad, s in zip(adapters, seeds)]
    if isinstance(agent, str):
        cfgs = [AgentConfig(name=agent, velocity_max=ad.velocity_max) for ad in adapters]
    else:
        cfgs = list(agent)
        if len(cfgs) != len(adapters):
            raise ValueError(f"{len(cfgs)} configs for {len(adapters)} agents")
    return [make_navigator(c, ad, s) for c, ad, s in zip(cfgs, adapters, seeds)]


def play(env, adapters, members, steps: int | None, episodes: int | None, seed: int | None,
         learn: bool = True) -> tuple[EpisodeLog, int]:
    """Play until ``steps`` world steps or ``episodes`` episodes; (the episodes, steps of the
    unfinished one). Member j acts for ``env.possible_agents[j]`` and learns from its own
    transitions when ``learn``."""
    from horde.observation import Observation

    names = list(env.possible_agents)
    obs_ = [Observation(ad.num_eois) for ad in adapters]
    obs, infos = env.reset(seed=seed)

    def begin():
        for j, a in enumerate(names):
            adapters[j].begin(obs[a], infos.get(a, {}), obs_[j])
            members[j].begin(obs_[j])

    begin()
    log = EpisodeLog()
    ret, length, t = 0.0, 0, 0
    chosen = [0] * len(names)
    while (steps is None or t < steps) and (episodes is None or len(log) < episodes):
        actions = {}
        for j, a in enumerate(names):
            chosen[j] = members[j].act(obs_[j])
            actions[a] = adapters[j].actions[chosen[j]]
        obs, rewards, terms, truncs, infos = env.step(actions)
        done = False
        for j, a in enumerate(names):
            adapters[j].after(obs[a], rewards[a], terms[a], truncs[a], infos.get(a, {}), obs_[j])
            if learn:
                members[j].learn(obs_[j], chosen[j])
            ret += float(rewards[a])
            done = done or bool(terms[a] or truncs[a])
        t += 1
        length += 1
        if done:
            a0 = names[0]
            log.add(t, ret, length, adapters[0].success(rewards[a0], terms[a0], truncs[a0],
                                                        infos.get(a0, {})))
            ret, length = 0.0, 0
            obs, infos = env.reset()
            begin()
        else:
            for j, a in enumerate(names):
                adapters[j].observe(obs[a], obs_[j])
    return log, length


def run(env_name: str, agent, steps: int, seed: int, *, rule: str = "all", max_cycles: int = 25,
        eval_episodes: int = 0, member_seeds=None, keep_agent: bool = False,
        actions=None) -> EpisodicResult:
    """One run of ``agent`` (a horde's name, ``random``, or AgentConfigs, one per MPE agent) on
    ``env_name`` for ``steps`` world steps, then ``eval_episodes`` greedy episodes with learning
    off on an env reset with ``seed + EVAL_SEED_OFFSET``. member_seeds: one per MPE agent
    (default: SeedSequence(seed) spawned per member); actions: the MPE actions the policies
    choose among (default envs.mpe.ACTIONS, the four moves; envs.mpe.ALL_ACTIONS adds the no-op)."""
    env = make_env(env_name, max_cycles)
    adapters = adapters_for(env, rule, actions)
    if member_seeds is None:
        member_seeds = [int(s.generate_state(1, np.uint64)[0] >> np.uint64(1))
                        for s in np.random.SeedSequence(int(seed)).spawn(len(adapters))]
    members = make_members(agent, adapters, member_seeds)
    c0, t0 = time.process_time(), time.perf_counter()
    log, tail = play(env, adapters, members, int(steps), None, int(seed))
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    evaluation = EpisodeLog()
    if eval_episodes:
        eval_env = make_env(env_name, max_cycles)
        evaluation, _ = play(eval_env, adapters_for(eval_env, rule, actions),
                             [m.greedy() for m in members],
                             None, int(eval_episodes), int(seed) + EVAL_SEED_OFFSET, learn=False)
    return EpisodicResult(steps=int(steps), episodes=log, tail=tail, seconds=seconds,
                          cpu_seconds=cpu, evaluation=evaluation,
                          agent=members if keep_agent else None)


# --------------------------------------------------------------------------- the job
def run_one(cfg, agent: str, i: int, seed: int) -> EpisodicResult:
    """Run i of ``agent`` under ``cfg`` (an MPEConfig) with the run seed ``seed``."""
    if agent == "ppo":
        from experiments.jobs import mpe_sb3

        return mpe_sb3.run(cfg.env, cfg.steps, seed, max_cycles=cfg.max_cycles,
                           eval_episodes=cfg.eval_episodes)
    n = len(make_env(cfg.env, cfg.max_cycles).possible_agents)
    seeds = [member_seed(cfg.seed, agent, i, j) for j in range(n)]
    return run(cfg.env, agent, cfg.steps, seed, rule=cfg.rule, max_cycles=cfg.max_cycles,
               eval_episodes=cfg.eval_episodes, member_seeds=seeds)


def execute_runs(jobs, out_dir: str | Path, checkpoint: bool = False) -> list[dict[str, Any]]:
    """Ray's task: each (MPEConfig, run index, seed) not complete on disk is run and written."""
    if checkpoint:
        raise ValueError("--checkpoint is not built for MPE runs")
    out = []
    for (cfg, agent), i, seed in jobs:
        if not episodes_complete(out_dir, agent, i, cfg.steps):
            write_episodes(out_dir, agent, i, run_one(cfg, agent, i, seed), seed)
        out.append({"agent": agent, "run": i})
    return out


def complete(out, agent: str, run: int, steps: int, checkpoint: bool = False, seed=None) -> bool:
    """Whether the episodic run is on disk (batch.dispatch's check after a failed task)."""
    return episodes_complete(out, agent, run, steps)


def check(cfg) -> None:
    """One-line ValueErrors for an MPEConfig that cannot run (before Ray starts)."""
    check_counts(cfg, ("max_cycles",))
    if not cfg.agents:
        raise ValueError("no agents: give e.g. --agents N15v3,random")
    env = make_env(cfg.env, cfg.max_cycles)
    adapters = adapters_for(env, cfg.rule)
    for a in cfg.agents:
        if a == "ppo":
            from experiments.jobs.sb3 import require_sb3

            try:
                require_sb3()
            except ImportError as exc:
                raise ValueError(f"{exc}; or leave ppo out: --agents "
                                 f"{','.join(x for x in cfg.agents if x != 'ppo')}") from None
            continue
        make_members(a, adapters, [0] * len(adapters))  # refuses a bad name or map


def run_experiment(cfg, out, *, workers=None, address=None, progress=True, file=None):
    """Every missing (agent, run) of ``cfg`` into ``out`` through batch.dispatch; the Outcome."""
    from experiments.jobs import batch

    file = file or sys.stderr
    t0 = time.perf_counter()
    check(cfg)
    out = store.check_out_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    meta = out / "nav.json"
    new = {"name": cfg.name, "env": cfg.env, "adapter": "envs.mpe:MPEAdapter", "steps": cfg.steps,
           "seed": cfg.seed, "eval_episodes": cfg.eval_episodes, "rule": cfg.rule,
           "max_cycles": cfg.max_cycles}
    if meta.is_file():
        old = store.read_json(meta, f"{meta}: missing")
        diffs = [f"{k}: {old.get(k)!r} -> {v!r}" for k, v in new.items()
                 if k != "name" and old.get(k) != v]
        if diffs:
            raise ValueError(f"{out} holds runs of another configuration ({'; '.join(diffs)}): "
                             "use another --out")
        agents = list(old.get("agents", [])) + [a for a in cfg.agents if a not in old.get("agents", [])]
        runs = max(int(old.get("runs", 0)), cfg.runs)
    else:
        agents, runs = list(cfg.agents), cfg.runs
    with store.atomic_path(meta, suffix=".json") as tmp:
        tmp.write_text(json.dumps(dict(new, agents=agents, runs=runs, kind="episodic",
                                       code_version=store.code_version()), indent=2) + "\n")
    tasks, skipped = [], 0
    for agent in cfg.agents:
        for i in range(cfg.runs):
            if episodes_complete(out, agent, i, cfg.steps):
                skipped += 1
            else:
                mem = batch.WORKER_OVERHEAD_BYTES + (batch.SB3_BYTES if agent == "ppo" else 0)
                tasks.append(batch.Task(agent, (i,), mem, float(cfg.steps)))
    outcome = batch.Outcome(out=out, skipped=skipped)
    batch.dispatch([batch.Job(EpisodicJob(cfg), out, t) for t in tasks], outcome, workers=workers,
                   address=address, progress=progress, desc=cfg.name, file=file,
                   execute=execute_runs, complete=complete)
    outcome.seconds = time.perf_counter() - t0
    return outcome


def first_reaching(d, rate: float = 0.95, window: int = 100) -> int | None:
    """The env step at whose episode the success rate over the last ``window`` episodes first
    reaches ``rate``; None if it never does."""
    s = np.asarray(d["episode_success"], dtype=np.float64)
    if s.size < window:
        return None
    c = np.concatenate([[0.0], np.cumsum(s)])
    rates = (c[window:] - c[:-window]) / window
    hit = np.flatnonzero(rates >= rate - 1e-12)
    return int(np.asarray(d["episode_end"])[hit[0] + window - 1]) if hit.size else None


def summary(out, cfg) -> list[str]:
    """Per agent: runs; mean return of the first and last tenth of training episodes and of the
    greedy evaluation; success rate of the last tenth and of the evaluation (means over runs,
    95% t-intervals); on simple_v3 the steps until 95% of 100 consecutive episodes succeed."""
    from experiments.analysis.stats import mean_ci
    from experiments.episodes import load_episodes

    lines = []
    for agent in cfg.agents:
        cols: dict[str, list[float]] = {}
        reach: list[int | None] = []
        for i in range(cfg.runs):
            path = store.run_path(out, agent, i)
            if not path.is_file():
                continue
            d = load_episodes(path)
            r = np.asarray(d["episode_return"], dtype=np.float64)
            s = np.asarray(d["episode_success"], dtype=np.float64)
            k = max(1, r.size // 10)
            if r.size:
                cols.setdefault("return, first 10%", []).append(r[:k].mean())
                cols.setdefault("return, last 10%", []).append(r[-k:].mean())
                cols.setdefault("success, last 10%", []).append(s[-k:].mean())
            if np.asarray(d["eval_return"]).size:
                cols.setdefault("eval return", []).append(np.mean(d["eval_return"]))
                cols.setdefault("eval success", []).append(np.mean(d["eval_success"]))
            reach.append(first_reaching(d))
        n = len(reach)
        parts = [f"{agent}: {n} runs"]
        for label, xs in cols.items():
            m, lo, hi = mean_ci(np.asarray(xs))
            parts.append(f"{label} {m:.3f} [{lo:.3f}, {hi:.3f}]")
        if cfg.env == "simple_v3" and n:
            hits = [x for x in reach if x is not None]
            parts.append(f"95% of 100 episodes reached in {len(hits)}/{n} runs"
                         + (f", median step {int(np.median(hits)):,}" if hits else ""))
        lines.append("; ".join(parts))
    return lines


def cmd_run(args) -> int:
    """``horde run mpe-simple`` (or another MPE_PRESETS entry)."""
    from experiments.config import MPE_PRESETS, episodic_preset
    from experiments.jobs import batch

    if getattr(args, "set_items", None) or getattr(args, "config", None):
        raise ValueError(f"{args.experiment}: --set and --config are not built for MPE presets "
                         "(their hordes run at AgentConfig's defaults)")
    if getattr(args, "checkpoint", False):
        raise ValueError(f"{args.experiment}: --checkpoint is not built for MPE presets")
    cfg = episodic_preset(MPE_PRESETS, args)
    out = Path(args.out or Path("results") / cfg.name)
    outcome = run_experiment(cfg, out, workers=args.workers, address=args.address,
                             progress=not args.no_progress)
    print(f"{cfg.name}: {outcome.done} runs done, {outcome.skipped} already on disk, "
          f"{len(outcome.failed)} failed, {outcome.seconds:.1f} s -> {outcome.out}")
    print("\n".join(summary(outcome.out, cfg)))
    return batch.failures_exit(outcome)
