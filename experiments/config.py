"""Configuration of runs and experiments: two dataclasses, presets, overrides.

One idea: an experiment's whole configuration is one flat, frozen dataclass
(:class:`ExperimentConfig`) with a docstring on every field, and everything
else is derived from it — the per-run :class:`RunConfig` handed to a worker,
the CLI's ``--set key=value`` parser (values parsed against the declared field
types, never ``eval``), the TOML loader and the ``--help`` text (the field
docstrings, read from this source file).  Every check runs in
:func:`validate` before any Ray work starts, and every error names the bad
value and what is allowed.  Precedence when building a config: preset <
``--config`` TOML file < explicit flags (``--runs`` ...) < ``--set``.
"""
from __future__ import annotations

import ast
import dataclasses
import inspect
import math
import re
import sys
import typing
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, Mapping

from experiments.baseline_config import GROUPS, DQNParams, MonoParams, OracleParams, PPOParams

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on 3.10 only
    import tomli as tomllib

# An agent name: Brownian motion, or one or more NRES maps joined by "+"
# ("N7", "N3+N7v3+N23"); the map grammar is horde.modalities (docs/method.md); or a
# baseline (docs/baselines.md): the monolithic tabular learner "mono-N<n>", SB3's "dqn", "ppo";
# or the ceiling "oracle", a controller that knows the board and learns nothing.
_MONO_RE = re.compile(r"^mono-N[1-9]\d*$")
SB3_AGENTS = ("dqn", "ppo")
ORACLE = "oracle"
SCALES = ("area", "n", "one")  # horde.arbiter.Scale values

# Fields of the game (envs.waterworld.params.GameParams) and of the agent
# (horde.agents.AgentConfig), by their names in those classes.
GAME_FIELDS = ("width", "height", "num_creeps", "fps", "reward_good", "reward_bad",
               "reward_win", "noop", "frame_skip", "swap_rewards_at")
AGENT_FIELDS = ("alpha", "gamma", "terminate", "scale", "epsilon", "velocity_max", "learn_on",
                "object_vector_weight", "priorities", "priority_rate", "object_vector_keep",
                "bad_scale",
                "alpha_schedule", "alpha_min", "alpha_power", "alpha_delay")
LEARN_ON = ("step", "cell_change")  # horde.agents.LearnOn values
PRIORITIES = ("static", "oracle", "learned")  # horde.arbiter.PRIORITIES
ALPHA_SCHEDULES = ("constant", "visits")  # horde.learners.SCHEDULES


@dataclass(frozen=True)
class RunParameters:
    """What every run of an experiment shares: the agent's hyper-parameters and the game.

    The base of both :class:`RunConfig` (one run) and :class:`ExperimentConfig`
    (every run), so each field and its docstring is declared once.
    """

    alpha: float = 0.1
    """Learning rate of every OVF learner (docs/method.md default 0.1)."""
    gamma: float = 0.9
    """Discount of every learner (default 0.9)."""
    terminate: bool = True
    """Horde-style termination: a learner's episode ends on every step whose move ends in its cell."""
    scale: str = "area"
    """Weight of a map of resolution N in the superposition: ``area`` = N² (the paper), ``n`` = N, ``one`` = 1."""
    epsilon: float = 0.0
    """Probability of a uniformly random thrust instead of the greedy action (default 0)."""
    velocity_max: float = 350.0
    """Half-width (pixels/s) of the velocity grid of maps with a velocity suffix (``N7v3``); ignored by other maps."""
    learn_on: str = "step"
    """When a map's learners learn: ``step`` (every step, default) or ``cell_change`` (only when the body's cell in that map changed)."""
    object_vector_weight: float = 1.0
    """Factor on the scale of object-vector maps (``O11``) in the superposition (1: scaled like place maps); ignored by other maps."""
    object_vector_keep: int = 0
    """Learners an object-vector map keeps: those within this many cells of its centre (0: the centre learner alone, which the arbiter reads; (m-1)/2: all m², for ``horde inspect``). Changes no reward, only what checkpoints hold."""
    width: int = 250
    """Board width in pixels (the paper's setting: 250)."""
    height: int = 250
    """Board height in pixels (250)."""
    num_creeps: int = 8
    """Creeps on the board (8)."""
    fps: float = 50.0
    """Frames per second of game time, a real number; a frame is dt = 1/fps seconds (50; 41.667 is dt = 24 ms)."""
    frame_skip: int = 1
    """Frames per decision (PLE's frame_skip): the thrust is held for k frames, rewards summed; a win ends it early (1)."""
    reward_good: float = 1.0
    """Reward for catching a GOOD creep (+1)."""
    reward_bad: float = -1.0
    """Reward for catching a BAD creep (-1)."""
    reward_win: float = 5.0
    """Bonus when no GOOD creep is left and the board is dealt again (+5)."""
    noop: bool = False
    """Offer PLE's NOOP as a fifth action (the paper's agent uses four thrusts)."""
    priorities: str = "static"
    """The agent's EoI weights: ``static`` (the rewards at the start, fixed), ``oracle`` (the rewards paid now, told by the game) or ``learned`` (LMS on the reward; docs/moving-rewards.md)."""
    priority_rate: float = 1.0
    """LMS rate of learned priorities, in (0, 1] (chosen on seed 1: docs/moving-rewards.md)."""
    bad_scale: float = 1.0
    """Factor on a BAD creep's static priority in the arbiter's sum, in [0, 100] (1: its reward, the method's rule; docs/long-runs.md)."""
    swap_rewards_at: int | None = None
    """Moving rewards: from this step on GOOD and BAD creeps swap roles (pay, win, dead board); ``none``: never."""
    alpha_schedule: str = "constant"
    """Step size of each update: ``constant`` (alpha) or ``visits`` (max(alpha_min, alpha * (1 + (n - 1) / alpha_delay)^-alpha_power), n the updates of that state and thrust in that map so far, this one included; docs/long-runs.md)."""
    alpha_min: float = 0.001
    """Floor of the ``visits`` schedule's step size, in [0, alpha]; ignored by ``constant``."""
    alpha_power: float = 1.0
    """Exponent of the ``visits`` schedule, in (0, 1]; ignored by ``constant``."""
    alpha_delay: float = 10.0
    """n0 of the ``visits`` schedule, >= 1: the updates of a (state, thrust) over which its step size stays near alpha before it decays; ignored by ``constant``."""
    mono: MonoParams = MonoParams()
    """The monolithic tabular learner ``mono-N<n>``: ``mono.alpha``, ``mono.gamma``, ``mono.epsilon``."""
    dqn: DQNParams = DQNParams()
    """Stable-Baselines3 DQN (agent ``dqn``): ``dqn.<field>``, defaults SB3's."""
    ppo: PPOParams = PPOParams()
    """Stable-Baselines3 PPO (agent ``ppo``): ``ppo.<field>``, defaults SB3's."""
    oracle: OracleParams = OracleParams()
    """The ceiling ``oracle``, a controller that knows the board (docs/baselines.md): ``oracle.<field>``."""


@dataclass(frozen=True)
class RunConfig(RunParameters):
    """Everything one run needs except its seed: game, agent, length.

    Built by :meth:`ExperimentConfig.run_config`; picklable, so Ray can ship it
    to a worker; the worker turns it into the game's and the agent's own
    parameter objects with :meth:`game_params` and :meth:`agent_config`.
    """

    agent: str = "N7"
    """Agent name: ``brownian``, ``N<k>``, ``N<k>v<V>``, ``O<m>``, ``O<m>v<V>``, a ``+``-joined set of maps (``N3+N7v3+N23+O11``), or a baseline ``mono-N<k>``, ``dqn``, ``ppo``, ``oracle``."""
    steps: int = 150_000
    """Time steps of the run: decisions, one action each (``frame_skip`` frames each)."""

    def game_params(self):
        """The game's ``envs.waterworld.params.GameParams`` for this run."""
        from envs.waterworld.params import GameParams

        return GameParams(**{k: getattr(self, k) for k in GAME_FIELDS})

    def agent_config(self):
        """The agent's ``horde.agents.AgentConfig`` for this run."""
        from horde.agents import AgentConfig

        return AgentConfig(name=self.agent, **{k: getattr(self, k) for k in AGENT_FIELDS})


@dataclass(frozen=True)
class ExperimentConfig(RunParameters):
    """An experiment: a list of agents, each run ``runs`` times for ``steps`` steps.

    Flat on purpose: every field is reachable as ``--set NAME=VALUE`` and as a
    top-level key of a TOML file.  Run i of agent A gets the seed
    ``experiments.seeds.run_seed(seed, A, i)``.
    """

    name: str = "custom"
    """Experiment name; also the default output directory ``results/<name>``."""
    agents: tuple[str, ...] = ("N7",)
    """Agents to run, comma-separated on the command line (``brownian,N10,N3+N7+N23``)."""
    runs: int = 100
    """Independent runs per agent, each from an agent with no experience."""
    steps: int = 150_000
    """Time steps per run."""
    seed: int = 0
    """Experiment seed S; run i of agent A uses a seed derived only from (S, A, i)."""
    object_vector_version: int = 2
    """What object-vector maps compute, recorded so that results of two versions are never mixed: 2 scales an ``O<m>`` map by its cells' receptive field (the player's square over a cell, as place maps: docs/modalities.md); 1, results written before this field existed, scaled it by m². Only 2 is run."""

    def run_config(self, agent: str) -> RunConfig:
        """The configuration of one run of ``agent`` (all shared fields copied)."""
        shared = {f.name: getattr(self, f.name) for f in fields(RunConfig) if f.name != "agent"}
        return RunConfig(agent=agent, **shared)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able dict (tuples become lists)."""
        d = dataclasses.asdict(self)
        d["agents"] = list(self.agents)
        return d


# Fields that choose which runs exist, not what any run computes: a results
# directory may be extended along these (more runs, more agents) and resumed.
EXTENT_FIELDS = ("name", "agents", "runs")
OBJECT_VECTOR_VERSION = 2
"""The version of object-vector maps this code runs (``ExperimentConfig.object_vector_version``)."""
MISSING_MEANS = {"object_vector_version": 1}
"""Fields whose absence from a manifest means a value other than today's default: the results
were made before the field existed, with that value."""

PRESETS: dict[str, ExperimentConfig] = {
    # Experiment 1 (docs/method.md): single resolutions against Brownian motion.
    "single-res": ExperimentConfig(
        name="single-res", agents=("brownian", "N10", "N30", "N50", "N70", "N90")),
    # Experiment 2: three single layers and their multi-resolution union.
    "multi-res": ExperimentConfig(
        name="multi-res", agents=("N3", "N7", "N23", "N3+N7+N23")),
    # NRES modalities (docs/modalities.md): place x velocity cells and object-vector cells
    # beside the paper's maps, alone and in superpositions.
    "modalities": ExperimentConfig(
        name="modalities", agents=("N7", "N23", "N3+N7+N23", "N7v3", "N10v3", "N23v3",
                                   "N3+N7v3+N23", "N7v3+N10v3", "O7", "O11", "O21", "O11v3",
                                   "O11v5", "N7+O11", "N3+N7+N23+O11", "N7v3+O11v5")),
    # Issue 13 (docs/baselines.md): what a user would pick instead, beside the best neoRL agents.
    "baselines": ExperimentConfig(
        name="baselines", agents=("brownian", "mono-N7", "dqn", "ppo", "N10", "N3+N7+N23", "oracle"),
        runs=20),
    # Moving rewards (docs/moving-rewards.md): a grid over PRESET_GRIDS, swap at mid-run; the
    # paper's two agents, the best place x velocity agent (chosen on seed 1: docs/modalities.md)
    # and the monolithic learner.
    "moving-rewards": ExperimentConfig(
        name="moving-rewards", agents=("N7", "N3+N7+N23", "N5v3+N7v3+N10v3", "mono-N7"),
        swap_rewards_at=75_000),
    # Long runs (docs/long-runs.md): ten times the paper's budget, read per 150,000-step block.
    "long": ExperimentConfig(
        name="long", agents=("N7", "N10", "N3+N7+N23", "N7v3", "N7v3+N10v3", "N23v3"), runs=20,
        steps=1_500_000),
}
# Presets that are a grid of experiments (experiments.jobs.moving_rewards runs them as a sweep):
# every priorities mode, with the swap and without it (the control, same seeds). Learners of
# the reward alone (mono-N<k>, dqn, ppo: no priorities) run at priorities=static only
# (experiments.jobs.moving_rewards.agents_at); `--agents ...,dqn,ppo` adds the deep-RL baselines.
PRESET_GRIDS: dict[str, tuple[tuple[str, tuple[Any, ...]], ...]] = {
    "moving-rewards": (("priorities", PRIORITIES), ("swap_rewards_at", (75_000, None))),
}



@dataclass(frozen=True)
class NavConfig:
    """An experiment on an episodic navigation env through its adapter (experiments.jobs.nav_run).

    Each (agent, run) plays ``steps`` environment steps, learning from every one, and then
    (``eval_episodes`` > 0) a greedy evaluation with learning off; every episode is recorded
    (experiments.episodes). Agents: hordes named as on WaterWorld (``N5h4``; their other
    parameters at AgentConfig's defaults) or ``random`` (uniform over the adapter's actions).
    """

    name: str
    """The experiment's name (the default results directory is results/<name>)."""
    env: str
    """A Gymnasium id (MiniGrid ids: the minigrid package registers them on import)."""
    agents: tuple[str, ...]
    """Agents to run."""
    adapter: str = "envs.minigrid:MiniGridAdapter"
    """The env's adapter, as ``package.module:Class``."""
    runs: int = 20
    """Runs per agent."""
    steps: int = 100_000
    """Environment steps per run (the training budget)."""
    seed: int = 0
    """Experiment seed: run i of agent A plays with run_seed(seed, A, i)."""
    eval_episodes: int = 20
    """Greedy evaluation episodes after training (on an env reset with the run seed + 1000)."""

    def run_config(self, agent: str) -> "NavConfig":
        """What one task needs to run ``agent`` (this config: it is small and picklable)."""
        return self


NAV_PRESETS: dict[str, NavConfig] = {
    # MiniGrid (docs/environments.md): RL Zoo's benchmark env and budget (100k steps), and the
    # 16 x 16 room; the horde's maps have one place cell per grid square and four headings.
    # random: the floor; oracle: the ceiling, a shortest path planned on the board
    # (experiments.jobs.nav_run.ShortestPathPolicy); ppo / ppo-full: PPO with RL Zoo's MiniGrid
    # settings on the egocentric view / the whole grid (experiments.jobs.nav_sb3; the baselines
    # extra, refused without it).
    "minigrid-empty5": NavConfig(name="minigrid-empty5", env="MiniGrid-Empty-Random-5x5-v0",
                                 agents=("N5h4", "random", "oracle", "ppo", "ppo-full"), steps=100_000),
    "minigrid-empty16": NavConfig(name="minigrid-empty16", env="MiniGrid-Empty-16x16-v0",
                                  agents=("N16h4", "random", "oracle", "ppo", "ppo-full"), steps=1_000_000),
    # 19 x 19, four rooms whose wall gaps, start and goal are drawn anew every episode.
    "minigrid-fourrooms": NavConfig(name="minigrid-fourrooms", env="MiniGrid-FourRooms-v0",
                                    agents=("N19h4", "random", "oracle", "ppo", "ppo-full"), steps=1_000_000),
}


@dataclass(frozen=True)
class MPEConfig:
    """An experiment on a Multi Particle Environment (mpe2, PettingZoo) with one horde per agent
    (experiments.jobs.mpe_run).

    Each (agent, run) plays ``steps`` world steps (all MPE agents acting once), every MPE agent
    learning from its own transitions, then (``eval_episodes`` > 0) a greedy evaluation with
    learning off; every episode is recorded with the team's return (experiments.episodes).
    Agents: a horde's name (one horde per MPE agent, at AgentConfig's defaults), ``random``,
    or ``ppo`` (SB3 PPO with parameters shared by the MPE agents, the baselines extra).
    """

    name: str
    """The experiment's name (the default results directory is results/<name>)."""
    env: str
    """An mpe2 env: simple_v3 or simple_spread_v4."""
    agents: tuple[str, ...]
    """Agents to run."""
    rule: str = "all"
    """simple_spread's EoI weights (envs.mpe): all (landmarks +1, agents -1) or claim."""
    max_cycles: int = 25
    """Steps per episode (MPE's default 25)."""
    runs: int = 5
    """Runs per agent."""
    steps: int = 51_200
    """World steps per run (the training budget; 25 PPO rollouts of 2,048)."""
    seed: int = 0
    """Experiment seed: run i of agent A plays with run_seed(seed, A, i)."""
    eval_episodes: int = 100
    """Greedy evaluation episodes after training (on an env reset with the run seed + 1000)."""

    def run_config(self, agent: str) -> "MPEConfig":
        return self


MPE_HORDE = "N7v3+N15v3+O31v3"
"""The horde of the MPE presets: place x velocity cells and object-vector x velocity cells
(envs.mpe; docs/environments.md, "Multi Particle Environments")."""

MPE_PRESETS: dict[str, MPEConfig] = {
    # simple_v3: one agent, one landmark drawn anew every 25-step episode.
    "mpe-simple": MPEConfig(name="mpe-simple", env="simple_v3",
                            agents=(MPE_HORDE, "random", "ppo"), steps=51_200),
    # simple_spread_v4: 3 agents, 3 landmarks, collisions; one horde per agent.
    "mpe-spread": MPEConfig(name="mpe-spread", env="simple_spread_v4",
                            agents=(MPE_HORDE, "random", "ppo"), rule="claim", steps=51_200),
}



def episodic_preset(presets: Mapping[str, Any], args):
    """The NAV_PRESETS or MPE_PRESETS entry ``args.experiment`` with the command line's
    ``--runs``, ``--steps``, ``--seed`` and ``--agents`` (comma-separated) put in: one rule for
    every episodic preset's ``horde run``."""
    over = {k: v for k, v in (("runs", args.runs), ("steps", args.steps), ("seed", args.seed))
            if v is not None}
    if args.agents is not None:
        over["agents"] = tuple(a.strip() for a in args.agents.split(",") if a.strip())
    return dataclasses.replace(presets[args.experiment], **over)

# --------------------------------------------------------------------------- docs
def field_docs(cls: type) -> dict[str, str]:
    """The attribute docstrings of a dataclass and its dataclass bases, read from their source."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if dataclasses.is_dataclass(klass):
            docs.update(_own_field_docs(klass))
    return docs


def _own_field_docs(cls: type) -> dict[str, str]:
    try:
        tree = ast.parse(inspect.getsource(cls))
    except (OSError, TypeError):  # pragma: no cover - source not shipped
        return {}
    body = tree.body[0].body
    docs: dict[str, str] = {}
    for node, nxt in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def describe_fields(cls: type = ExperimentConfig) -> str:
    """One line per field: ``name (type, default): doc`` — used in ``--help``."""
    docs = field_docs(cls)
    lines = []
    shared = {f.name for f in fields(RunParameters)} if issubclass(cls, RunParameters) else set()
    # the class's own fields (name, agents, runs, ...) first, then the shared run parameters
    for f in sorted(fields(cls), key=lambda f: f.name in shared):
        default = f.default
        if isinstance(default, tuple):
            default = ",".join(default)
        if f.name in GROUPS:  # a group of fields, set as <group>.<field>
            gdocs = field_docs(GROUPS[f.name])
            lines.append(f"  {f.name}.*: {docs.get(f.name, '')}")
            lines.extend(f"    {f.name}.{g.name} ({_type_name(GROUPS[f.name], g)}, default {g.default}): "
                         f"{gdocs.get(g.name, '')}" for g in fields(GROUPS[f.name]))
            continue
        lines.append(f"  {f.name} ({_type_name(cls, f)}, default {default}): {docs.get(f.name, '')}")
    return "\n".join(lines)


def _field_types(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _optional_int(t) -> bool:
    """Whether a declared type is ``int | None`` (a step index or none)."""
    args = typing.get_args(t)
    return typing.get_origin(t) in (typing.Union, getattr(__import__("types"), "UnionType", None)) \
        and set(args) == {int, type(None)}


def _type_name(cls: type, f: dataclasses.Field) -> str:
    t = _field_types(cls)[f.name]
    if _optional_int(t):
        return "int or none"
    return "list of str" if typing.get_origin(t) is tuple else t.__name__


# --------------------------------------------------------------------------- parsing
_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


def _group_key(key: str, cls: type) -> tuple[type, str] | None:
    """``"dqn.learning_rate"`` -> (DQNParams, "learning_rate") when ``cls`` has that group; else None.

    A group named without a field, or a field the group lacks, is a ValueError listing the valid keys.
    """
    types = _field_types(cls)
    head, dot, sub = key.partition(".")
    gcls = types.get(head)
    if not (isinstance(gcls, type) and dataclasses.is_dataclass(gcls)):
        return None
    valid = ", ".join(f"{head}.{f.name}" for f in fields(gcls))
    if not dot:
        raise ValueError(f"{key!r} is a group of fields: set one of {valid}")
    if sub not in {f.name for f in fields(gcls)}:
        raise ValueError(f"unknown config key {key!r}; valid keys of {head}: {valid}")
    return gcls, sub


def parse_value(key: str, text: str, cls: type = ExperimentConfig) -> Any:
    """Parse the string ``text`` for field ``key`` against its declared type (no eval).

    A dotted key ``group.field`` (``dqn.learning_rate``) is parsed against the group's field.
    """
    group = _group_key(key, cls)
    if group is not None:
        return _parse_scalar(key, _field_types(group[0])[group[1]], text)
    types = _field_types(cls)
    if key not in types:
        raise ValueError(f"unknown config key {key!r}; valid keys: {', '.join(types)}")
    return _parse_scalar(key, types[key], text)


def _parse_scalar(key: str, t: Any, text: str) -> Any:
    s = text.strip()
    if typing.get_origin(t) is tuple:
        return tuple(a.strip() for a in s.split(",") if a.strip())
    if _optional_int(t):
        if s.lower() in ("none", "never"):
            return None
        try:
            return int(s)
        except ValueError:
            raise ValueError(f"{key}={text!r}: expected an integer or none") from None
    if t is bool:
        if s.lower() in _TRUE:
            return True
        if s.lower() in _FALSE:
            return False
        raise ValueError(f"{key}={text!r}: expected a boolean (true/false, 1/0, yes/no)")
    if t is int:
        try:
            return int(s)
        except ValueError:
            raise ValueError(f"{key}={text!r}: expected an integer") from None
    if t is float:
        try:
            return float(s)
        except ValueError:
            raise ValueError(f"{key}={text!r}: expected a number") from None
    return s


def parse_set(items: list[str] | None, cls: type = ExperimentConfig) -> dict[str, Any]:
    """``["alpha=0.05", "agents=N3,N7"]`` -> ``{"alpha": 0.05, "agents": ("N3", "N7")}``.

    Dotted keys stay dotted (``{"dqn.learning_rate": 0.0005}``): apply them with :func:`apply`.
    """
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--set {item!r}: expected KEY=VALUE")
        out[key.strip()] = parse_value(key.strip(), value, cls)
    return out


def apply(cfg, overrides: Mapping[str, Any]):
    """``cfg`` with ``overrides`` replaced; dotted keys replace one field of a group (``dqn.gamma``)."""
    plain = {k: v for k, v in overrides.items() if "." not in k}
    cfg = replace(cfg, **plain)
    for k, v in overrides.items():
        if "." in k:
            head, _, sub = k.partition(".")
            cfg = replace(cfg, **{head: replace(getattr(cfg, head), **{sub: v})})
    return cfg


def _coerce(key: str, value: Any, cls: type = ExperimentConfig) -> Any:
    """Check a TOML value against the field's declared type (TOML already typed it).

    A group (``dqn``) takes a table of its fields (a manifest's nested dict): fields
    missing from it keep their defaults; a dotted key is checked against the group's field.
    """
    group = _group_key(key, cls) if "." in key else None
    if group is not None:
        return _coerce_scalar(key, _field_types(group[0])[group[1]], value)
    types = _field_types(cls)
    if key not in types:
        raise ValueError(f"unknown config key {key!r}; valid keys: {', '.join(types)}")
    t = types[key]
    if isinstance(t, type) and dataclasses.is_dataclass(t):
        if not isinstance(value, Mapping):
            raise ValueError(f"{key}={value!r}: expected a table of {key}.<field> values")
        return t(**{k: _coerce(f"{key}.{k}", v, cls) for k, v in value.items()})
    return _coerce_scalar(key, t, value)


def _coerce_scalar(key: str, t: Any, value: Any) -> Any:
    if typing.get_origin(t) is tuple:
        if isinstance(value, str):
            return _parse_scalar(key, t, value)
        if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
            return tuple(value)
        raise ValueError(f"{key}={value!r}: expected a list of strings")
    if _optional_int(t):
        if value is None:
            return None
        if isinstance(value, str):
            return _parse_scalar(key, t, value)
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ValueError(f"{key}={value!r}: expected an integer or \"none\"")
    if t is bool:
        if isinstance(value, bool):
            return value
        raise ValueError(f"{key}={value!r}: expected true or false")
    if t is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ValueError(f"{key}={value!r}: expected an integer")
    if t is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        raise ValueError(f"{key}={value!r}: expected a number")
    if isinstance(value, str):
        return value
    raise ValueError(f"{key}={value!r}: expected a string")


def load_toml(path: str | Path) -> dict[str, Any]:
    """Overrides from a TOML file: top-level keys are ExperimentConfig fields."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ValueError(f"config file {str(p)!r} not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"config file {str(p)!r} is not valid TOML: {exc}") from None
    flat: dict[str, Any] = {}
    for k, v in data.items():
        if k in GROUPS and isinstance(v, Mapping):  # a [dqn] table: its keys, each checked
            flat.update({f"{k}.{sk}": sv for sk, sv in v.items()})
        else:
            flat[k] = v
    return {k: _coerce(k, v) for k, v in flat.items()}


def from_dict(data: Mapping[str, Any]) -> ExperimentConfig:
    """An ExperimentConfig from a plain dict (e.g. a manifest), types checked."""
    return ExperimentConfig(**{k: _coerce(k, v) for k, v in data.items()})


def build_config(preset: str, toml_path: str | Path | None = None,
                 overrides: Mapping[str, Any] | None = None,
                 set_items: list[str] | None = None) -> ExperimentConfig:
    """Preset < TOML file < explicit overrides < ``--set`` items; then :func:`validate`."""
    if preset not in PRESETS:
        raise ValueError(f"unknown experiment {preset!r}; choose one of: {', '.join(PRESETS)}")
    cfg = PRESETS[preset]
    if toml_path is not None:
        cfg = apply(cfg, load_toml(toml_path))
    if overrides:
        cfg = apply(cfg, {k: _coerce(k, v) for k, v in overrides.items() if v is not None})
    cfg = apply(cfg, parse_set(set_items))
    cfg = replace(cfg, scale=cfg.scale.lower())
    validate(cfg)
    return cfg


# --------------------------------------------------------------------------- validation
def validate_agent_name(name: str) -> str:
    """Return ``name`` if it is a valid agent name, else raise ValueError saying what is allowed."""
    if name in ("brownian", ORACLE) or name in SB3_AGENTS or (isinstance(name, str) and _MONO_RE.match(name)):
        return name
    if not isinstance(name, str) or not name or name != name.strip():
        raise ValueError(f"unknown agent {name!r}: expected 'brownian', 'N<k>' (k >= 1, e.g. "
                         "'N7'), 'N<k>v<V>', 'O<m>' (m odd >= 3), 'O<m>v<V>', maps joined by "
                         "'+' (e.g. 'N3+N7+N23+O11'), a baseline 'mono-N<k>', 'dqn', 'ppo', or 'oracle'")
    from horde.modalities import maps_name, parse_maps

    try:
        specs = parse_maps(name)
    except ValueError as exc:
        raise ValueError(f"unknown agent {name!r}: {exc}; or 'brownian', a baseline "
                         "'mono-N<k>', 'dqn', 'ppo', or 'oracle'") from None
    if maps_name(specs) != name:
        raise ValueError(f"agent {name!r}: write it as {maps_name(specs)!r}")
    return name


def agent_kind(name: str) -> str:
    """Which learner a (valid) agent name runs: ``brownian``, ``neorl``, ``mono``, ``dqn``, ``ppo``
    or ``oracle`` (no learner: the controller that knows the board)."""
    if name in ("brownian", ORACLE, *SB3_AGENTS):
        return name
    return "mono" if name.startswith("mono-") else "neorl"


def mono_resolution(name: str) -> int:
    """N of a ``mono-N<n>`` agent."""
    validate_agent_name(name)
    if agent_kind(name) != "mono":
        raise ValueError(f"agent {name!r} is not a monolithic learner 'mono-N<k>'")
    return int(name[len("mono-N"):])


def agent_maps(name: str) -> list[int]:
    """Resolutions of a neoRL agent's maps (``[]`` for Brownian motion and the baselines)."""
    validate_agent_name(name)
    if agent_kind(name) != "neorl":
        return []
    from horde.modalities import parse_maps

    return [s.n for s in parse_maps(name)]


def validate(cfg: ExperimentConfig) -> ExperimentConfig:
    """Raise ValueError naming the first problem; return ``cfg`` unchanged if all is well."""
    if not cfg.agents:
        raise ValueError("agents is empty: name at least one agent (e.g. --agents N7)")
    for a in cfg.agents:
        validate_agent_name(a)
    dup = sorted({a for a in cfg.agents if cfg.agents.count(a) > 1})
    if dup:
        raise ValueError(f"agents listed twice: {', '.join(dup)}")
    if not re.match(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", cfg.name):
        raise ValueError(f"name={cfg.name!r}: use letters, digits, '_', '.', '-'")
    checks = [
        ("runs", cfg.runs >= 1, "must be >= 1"),
        ("steps", cfg.steps >= 1, "must be >= 1"),
        ("seed", cfg.seed >= 0, "must be >= 0"),
        ("alpha", 0.0 < cfg.alpha <= 1.0, "must be in (0, 1]"),
        ("gamma", 0.0 <= cfg.gamma <= 1.0, "must be in [0, 1]"),
        ("epsilon", 0.0 <= cfg.epsilon <= 1.0, "must be in [0, 1]"),
        ("scale", cfg.scale in SCALES, f"must be one of {', '.join(SCALES)}"),
        ("width", cfg.width >= 8, "must be >= 8 pixels"),
        ("height", cfg.height >= 8, "must be >= 8 pixels"),
        ("num_creeps", cfg.num_creeps >= 1, "must be >= 1"),
        ("fps", math.isfinite(cfg.fps) and cfg.fps > 0, "must be a number > 0 (frames per second)"),
        ("frame_skip", cfg.frame_skip >= 1, "must be an integer >= 1 (frames per decision)"),
        ("learn_on", cfg.learn_on in LEARN_ON, f"must be one of {', '.join(LEARN_ON)}"),
        ("priorities", cfg.priorities in PRIORITIES, f"must be one of {', '.join(PRIORITIES)}"),
        ("priority_rate", 0.0 < cfg.priority_rate <= 1.0, "must be in (0, 1]"),
        ("bad_scale", 0.0 <= cfg.bad_scale <= 100.0, "must be in [0, 100]"),
        ("bad_scale", cfg.bad_scale == 1.0 or cfg.priorities == "static",
         f"applies to static priorities only (priorities={cfg.priorities!r}); use bad_scale=1"),
        ("object_vector_keep", cfg.object_vector_keep >= 0,
         "must be an integer >= 0 (0: the centre learner alone)"),
        ("swap_rewards_at", cfg.swap_rewards_at is None or cfg.swap_rewards_at >= 0,
         "must be none (never) or a step index >= 0"),
        ("object_vector_version", cfg.object_vector_version == OBJECT_VECTOR_VERSION,
         f"cannot be run: this horde computes version {OBJECT_VECTOR_VERSION} of object-vector "
         "maps (1, their scale m², is readable in old results only)"),
        ("alpha_schedule", cfg.alpha_schedule in ALPHA_SCHEDULES,
         f"must be one of {', '.join(ALPHA_SCHEDULES)}"),
        ("alpha_power", 0.0 < cfg.alpha_power <= 1.0, "must be in (0, 1]"),
        ("alpha_min", 0.0 <= cfg.alpha_min <= 1.0, "must be in [0, alpha]"),
        ("alpha_delay", math.isfinite(cfg.alpha_delay) and cfg.alpha_delay >= 1.0,
         "must be a number >= 1 (updates)"),
        ("alpha_min", cfg.alpha_schedule == "constant" or cfg.alpha_min <= cfg.alpha,
         f"must be in [0, alpha] (alpha={cfg.alpha!r}): the floor of the step size"),
    ]
    for key, ok, allowed in checks:
        if not ok:
            raise ValueError(f"{key}={getattr(cfg, key)!r} {allowed}")
    if cfg.swap_rewards_at is not None and cfg.swap_rewards_at >= cfg.steps:
        raise ValueError(f"swap_rewards_at={cfg.swap_rewards_at} with steps={cfg.steps}: the swap would never "
                         f"happen; give a step inside the run (0 .. {cfg.steps - 1}) or more steps")
    # Rewards are stored as int8 per step: they must be small integers.
    for key in ("reward_good", "reward_bad", "reward_win"):
        v = getattr(cfg, key)
        if v != int(v):
            raise ValueError(f"{key}={v!r}: rewards are stored as int8 per step, "
                             f"so they must be integers")
    worst = (cfg.frame_skip * cfg.num_creeps * max(abs(cfg.reward_good), abs(cfg.reward_bad))
             + abs(cfg.reward_win))
    if worst > 127:
        raise ValueError(f"one step could pay up to {worst:g} (frame_skip * num_creeps * |capture "
                         f"reward| + |reward_win|): more than int8 holds (127)")
    if cfg.noop:
        raise ValueError("noop=True: the agents use the four thrusts only (docs/method.md); "
                         "runs need noop=false")
    for group in GROUPS:
        getattr(cfg, group).validate()
    check_oracle_fields(cfg)
    # The game's and the agent's own checks, so nothing fails later inside a worker.
    rc = cfg.run_config(cfg.agents[0])
    try:
        rc.game_params()
    except ImportError:  # pragma: no cover - game package absent
        pass
    for a in cfg.agents:
        if agent_kind(a) == "mono":
            from horde.mono import check_resolution

            check_resolution(mono_resolution(a))
        if agent_kind(a) not in ("brownian", "neorl"):
            continue  # baselines: their groups were checked above
        try:
            replace(rc, agent=a).agent_config()
        except ImportError:  # pragma: no cover - method package absent
            break
    return cfg


# What the oracle reads: the game's fields and its own group; what it ignores: every agent field.
ORACLE_IGNORES = AGENT_FIELDS + ("mono", "dqn", "ppo")


def check_oracle_fields(cfg: ExperimentConfig) -> None:
    """Refuse fields that no agent of the experiment reads, for the oracle's sake.

    The oracle learns nothing: it ignores the agents' fields (alpha, gamma, ..., the
    mono.*, dqn.*, ppo.* groups) as Brownian motion does, so beside other agents they
    are theirs; with the oracle alone, one set away from its default would change
    nothing and is refused. ``oracle.*`` set with no oracle among the agents is refused
    too.
    """
    kinds = {agent_kind(a) for a in cfg.agents}
    if kinds == {ORACLE}:
        for key in ORACLE_IGNORES:
            default = next(f.default for f in fields(ExperimentConfig) if f.name == key)
            value = getattr(cfg, key)
            if value != default:
                shown = (", ".join(f"{key}.{k}={v!r}" for k, v in dataclasses.asdict(value).items()
                                   if getattr(default, k) != v)
                         if key in GROUPS else f"{key}={value!r}")
                raise ValueError(f"{shown}: the oracle is the only agent and it learns nothing, so "
                                 f"it reads no agent field; its own are oracle.* "
                                 f"({', '.join(f.name for f in fields(OracleParams))})")
    elif ORACLE not in kinds and cfg.oracle != OracleParams():
        changed = ", ".join(f"oracle.{k}={v!r}" for k, v in dataclasses.asdict(cfg.oracle).items()
                            if getattr(OracleParams(), k) != v)
        raise ValueError(f"{changed}: no agent of this experiment is the oracle (add it to --agents)")


def diff_configs(old: Mapping[str, Any], new: Mapping[str, Any],
                 ignore: tuple[str, ...] = EXTENT_FIELDS) -> list[str]:
    """Fields (outside ``ignore``) whose values differ, as ``"key: old -> new"`` lines.

    A field missing on one side reads as its default: results written before the
    field existed (frame_skip, learn_on, velocity_max, ...) were made with the default; a
    field group (``mono``, ``dqn``, ``ppo``) missing on one side counts as its defaults;
    a field of :data:`MISSING_MEANS` reads as the value given there. The version of the
    object-vector maps counts only where either side runs an agent with such a map.
    """
    out = []
    defaults = {f.name: f.default for f in fields(ExperimentConfig)
                if f.default is not dataclasses.MISSING}
    defaults.update(MISSING_MEANS)
    with_ov = any(_has_object_vector_map(a) for cfg in (old, new)
                  for a in cfg.get("agents", ()) or ())
    for k in sorted(set(old) | set(new)):
        if k in ignore or (k == "object_vector_version" and not with_ov):
            continue
        a, b = old.get(k, "<missing>"), new.get(k, "<missing>")
        default = dataclasses.asdict(GROUPS[k]()) if k in GROUPS else defaults.get(k, "<missing>")
        a, b = (default if isinstance(v, str) and v == "<missing>" else v for v in (a, b))
        if isinstance(a, list):
            a = tuple(a)
        if isinstance(b, list):
            b = tuple(b)
        if a != b:
            out.append(f"{k}: {a!r} -> {b!r}")
    return out


def _has_object_vector_map(agent) -> bool:
    """Whether an agent name (any string) runs a neoRL agent with an object-vector map."""
    try:
        if agent_kind(agent) != "neorl":
            return False
        from horde.modalities import parse_maps

        return any(s.prefix == "O" for s in parse_maps(agent))
    except (ValueError, TypeError, AttributeError):
        return False


def table_bytes(agent: str, object_vector_keep: int = 0) -> int:
    """Bytes of the agent's learner tables: per map states × 4 actions × learners × float32
    (an object-vector map's learners: those ``object_vector_keep`` keeps).

    ``mono-N<n>``: its one table, N⁶ joint states × 4 actions × float32; SB3 agents: none here.
    """
    validate_agent_name(agent)
    kind = agent_kind(agent)
    if kind == "mono":
        return mono_resolution(agent) ** 6 * 4 * 4
    if kind != "neorl":
        return 0
    from horde.modalities import parse_maps, with_keep

    return sum(s.table_floats * 4 for s in with_keep(parse_maps(agent), object_vector_keep))
