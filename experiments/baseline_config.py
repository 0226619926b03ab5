"""The baselines' own hyper-parameters: one frozen dataclass per agent kind, and the tunings tried.

The idea: what a baseline learns with is part of an experiment's configuration
like α or γ, so each kind gets a group of fields on
:class:`experiments.config.RunParameters` — ``mono.*`` for the monolithic
tabular learner ``mono-N<n>``, ``dqn.*`` and ``ppo.*`` for Stable-Baselines3,
``oracle.*`` for the controller that knows the board (the task's ceiling) —
reached from the CLI as ``--set dqn.learning_rate=5e-4`` (parsed against the
declared type, never evaluated) and from TOML as a ``[dqn]`` table.  The DQN and
PPO defaults are Stable-Baselines3 2.x's own defaults, so ``dqn`` and ``ppo``
with nothing set are SB3 "as people run it"; :data:`TUNINGS` holds the
published settings of similar tasks that docs/baselines.md compares them with.
"""
from __future__ import annotations

from dataclasses import dataclass, fields


def parse_net_arch(text: str) -> list[int]:
    """``"64,64"`` -> ``[64, 64]``: the hidden layers of an MLP; ValueError naming the text otherwise."""
    try:
        layers = [int(p) for p in str(text).split(",") if p.strip()]
    except ValueError:
        layers = []
    if not layers or any(n < 1 for n in layers):
        raise ValueError(f"net_arch={text!r}: expected comma-separated layer widths >= 1, e.g. '64,64'")
    return layers


def _check(group: str, checks) -> None:
    for key, value, ok, allowed in checks:
        if not ok:
            raise ValueError(f"{group}.{key}={value!r} {allowed}")


@dataclass(frozen=True)
class MonoParams:
    """The monolithic tabular Q-learner ``mono-N<n>`` (horde.mono): one table Q[s, a] over N⁶ joint states.

    Defaults chosen by the small sweep reported in docs/baselines.md (α in
    {0.05, 0.1, 0.3, 1}, γ in {0.5, 0.9, 0.99}, ε in {0, 0.01, 0.1}, 20 runs
    each of mono-N7): the best point; every point's CI overlaps it.
    """

    alpha: float = 0.3
    """Learning rate α of the one Q-learner, in (0, 1]."""
    gamma: float = 0.9
    """Discount γ of the game's reward, in [0, 1]."""
    epsilon: float = 0.0
    """Probability of a uniformly random thrust instead of the greedy one, in [0, 1]."""

    def validate(self) -> None:
        _check("mono", [
            ("alpha", self.alpha, 0.0 < self.alpha <= 1.0, "must be in (0, 1]"),
            ("gamma", self.gamma, 0.0 <= self.gamma <= 1.0, "must be in [0, 1]"),
            ("epsilon", self.epsilon, 0.0 <= self.epsilon <= 1.0, "must be in [0, 1]"),
        ])


@dataclass(frozen=True)
class OracleParams:
    """The oracle (envs.waterworld.oracle): a controller that knows the board and learns nothing.

    It plans by rollouts of ``horizon`` frames through the game's own kernels, one per
    paying creep (then, with ``first_thrusts``, the best one's again from each first
    thrust), steering by a damped pursuit with a push away from the creeps that cost
    (docs/baselines.md, "The ceiling"). Defaults chosen on the selection seed (``--seed 1``), 20 runs x 150,000
    steps per point of the grid in docs/baselines.md.
    """

    horizon: int = 60
    """Frames each rollout imagines, >= 1."""
    discount: float = 0.95
    """Discount per imagined frame of what a rollout collects, in (0, 1]."""
    damping: float = 0.1
    """Seconds of the body's velocity subtracted from the pursuit's aim (pixels), >= 0."""
    repulsion: float = 1.0
    """Strength of the push away from a creep that costs, against the pursuit's unit aim, >= 0."""
    repulsion_range: float = 80.0
    """Pixels within which a creep that costs pushes the pursuit away, > 0."""
    distance_cost: float = 0.03
    """Score lost per pixel between the body and its target at a rollout's end, >= 0."""
    motion: bool = True
    """Estimate each creep's velocity from the previous observation (else creeps stand still)."""
    first_thrusts: bool = True
    """Replay the best target's rollout from each of the four first thrusts and keep the best."""
    targets: int = 0
    """Plan for this many paying creeps, the nearest (0: all of them), >= 0."""

    def validate(self) -> None:
        _check("oracle", [
            ("horizon", self.horizon, 1 <= self.horizon <= 10_000, "must be an integer in [1, 10000]"),
            ("discount", self.discount, 0.0 < self.discount <= 1.0, "must be in (0, 1]"),
            ("damping", self.damping, 0.0 <= self.damping < float("inf"), "must be a number >= 0"),
            ("repulsion", self.repulsion, 0.0 <= self.repulsion < float("inf"), "must be a number >= 0"),
            ("repulsion_range", self.repulsion_range, 0.0 < self.repulsion_range < float("inf"),
             "must be a number > 0 (pixels)"),
            ("distance_cost", self.distance_cost, 0.0 <= self.distance_cost < float("inf"),
             "must be a number >= 0"),
            ("targets", self.targets, 0 <= self.targets <= 100, "must be an integer in [0, 100] (0: all)"),
        ])


@dataclass(frozen=True)
class DQNParams:
    """Stable-Baselines3 DQN (``MlpPolicy``); every default is SB3 2.x's."""

    learning_rate: float = 1e-4
    """Adam learning rate (SB3 default 1e-4)."""
    linear_schedule: bool = False
    """Decay the learning rate linearly to 0 over the run (the zoo's ``lin_`` prefix)."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity in transitions (1,000,000)."""
    learning_starts: int = 100
    """Steps of pure exploration before the first gradient step (100)."""
    batch_size: int = 32
    """Minibatch size of a gradient step (32)."""
    tau: float = 1.0
    """Target-network soft-update coefficient; 1 = hard copy (1.0)."""
    gamma: float = 0.99
    """Discount (0.99)."""
    train_freq: int = 4
    """Environment steps between training phases (4)."""
    gradient_steps: int = 1
    """Gradient steps per training phase; -1 = as many as steps collected (1)."""
    target_update_interval: int = 10_000
    """Environment steps between target-network updates (10,000)."""
    exploration_fraction: float = 0.1
    """Fraction of the run over which ε falls from its initial to its final value (0.1)."""
    exploration_initial_eps: float = 1.0
    """ε at the start (1.0)."""
    exploration_final_eps: float = 0.05
    """ε after the exploration fraction (0.05)."""
    max_grad_norm: float = 10.0
    """Gradient clipping norm (10)."""
    net_arch: str = "64,64"
    """Hidden layers of the Q-network, comma-separated widths (64,64)."""

    def validate(self) -> None:
        parse_net_arch(self.net_arch)
        _check("dqn", [
            ("learning_rate", self.learning_rate, self.learning_rate > 0.0, "must be > 0"),
            ("buffer_size", self.buffer_size, self.buffer_size >= 1, "must be >= 1"),
            ("learning_starts", self.learning_starts, self.learning_starts >= 0, "must be >= 0"),
            ("batch_size", self.batch_size, self.batch_size >= 1, "must be >= 1"),
            ("tau", self.tau, 0.0 < self.tau <= 1.0, "must be in (0, 1]"),
            ("gamma", self.gamma, 0.0 <= self.gamma <= 1.0, "must be in [0, 1]"),
            ("train_freq", self.train_freq, self.train_freq >= 1, "must be >= 1"),
            ("gradient_steps", self.gradient_steps, self.gradient_steps >= 1 or self.gradient_steps == -1,
             "must be >= 1 or -1"),
            ("target_update_interval", self.target_update_interval, self.target_update_interval >= 1,
             "must be >= 1"),
            ("exploration_fraction", self.exploration_fraction, 0.0 <= self.exploration_fraction <= 1.0,
             "must be in [0, 1]"),
            ("exploration_initial_eps", self.exploration_initial_eps,
             0.0 <= self.exploration_initial_eps <= 1.0, "must be in [0, 1]"),
            ("exploration_final_eps", self.exploration_final_eps, 0.0 <= self.exploration_final_eps <= 1.0,
             "must be in [0, 1]"),
            ("max_grad_norm", self.max_grad_norm, self.max_grad_norm > 0.0, "must be > 0"),
        ])


@dataclass(frozen=True)
class PPOParams:
    """Stable-Baselines3 PPO (``MlpPolicy``), one environment; every default is SB3 2.x's."""

    learning_rate: float = 3e-4
    """Adam learning rate (SB3 default 3e-4)."""
    linear_schedule: bool = False
    """Decay the learning rate and the clip range linearly to 0 (the zoo's ``lin_`` prefix)."""
    n_steps: int = 2048
    """Steps collected per update (one env: the rollout length) (2048)."""
    batch_size: int = 64
    """Minibatch size (64)."""
    n_epochs: int = 10
    """Passes over each rollout (10)."""
    gamma: float = 0.99
    """Discount (0.99)."""
    gae_lambda: float = 0.95
    """GAE λ (0.95)."""
    clip_range: float = 0.2
    """Policy clip range (0.2)."""
    ent_coef: float = 0.0
    """Entropy bonus coefficient (0.0)."""
    vf_coef: float = 0.5
    """Value-loss coefficient (0.5)."""
    max_grad_norm: float = 0.5
    """Gradient clipping norm (0.5)."""
    net_arch: str = "64,64"
    """Hidden layers of the policy and of the value network, comma-separated widths (64,64)."""

    def validate(self) -> None:
        parse_net_arch(self.net_arch)
        _check("ppo", [
            ("learning_rate", self.learning_rate, self.learning_rate > 0.0, "must be > 0"),
            ("n_steps", self.n_steps, self.n_steps >= 2, "must be >= 2"),
            ("batch_size", self.batch_size, self.batch_size >= 2, "must be >= 2"),
            ("n_epochs", self.n_epochs, self.n_epochs >= 1, "must be >= 1"),
            ("gamma", self.gamma, 0.0 <= self.gamma <= 1.0, "must be in [0, 1]"),
            ("gae_lambda", self.gae_lambda, 0.0 <= self.gae_lambda <= 1.0, "must be in [0, 1]"),
            ("clip_range", self.clip_range, self.clip_range > 0.0, "must be > 0"),
            ("ent_coef", self.ent_coef, self.ent_coef >= 0.0, "must be >= 0"),
            ("vf_coef", self.vf_coef, self.vf_coef >= 0.0, "must be >= 0"),
            ("max_grad_norm", self.max_grad_norm, self.max_grad_norm > 0.0, "must be > 0"),
        ])


GROUPS: dict[str, type] = {"mono": MonoParams, "dqn": DQNParams, "ppo": PPOParams,
                           "oracle": OracleParams}
"""Field groups of RunParameters: name -> dataclass (reached as ``<name>.<field>``)."""


def group_fields(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in fields(cls))


# Published settings of similar tasks, from rl-baselines3-zoo's hyperparams/dqn.yml and
# hyperparams/ppo.yml (DLR-RM/rl-baselines3-zoo at commit 22e3ff2): the numbers carry over,
# nothing else. The zoo runs PPO on n_envs parallel copies; here is one continuing game, so
# its rollout n_envs x n_steps becomes n_steps (the update sees as many transitions).
# The zoo's `normalize: true` (VecNormalize of observations and rewards) is not carried over:
# every setting sees the same scaled observation (experiments.jobs.sb3) and the game's own reward.
TUNINGS: dict[str, dict[str, dict[str, object]]] = {
    "dqn": {
        "default": {},
        "cartpole": dict(learning_rate=2.3e-3, batch_size=64, buffer_size=100_000, learning_starts=1000,
                         gamma=0.99, target_update_interval=10, train_freq=256, gradient_steps=128,
                         exploration_fraction=0.16, exploration_final_eps=0.04, net_arch="256,256"),
        "mountaincar": dict(learning_rate=4e-3, batch_size=128, buffer_size=10_000, learning_starts=1000,
                            gamma=0.98, target_update_interval=600, train_freq=16, gradient_steps=8,
                            exploration_fraction=0.2, exploration_final_eps=0.07, net_arch="256,256"),
        # LunarLander-v3 and Acrobot-v1 share this tuning in the zoo
        "lunarlander": dict(learning_rate=6.3e-4, batch_size=128, buffer_size=50_000, learning_starts=0,
                            gamma=0.99, target_update_interval=250, train_freq=4, gradient_steps=-1,
                            exploration_fraction=0.12, exploration_final_eps=0.1, net_arch="256,256"),
        # the zoo's Atari numbers (Nature-DQN style) with the MLP policy
        "atari": dict(learning_rate=1e-4, batch_size=32, buffer_size=100_000, learning_starts=100_000,
                      target_update_interval=1000, train_freq=4, gradient_steps=1,
                      exploration_fraction=0.1, exploration_final_eps=0.01),
    },
    "ppo": {
        "default": {},
        # CartPole-v1: n_envs 8 x n_steps 32
        "cartpole": dict(n_steps=256, batch_size=256, gae_lambda=0.8, gamma=0.98, n_epochs=20,
                         ent_coef=0.0, learning_rate=1e-3, clip_range=0.2, linear_schedule=True),
        # Atari: n_envs 8 x n_steps 128, lin_2.5e-4, lin_0.1
        "atari": dict(n_steps=1024, n_epochs=4, batch_size=256, learning_rate=2.5e-4, clip_range=0.1,
                      linear_schedule=True, vf_coef=0.5, ent_coef=0.01),
        # MountainCar-v0: n_envs 16 x n_steps 16
        "mountaincar": dict(n_steps=256, gae_lambda=0.98, gamma=0.99, n_epochs=4, ent_coef=0.0),
        # LunarLander-v3: n_envs 16 x n_steps 1024
        "lunarlander": dict(n_steps=16384, batch_size=64, gae_lambda=0.98, gamma=0.999, n_epochs=4,
                            ent_coef=0.01),
    },
}
"""Per SB3 agent, named settings (field -> value); ``default`` is SB3's defaults."""


def tuning_set_items(agent: str, setting: str) -> list[str]:
    """The ``--set`` items of a named tuning, e.g. ``['dqn.learning_rate=0.0023', ...]``."""
    try:
        values = TUNINGS[agent][setting]
    except KeyError:
        raise ValueError(f"no tuning {agent}/{setting}; known: "
                         f"{', '.join(f'{a}/{s}' for a in TUNINGS for s in TUNINGS[a])}") from None
    return [f"{agent}.{k}={str(v).lower() if isinstance(v, bool) else v}" for k, v in values.items()]
