"""WaterWorld as a Gymnasium env: PLE's game, continuing as in the paper, seeded.

The env is a thin door onto the compiled kernels of :mod:`envs.waterworld.core`:
one compiled call per step, the state kept as the kernels' arrays, the generator
Gymnasium's ``self.np_random``. Nothing about the rules is written here.
"""
from __future__ import annotations

import enum

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .adapter import WaterWorldAdapter
from .core import (BAD, DEAD_BOARD, GOOD, PLAY_ON, deal_board, env_decide_boxed, kind_reward,
                   set_swapped, write_observation)
from .params import GameParams
from .render import BoardView, draw_board
from horde.rngbox import BoxedRng
from .state import WaterWorldState

_BODY_AFTER = 4  # env_decide's out_info: post-move x, y, vx, vy, then n_good, n_bad


class Ending(str, enum.Enum):
    """What happens when no GOOD creep is left."""

    CONTINUING = "continuing"
    """The paper's setting: the board is dealt anew and play goes on (never terminates)."""
    EPISODIC = "episodic"
    """PLE's game over: the episode terminates; the final board is left as it ended."""

    @classmethod
    def parse(cls, value) -> "Ending":
        try:
            return cls(value)
        except ValueError:
            raise ValueError(f"ending must be one of {[e.value for e in cls]}, "
                             f"got {value!r}") from None


def game_params_from(params: GameParams | None, **game_kwargs) -> GameParams:
    """The envs' game parameters: ``params`` as given, else built from their keywords."""
    if params is None:
        return GameParams(**game_kwargs)
    if not isinstance(params, GameParams):
        raise ValueError(f"params must be a GameParams, got {type(params).__name__}")
    return params


def sync_rewards(params: GameParams, kp: np.ndarray, steps: int) -> tuple[float, float]:
    """Moving rewards in an env: set ``kp``'s paying kind for the step after ``steps`` steps since
    the reset; return the (GOOD, BAD) rewards the game now pays (the info's ``kind_rewards``)."""
    set_swapped(kp, params.swapped(steps))
    return float(kind_reward(kp, GOOD)), float(kind_reward(kp, BAD))


def check_render_mode(render_mode, modes) -> None:
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode must be one of {modes} or None, got {render_mode!r}")


class WaterWorldEnv(gym.Env):
    """Karpathy's WaterWorld as PLE runs it (``horde/WaterWorld-v0``).

    ==============  ==============================================================
    Observation     ``Box(float64, (4 + 3C,))``, pixels, not normalised:
                    ``[x, y, vx, vy, c0_x, c0_y, c0_kind, ..., c{C-1}_kind]``;
                    x, y: the player's capture-box centre in [0, W - 2r] x
                    [0, H - 2r]; vx, vy in pixels / s, |v| <= 40 v0; creeps'
                    x, y in [r, W - r] x [r, H - r]; kind +1 GOOD / -1 BAD.
    Actions         ``Discrete(4)``: 0 up, 1 left, 2 right, 3 down (thrust v0 =
                    W / 4 pixels / s); ``Discrete(5)`` with ``noop=True`` (4 NOOP).
    Reward          +1 per GOOD creep, -1 per BAD creep captured this step, +5
                    when no GOOD creep is left (defaults; see ``GameParams``).
    Moving rewards  ``swap_rewards_at=S`` (GameParams): from the S-th step since the reset
                    on, GOOD and BAD swap roles (payments, win, dead board); the
                    observed kinds stay.
    Termination     never (``ending="continuing"``, the paper: the board is dealt
                    anew); ``ending="episodic"``: when no GOOD creep is left (PLE).
    Truncation      none by itself; use ``max_episode_steps`` with ``gymnasium.make``.
    Frame skip      ``frame_skip=k`` (like the Atari envs' ``frameskip``; PLE's
                    ``frame_skip``): a step is one decision, its thrust held for k
                    frames of dt = 1/fps s, their rewards summed; a win or a dead
                    board ends it early. Default 1: a step is a frame.
    Info            ``captured_good``, ``captured_bad`` (this step), ``board_reset``
                    (the board was dealt anew after this step), ``transition``
                    (the body moved: False only on a board dealt without GOOD
                    creeps), ``player_before_reset`` (float64[4], the post-move
                    x, y, vx, vy: the learners' s' when the board was reset),
                    ``frames`` (frames this step played: ``frame_skip``, fewer when
                    it ended early, 0 on a dead board), ``eois_before_reset``
                    (float64[C, 2], the creeps' x, y after the step as the
                    object-vector streams see them, before any reset: a creep
                    caught this step where it was caught, before it respawned;
                    the others post-move).
                    ``kind_rewards`` ((reward of a GOOD creep, of a BAD one) from the
                    next step on: what an oracle is told; in the reset info too when
                    ``swap_rewards_at`` is set).
    Render modes    ``rgb_array`` (uint8[H, W, 3]), ``human`` (matplotlib window);
                    ``grid=N`` overlays an N x N place-cell map.
    ==============  ==============================================================

    Version history: v0 — first release, PLE's rules per docs/waterworld-rules.md;
    ``frame_skip`` and a real ``fps`` added later (their defaults change nothing); info
    ``eois_before_reset`` added (nothing else changed).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 50}

    def __init__(self, render_mode: str | None = None, width: int = 250, height: int = 250,
                 num_creeps: int = 8, fps: float = 50, reward_good: float = 1.0,
                 reward_bad: float = -1.0, reward_win: float = 5.0, noop: bool = False,
                 ending: str | Ending = Ending.CONTINUING, grid: int | None = None,
                 params: GameParams | None = None, frame_skip: int = 1,
                 swap_rewards_at: int | None = None) -> None:
        self.params = params = game_params_from(
            params, width=width, height=height, num_creeps=num_creeps, fps=fps,
            reward_good=reward_good, reward_bad=reward_bad, reward_win=reward_win, noop=noop,
            frame_skip=frame_skip, swap_rewards_at=swap_rewards_at)
        self.ending = Ending.parse(ending)
        check_render_mode(render_mode, self.metadata["render_modes"])
        if grid is not None and (isinstance(grid, bool) or not isinstance(grid, (int, np.integer))
                                 or not 1 <= grid <= min(params.extent)):
            raise ValueError(f"grid must be None or an integer in [1, {int(min(params.extent))}], "
                             f"got {grid!r}")
        self.render_mode = render_mode
        self.grid = grid
        self.metadata = dict(self.metadata, render_fps=params.fps)
        self._kp = params.kernel_params()
        self._kind_rewards = sync_rewards(params, self._kp, 0)
        self._continuing = self.ending is Ending.CONTINUING
        self.action_space = spaces.Discrete(params.num_actions)
        self.observation_space = self._build_observation_space(params)
        self.state = WaterWorldState.empty(params)
        self._obs = np.zeros(params.obs_size, dtype=np.float64)
        self._info = np.zeros(6, dtype=np.float64)
        self._seen = np.zeros((params.num_creeps, 3), dtype=np.float64)  # x, y, caught
        self._boxed = BoxedRng()  # np_random, boxed for the per-step kernel (horde.rngbox)
        self._over = False
        self._view = BoardView(params.fps)

    @staticmethod
    def _build_observation_space(params: GameParams) -> spaces.Box:
        r = params.radius
        ex, ey = params.extent
        vmax = 40.0 * params.v0  # thrust v0 per step, decay 0.975: |v| stays below 40 v0
        big = float(max(params.width, params.height))
        low = [0.0, 0.0, -vmax, -vmax] + [0.0, 0.0, -1.0] * params.num_creeps
        high = [ex, ey, vmax, vmax] + [big, big, 1.0] * params.num_creeps
        del r
        return spaces.Box(np.array(low), np.array(high), dtype=np.float64)

    # -- Gymnasium API -------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.state = WaterWorldState.empty(self.params)
        self._kind_rewards = sync_rewards(self.params, self._kp, 0)
        deal_board(self._kp, self.state.player, self.state.creeps, self.np_random)
        self._over = False
        write_observation(self.state.player, self.state.creeps, self._obs)
        if self.render_mode == "human":
            self.render()
        info = {} if self.params.swap_rewards_at is None else {"kind_rewards": self._kind_rewards}
        return self._obs.copy(), info

    def step(self, action):
        if self._over:
            raise RuntimeError("step() called after the episode terminated: call reset()")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an integer in [0, {self.action_space.n - 1}], "
                             f"got {action!r}")
        state = self.state
        reward, status, frames = env_decide_boxed(
            self._kp, state.player, state.creeps, int(action), self._boxed(self.np_random),
            self._continuing, self._obs, self._info, self._seen)
        g, b = int(self._info[4]), int(self._info[5])
        state.steps += 1
        if self.params.swap_rewards_at is not None:
            self._kind_rewards = sync_rewards(self.params, self._kp, state.steps)
        state.good += g
        state.bad += b
        reset = status != PLAY_ON
        terminated = reset and not self._continuing
        if reset and self._continuing:
            state.resets += 1
        self._over = terminated
        info = {"captured_good": g, "captured_bad": b, "board_reset": reset and self._continuing,
                "transition": status != DEAD_BOARD,
                "player_before_reset": self._info[:_BODY_AFTER].copy(), "frames": int(frames),
                "eois_before_reset": self._seen[:, :2].copy(),
                "kind_rewards": self._kind_rewards}
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), float(reward), terminated, False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode= to the env")
            return None
        return self._view.present(draw_board(self.params, self.state.player, self.state.creeps,
                                             grid=self.grid), self.render_mode)

    def close(self):
        self._view.close()

    def horde_adapter(self):
        """The horde's view of this env (envs.waterworld.adapter): what ``make_agent(config,
        env)`` gives the agent to read its observations with."""
        return WaterWorldAdapter(self)

    # -- State access -----------------------------------------------------------------
    def get_state(self) -> WaterWorldState:
        """A copy of the whole game state (arrays and counters)."""
        return self.state.copy()

    def set_state(self, state: WaterWorldState) -> None:
        """Put a saved board back (a copy of it); the generator is left as it is."""
        if state.player.shape != (4,) or state.creeps.shape != (self.params.num_creeps, 7):
            raise ValueError(f"state shapes {state.player.shape}, {state.creeps.shape} do not "
                             f"match this env: (4,), ({self.params.num_creeps}, 7)")
        self.state = state.copy()
        self.state.player = np.ascontiguousarray(self.state.player, dtype=np.float64)
        self.state.creeps = np.ascontiguousarray(self.state.creeps, dtype=np.float64)
        self._over = False
        self._kind_rewards = sync_rewards(self.params, self._kp, self.state.steps)
        write_observation(self.state.player, self.state.creeps, self._obs)
