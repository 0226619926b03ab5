"""One run on a navigation env through its adapter: the horde (or the random policy) learning
for a budget of environment steps, every episode recorded.

The idea: an env that is not ours runs at its own speed (MiniGrid: a few thousand steps per
second, its own Python), so the run is the API door in a plain loop — the adapter fills the
neutral observation (horde.observation), the agent acts on it and learns from the
transition with the very kernels of the fast loop — and everything this module adds is the
episode bookkeeping (experiments.episodes). The env is reset with the run's seed once, at
the start, and then without a seed, so one seed fixes every episode; the agent draws from
``horde.agents.agent_generator(seed)``. A transition is learnt on every step, the last step
of an episode included (its s' is the state the env ended in, read before the reset); no
transition crosses a reset. At the end the trained agent is evaluated (optional): its
greedy policy (epsilon 0, ties broken at random) with learning off, for ``eval_episodes``
episodes of a second env reset with ``seed + EVAL_SEED_OFFSET``.

The job (``horde run minigrid-empty5``, ``minigrid-empty16``: ``experiments.config.NAV_PRESETS``)
maps :func:`execute_runs` over the (agent, run) pairs not on disk through
``experiments.jobs.batch.dispatch`` (Ray, resumable, failures named): one episodic file per run,
``OUT/<agent>/run_<i>.npz`` (experiments.episodes), and ``OUT/nav.json`` saying what ran. Its
agents are hordes, ``random`` and the PPO agents ``ppo`` / ``ppo-full``
(experiments.jobs.nav_sb3, with the same budgets, seeds and records); with ``--checkpoint``
each horde's trained agent is saved too (``OUT/<agent>/run_<i>.agent.npz``).
"""
from __future__ import annotations

import importlib
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from experiments import store
from experiments.episodes import (EpisodeLog, EpisodicJob, EpisodicResult, check_counts,
                                  episodes_complete, write_episodes)

EVAL_SEED_OFFSET = 1000


def load_adapter(path: str):
    """The adapter class named ``"package.module:Class"`` (e.g. ``envs.minigrid:MiniGridAdapter``)."""
    module, sep, name = str(path).partition(":")
    if not sep or not module or not name:
        raise ValueError(f"adapter {path!r}: expected 'package.module:Class', e.g. "
                         "'envs.minigrid:MiniGridAdapter'")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"adapter {path!r}: cannot load it ({exc})") from None


def make_env(env_id: str):
    """``gymnasium.make(env_id)``; MiniGrid ids need the package imported first (it registers them)."""
    import gymnasium as gym

    if env_id.startswith("MiniGrid-"):
        try:
            import minigrid  # noqa: F401
        except ImportError:
            raise ValueError(f"env {env_id!r} needs the minigrid package: pip install -e '.[nav]'") from None
    try:
        return gym.make(env_id)
    except gym.error.Error as exc:
        raise ValueError(f"env {env_id!r}: {exc}") from None


def play(env, adapter, agent, steps: int | None, episodes: int | None, seed: int | None,
         learn: bool = True) -> tuple[EpisodeLog, int]:
    """Play until ``steps`` steps or ``episodes`` episodes; returns (the episodes, steps of the
    unfinished one). The agent learns from every transition when ``learn``."""
    from horde.observation import Observation

    o = Observation(adapter.num_eois)
    bind = getattr(agent, "bind", None)
    if bind is not None:  # an agent that reads the board (the ceiling) reads this env's
        bind(adapter)
    obs, info = env.reset(seed=seed)
    adapter.begin(obs, info, o)
    agent.begin(o)
    log = EpisodeLog()
    ret, length, t = 0.0, 0, 0
    while (steps is None or t < steps) and (episodes is None or len(log) < episodes):
        a = agent.act(o)
        obs, reward, terminated, truncated, info = env.step(adapter.actions[a])
        adapter.after(obs, reward, terminated, truncated, info, o)
        if learn:
            agent.learn(o, a)
        t += 1
        ret += float(reward)
        length += 1
        if terminated or truncated:
            log.add(t, ret, length, adapter.success(reward, terminated, truncated, info))
            ret, length = 0.0, 0
            obs, info = env.reset()
            adapter.begin(obs, info, o)
            agent.begin(o)
        else:
            adapter.observe(obs, o)
    return log, length


class RandomPolicy:
    """The baseline that learns nothing: a uniform action of the adapter's, drawn from
    ``horde.agents.agent_generator(seed)``."""

    name = "random"

    def __init__(self, adapter, seed=None):
        from horde.agents import agent_generator

        self.num_actions = len(tuple(adapter.actions))
        self.rng = agent_generator(seed)

    def begin(self, o) -> None:
        pass

    def act(self, o) -> int:
        return int(self.rng.random() * self.num_actions)

    def learn(self, o, action) -> bool:
        return False

    def greedy(self) -> "RandomPolicy":
        return self


class ShortestPathPolicy:
    """The ceiling, ``oracle``: a controller that knows the board and learns nothing. At every
    episode's start it asks the adapter for a shortest plan to the goal
    (``adapter.shortest_path()``: envs.minigrid's breadth-first search over square and
    direction) and plays it; the moves of a grid are deterministic, so the plan ends on the
    goal (should it run out first, it plans again from where the agent is). Its return is the
    most an agent can earn on the episodes it meets; it draws nothing, so a run is a function
    of the env's seed alone."""

    name = "oracle"

    def __init__(self, adapter, seed=None):
        if not callable(getattr(adapter, "shortest_path", None)):
            raise ValueError(f"agent 'oracle' needs an adapter that can plan (a shortest_path() "
                             f"method, as envs.minigrid.MiniGridAdapter has): {adapter!r} cannot")
        self.adapter = adapter
        self.plan: list[int] = []

    def bind(self, adapter) -> None:
        """Plan on ``adapter``'s env from now on (play() binds the env it plays: the evaluation's
        env is not the training's)."""
        self.adapter = adapter
        self.plan = []

    def begin(self, o) -> None:
        self.plan = list(self.adapter.shortest_path())[::-1]

    def act(self, o) -> int:
        if not self.plan:
            self.plan = list(self.adapter.shortest_path())[::-1]
        return self.plan.pop()

    def learn(self, o, action) -> bool:
        return False

    def greedy(self) -> "ShortestPathPolicy":
        return self


SB3_VIEWS = {"ppo": "flat", "ppo-full": "full"}
"""The PPO agents of a navigation preset (experiments.jobs.nav_sb3, RL Zoo's MiniGrid settings) and
the observation each learns from: ``ppo`` MiniGrid's flattened egocentric view (RL Zoo's wrapper),
``ppo-full`` the whole grid (``FullyObsWrapper``: the information the horde's adapter reads)."""


POLICIES = {"random": RandomPolicy, "oracle": ShortestPathPolicy}
"""The agents that are not hordes and not PPO: the random policy (the floor) and the ceiling."""


def is_horde(agent: str) -> bool:
    """Whether ``agent`` names a horde (not ``random`` or ``oracle``, not a PPO agent)."""
    return agent not in POLICIES and agent not in SB3_VIEWS


def make_policy(agent: str, adapter, seed: int):
    """The agent named ``agent`` on ``adapter``: ``random``, ``oracle``, or a horde
    (``horde.navigation``)."""
    if agent in POLICIES:
        return POLICIES[agent](adapter, seed)
    from horde.navigation import make_navigator

    return make_navigator(agent, adapter, seed)


def check_sb3_agent(agent: str, env_id: str, steps: int) -> None:
    """One-line ValueErrors for a PPO agent that cannot run: not a MiniGrid env, a budget that is not
    a multiple of PPO's environment copies, Stable-Baselines3 missing (naming the extra)."""
    from experiments.jobs import nav_sb3
    from experiments.jobs.sb3 import require_sb3

    if not str(env_id).startswith("MiniGrid-"):
        raise ValueError(f"agent {agent!r} is PPO with RL Zoo's MiniGrid settings: env {env_id!r} is "
                         "not a MiniGrid env")
    n = nav_sb3.zoo_ppo(env_id).n_envs
    if steps % n:
        raise ValueError(f"steps={steps}: agent {agent!r} needs a multiple of {n} (its {n} "
                         "environment copies)")
    try:
        require_sb3()
    except ImportError:
        raise ValueError(f"agent {agent!r} needs Stable-Baselines3 and PyTorch: pip install -e "
                         "\".[baselines]\"") from None


def run(env_id: str, adapter_path: str, agent: str, steps: int, seed: int,
        eval_episodes: int = 0, keep_agent: bool = False) -> EpisodicResult:
    """One run of ``agent`` (a horde's name, or ``random``) on ``env_id`` for ``steps`` env steps."""
    env = make_env(env_id)
    adapter = load_adapter(adapter_path)(env)
    policy = make_policy(agent, adapter, int(seed))
    c0, t0 = time.process_time(), time.perf_counter()
    log, tail = play(env, adapter, policy, int(steps), None, int(seed))
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    evaluation = EpisodeLog()
    if eval_episodes:
        eval_env = make_env(env_id)
        evaluation, _ = play(eval_env, load_adapter(adapter_path)(eval_env), policy.greedy(), None,
                             int(eval_episodes), int(seed) + EVAL_SEED_OFFSET, learn=False)
    return EpisodicResult(steps=int(steps), episodes=log, tail=tail, seconds=seconds,
                          cpu_seconds=cpu, evaluation=evaluation,
                          agent=policy if keep_agent else None)


# --------------------------------------------------------------------------- the job
def execute_runs(jobs, out_dir: str | Path, checkpoint: bool = False) -> list[dict[str, Any]]:
    """Ray's task: each (NavConfig, run index, seed) not complete on disk is run and written;
    with ``checkpoint`` a horde's trained agent too (``OUT/<agent>/run_<i>.agent.npz``)."""
    return [_execute(task, i, seed, out_dir, checkpoint) for task, i, seed in jobs]


def _execute(task, i: int, seed: int, out_dir, checkpoint: bool = False) -> dict[str, Any]:
    cfg, agent = task  # (NavConfig, agent): what EpisodicJob.run_config gives batch.dispatch
    if not complete(out_dir, agent, i, cfg.steps, checkpoint):
        save = checkpoint and is_horde(agent)
        if agent in SB3_VIEWS:
            from experiments.jobs import nav_sb3

            # an hour or more per 1,000,000 steps: a snapshot every few minutes, resumed from
            # if a crash or a stop left one (bit for bit the uninterrupted run)
            result = nav_sb3.run(cfg.env, SB3_VIEWS[agent], cfg.steps, seed,
                                 eval_episodes=cfg.eval_episodes,
                                 snapshot=store.snapshot_path(out_dir, agent, i))
        else:
            result = run(cfg.env, cfg.adapter, agent, cfg.steps, seed, cfg.eval_episodes,
                         keep_agent=save)
        if save:
            from horde import checkpoint as ckpt

            # save() writes to a temp name and renames (atomic); before the run file, so a run
            # file on disk means its checkpoint is there too
            ckpt.save(result.agent.agent, store.agent_path(out_dir, agent, i), overwrite=True)
        write_episodes(out_dir, agent, i, result, seed)
    store.snapshot_path(out_dir, agent, i).unlink(missing_ok=True)  # the run file holds it all
    return {"agent": agent, "run": i}


def complete(out, agent: str, run: int, steps: int, checkpoint: bool = False, seed=None) -> bool:
    """Whether the episodic run is on disk (batch.dispatch's check after a failed task), with
    ``checkpoint`` a horde's checkpoint too (random and PPO have none)."""
    if not episodes_complete(out, agent, run, steps):
        return False
    return not (checkpoint and is_horde(agent)) or store.agent_path(out, agent, run).is_file()


def check(cfg) -> None:
    """One-line ValueErrors for a NavConfig that cannot run (before Ray starts)."""
    check_counts(cfg)
    if not cfg.agents:
        raise ValueError("no agents: give e.g. --agents N5h4,random")
    env = make_env(cfg.env)
    adapter = load_adapter(cfg.adapter)(env)
    for a in cfg.agents:
        if a in SB3_VIEWS:
            check_sb3_agent(a, cfg.env, cfg.steps)
        else:
            make_policy(a, adapter, 0)  # refuses a bad name or a map the body cannot feed


def run_experiment(cfg, out, *, workers=None, address=None, progress=True, file=None,
                   checkpoint=False):
    """Every missing (agent, run) of ``cfg`` into ``out`` through batch.dispatch; the Outcome.
    ``checkpoint``: also save each horde's trained agent (random and PPO runs have none)."""
    import sys

    from experiments.jobs import batch

    file = file or sys.stderr
    t0 = time.perf_counter()
    check(cfg)
    out = store.check_out_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    meta = out / "nav.json"
    new = {"name": cfg.name, "env": cfg.env, "adapter": cfg.adapter, "steps": cfg.steps,
           "seed": cfg.seed, "eval_episodes": cfg.eval_episodes}
    if meta.is_file():
        old = store.read_json(meta, f"{meta}: missing")
        diffs = [f"{k}: {old.get(k)!r} -> {v!r}" for k, v in new.items() if k != "name" and old.get(k) != v]
        if diffs:
            raise ValueError(f"{out} holds navigation runs of another configuration "
                             f"({'; '.join(diffs)}): use another --out")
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
            if complete(out, agent, i, cfg.steps, checkpoint):
                skipped += 1
            else:
                memory = batch.WORKER_OVERHEAD_BYTES + (batch.SB3_BYTES if agent in SB3_VIEWS else 0)
                tasks.append(batch.Task(agent, (i,), memory, float(cfg.steps)))
    outcome = batch.Outcome(out=out, skipped=skipped)
    wrapped = EpisodicJob(cfg)
    batch.dispatch([batch.Job(wrapped, out, t) for t in tasks], outcome, workers=workers,
                   address=address, checkpoint=checkpoint, progress=progress, desc=cfg.name,
                   file=file, execute=execute_runs, complete=complete)
    outcome.seconds = time.perf_counter() - t0
    return outcome


def summary(out, cfg) -> list[str]:
    """Per agent: runs, success rate of the last 10% of each run's training episodes and of its
    greedy evaluation, each a mean over runs with a 95% t-interval."""
    from experiments.analysis.stats import mean_ci
    from experiments.episodes import load_episodes

    lines = []
    for agent in cfg.agents:
        train, ev = [], []
        for i in range(cfg.runs):
            path = store.run_path(out, agent, i)
            if not path.is_file():
                continue
            d = load_episodes(path)
            s = np.asarray(d["episode_success"], dtype=np.float64)
            if s.size:
                train.append(s[-max(1, s.size // 10):].mean())
            if np.asarray(d["eval_success"]).size:
                ev.append(np.asarray(d["eval_success"], dtype=np.float64).mean())
        parts = [f"{agent}: {len(train)} runs"]
        for label, xs in (("success, last 10% of training episodes", train),
                          ("greedy evaluation success", ev)):
            if xs:
                m, lo, hi = mean_ci(np.asarray(xs))
                parts.append(f"{label} {m:.3f} [{lo:.3f}, {hi:.3f}]")
        lines.append("; ".join(parts))
    return lines


def cmd_run(args) -> int:
    """``horde run minigrid-empty5`` (or another NAV_PRESETS entry)."""
    from experiments.config import NAV_PRESETS, episodic_preset
    from experiments.jobs import batch

    if getattr(args, "set_items", None) or getattr(args, "config", None):
        raise ValueError(f"{args.experiment}: --set and --config are not built for navigation "
                         "presets (their agents run at AgentConfig's defaults)")
    cfg = episodic_preset(NAV_PRESETS, args)
    out = Path(args.out or Path("results") / cfg.name)
    outcome = run_experiment(cfg, out, workers=args.workers, address=args.address,
                             progress=not args.no_progress,
                             checkpoint=bool(getattr(args, "checkpoint", False)))
    print(f"{cfg.name}: {outcome.done} runs done, {outcome.skipped} already on disk, "
          f"{len(outcome.failed)} failed, {outcome.seconds:.1f} s -> {outcome.out}")
    print("\n".join(summary(outcome.out, cfg)))
    return batch.failures_exit(outcome)
