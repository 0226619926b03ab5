"""`horde animate`: a GIF of one agent driving on the board, every frame a real env step.

The agent plays through the Gymnasium door (``WaterWorldEnv.step`` and the
agent's ``act`` / ``learn``, the kernels of the fast loop), so the film shows
what the experiments compute.  The agent is loaded from a checkpoint (and
keeps learning unless frozen), or made fresh and optionally pre-trained with
the fast loop (``experiments.jobs.run.run(..., keep_agent=True)``).  Each frame
shows the board as ``envs.waterworld.render.draw_board`` draws it (creeps
coloured by kind, a chosen map's grid, the thrust the arbiter chose as an
arrow: argmax_a Q_tot, ties broken by the agent's draw), the player's recent
trail, and, for a neoRL agent, the arbiter's field for the creeps on the board
at that step (max_a Q_tot over the finest map's cells, as in ``horde inspect
--field``).  Frames are recorded first (cheap), then drawn by matplotlib's
FuncAnimation and written by PillowWriter, with a tqdm bar while it renders.
One GIF frame per step: frame t shows the board before step t's move.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from experiments.views.inspection import BAD_COLOUR, DPI, GOOD_COLOUR, THRUST_VECTORS, check_checkpoint_file

DEFAULT_AGENT = "N3+N7+N23"
TRAIL = 40  # steps of trail behind the player
PANEL_IN = 4.0  # inches per panel (the GIF is PANEL_IN * DPI pixels high)


def _drawn_frame_writer(fps: int):
    """A PillowWriter that takes the frame Animation.save has just drawn (matplotlib imported lazily)."""
    from matplotlib.animation import PillowWriter

    class DrawnFramePillowWriter(PillowWriter):
        """PillowWriter that takes the frame Animation.save has just drawn on the Agg canvas.

        Animation.save draws every frame (draw_idle) and PillowWriter.grab_frame
        then draws it again through savefig; on an Agg canvas the first drawing is
        already in the buffer, so copying it halves the rendering time.  Falls
        back to PillowWriter's own grab_frame whenever the buffer does not match.
        """

        def grab_frame(self, **savefig_kwargs):
            from PIL import Image

            canvas = self.fig.canvas
            frames = getattr(self, "_frames", None)
            buf = canvas.buffer_rgba() if hasattr(canvas, "buffer_rgba") else None
            w, h = (int(v) for v in self.frame_size)
            if frames is None or buf is None or savefig_kwargs or np.asarray(buf).shape[:2] != (h, w):
                return super().grab_frame(**savefig_kwargs)
            frames.append(Image.frombuffer("RGBA", (w, h), bytes(buf), "raw", "RGBA", 0, 1))

    return DrawnFramePillowWriter(fps=fps)


@dataclass
class Recording:
    """What was played, one entry per step (before that step's move)."""

    player: list = field(default_factory=list)  # float64[2] x, y
    creeps: list = field(default_factory=list)  # float64[C, 7]
    action: list = field(default_factory=list)  # int thrust chosen
    value: list = field(default_factory=list)  # float64[R, R] max_a Q_tot field, or None
    total: list = field(default_factory=list)  # accumulated reward before the step
    reward: list = field(default_factory=list)  # the step's reward
    reset: list = field(default_factory=list)  # the board was dealt anew right before this step


def make_agent_for(agent: str | None, checkpoint, params, seed: int, train_steps: int):
    """The agent to film: from a checkpoint, or fresh (pre-trained by the fast loop if asked)."""
    from experiments.jobs.run import run
    from horde.agents import AgentConfig, make_agent
    from horde.checkpoint import CheckpointError, load

    if train_steps < 0:
        raise ValueError(f"--train-steps must be >= 0, got {train_steps}")
    if checkpoint is not None:
        if train_steps:
            raise ValueError("--train-steps is for a fresh agent; a --checkpoint agent is "
                             "already trained")
        path = Path(checkpoint)
        if not path.is_file():
            raise ValueError(f"no checkpoint at {path}")
        check_checkpoint_file(path)
        try:
            a = load(path)
        except CheckpointError as exc:
            raise ValueError(str(exc)) from None
        if agent is not None and AgentConfig(name=agent).name != a.name:
            raise ValueError(f"--agent {agent} disagrees with the checkpoint's agent {a.name}")
        if hasattr(a, "extent") and tuple(a.extent) != tuple(params.extent):
            raise ValueError(f"{path}: the agent's maps tile {a.extent}, this board's player "
                             f"square is {params.extent}")
        return a
    config = AgentConfig(name=agent or DEFAULT_AGENT)
    if train_steps:
        return run(params, config, int(train_steps), int(seed), keep_agent=True).agent
    return make_agent(config, params.extent, int(seed),
                      eoi_weights=(params.reward_good, params.reward_bad), radius=params.radius)


def default_grid(agent) -> int | None:
    """The map whose grid is drawn unless ``--grid`` says otherwise: the agent's coarsest.

    A fine map's grid (N23: 529 cells on a 400-pixel panel) hides the creeps; the
    coarsest shows the cells without covering the board.  None for Brownian motion.
    """
    resolutions = getattr(agent, "resolutions", ())
    return min(resolutions) if resolutions else None


def record(agent, params, steps: int, seed: int, frozen: bool = False,
           with_field: bool = True) -> Recording:
    """Play ``steps`` env steps with ``agent`` (learning unless frozen); return what each frame shows."""
    from envs.waterworld import WaterWorldEnv

    env = WaterWorldEnv(params=params)
    obs, _ = env.reset(seed=int(seed))
    neorl = hasattr(agent, "mapset")
    rec = Recording()
    total = 0.0
    reset = False
    for _ in range(steps):
        st = env.state
        rec.player.append(st.player[:2].copy())
        rec.creeps.append(st.creeps.copy())
        rec.total.append(total)
        rec.reset.append(reset)
        if neorl and with_field:
            # the live combined field only (no per-map panels): max_a Q_tot per finest cell
            rec.value.append(agent.q_field(agent.eois_from_observation(obs)).max(axis=-1))
        else:
            rec.value.append(None)
        action = agent.act(obs)
        rec.action.append(int(action))
        nxt, reward, terminated, truncated, info = env.step(action)
        if not frozen:
            agent.learn(obs, action, nxt, info, reward=reward)
        total += reward
        rec.reward.append(float(reward))
        reset = bool(info["board_reset"])
        obs = nxt
        if terminated or truncated:  # pragma: no cover - the continuing env never ends
            obs, _ = env.reset()
            reset = True
    env.close()
    return rec


def render_gif(rec: Recording, params, out, *, grid: int | None = None, title: str = "",
               fps: int = 25, progress: bool = True) -> Path:
    """Draw a Recording into a GIF (one frame per step) with PillowWriter; returns the path."""
    from matplotlib.animation import FuncAnimation
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from envs.waterworld.core import CKIND, CX, CY
    from envs.waterworld.render import draw_board

    steps = len(rec.player)
    if steps < 1:
        raise ValueError("nothing to animate: steps must be >= 1")
    out = Path(out)
    with_field = rec.value[0] is not None
    ncols = 2 if with_field else 1
    # A bare Agg figure (no pyplot): never a window, whatever backend the session uses.
    fig = Figure(figsize=(PANEL_IN * ncols, PANEL_IN), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols, squeeze=False)
    ax = axes[0, 0]
    W, H = params.width, params.height

    def board(t):
        a = rec.action[t]
        return draw_board(params, rec.player[t], rec.creeps[t], grid=grid,
                          arrow=tuple(THRUST_VECTORS[a]))

    # the image's pixel edges are the board's coordinates (draw_board's discs use pixel centres)
    im = ax.imshow(board(0), extent=(0, W, H, 0), interpolation="nearest")
    (trail,) = ax.plot([], [], color="#3c3c8c", lw=1.2, alpha=0.6)
    ax.set_xlim(0, W)
    ax.set_ylim(H, 0)
    ax.set_xticks([])
    ax.set_yticks([])
    text = ax.set_title("", fontsize=9)
    fim = dot = None
    if with_field:
        fax = axes[0, 1]
        ex, ey = params.extent
        # the typical frame's peak, not the film's extreme: the field stays visible between
        # the rare moments a creep sits right next to the player
        vmax = max(float(np.median([np.abs(v).max() for v in rec.value])), 1e-12)
        fim = fax.imshow(rec.value[0], extent=(0, ex, ey, 0), cmap="RdBu_r", vmin=-vmax,
                         vmax=vmax, interpolation="nearest")
        (dot,) = fax.plot([], [], "o", color="#3c3c8c", ms=7, mec="white", zorder=4)
        (good_pts,) = fax.plot([], [], "o", color=GOOD_COLOUR, ms=4, ls="none", zorder=3)
        (bad_pts,) = fax.plot([], [], "o", color=BAD_COLOUR, ms=4, ls="none", zorder=3)
        fax.set_xlim(0, W)  # the board's frame, like the left panel
        fax.set_ylim(H, 0)
        fax.set_xticks([])
        fax.set_yticks([])
        fax.set_title("max_a Q_tot for these creeps", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=9)

    # the trail, broken (NaN) where a new board put the player back to the centre
    xs = np.array([p[0] for p in rec.player])
    ys = np.array([p[1] for p in rec.player])
    brk = np.array(rec.reset)

    def update(t):
        im.set_data(board(t))
        lo = max(0, t - TRAIL)
        tx, ty = xs[lo:t + 1].copy(), ys[lo:t + 1].copy()
        cut = np.flatnonzero(brk[lo + 1:t + 1])
        if cut.size:
            tx, ty = tx[cut[-1] + 1:], ty[cut[-1] + 1:]
        trail.set_data(tx, ty)
        text.set_text(f"step {t + 1:,}/{steps:,}   reward {rec.total[t]:+g}")
        if with_field:
            fim.set_data(rec.value[t])
            dot.set_data([xs[t]], [ys[t]])
            c = rec.creeps[t]
            g = c[:, CKIND] > 0
            good_pts.set_data(c[g, CX], c[g, CY])
            bad_pts.set_data(c[~g, CX], c[~g, CY])
        return ()

    update(0)
    fig.canvas.draw()
    fig.set_layout_engine("none")  # laid out once: the layout does not change between frames
    anim = FuncAnimation(fig, update, frames=steps, blit=False, repeat=False)
    bar = tqdm(total=steps, desc=f"render {out.name}", unit="frame", disable=not progress)

    def tick(i, n):
        bar.update(1)

    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        anim.save(out, writer=_drawn_frame_writer(fps), dpi=DPI, progress_callback=tick)
    finally:
        bar.close()
    return out


def animate(agent: str | None = None, steps: int = 600, checkpoint=None, grid: int | None = None,
            seed: int = 0, out="results/run.gif", train_steps: int = 0, frozen: bool = False,
            fps: int = 25, progress: bool = True) -> Path:
    """Film ``steps`` real env steps of an agent into a GIF of ``steps`` frames; returns the path.

    grid: the N of the place-cell map drawn on the board (default: the agent's
    coarsest map, :func:`default_grid`; none for Brownian motion).  The GIF is
    ``(PANEL_IN * DPI * panels) x (PANEL_IN * DPI)`` pixels, panels = 2 for a
    neoRL agent (board + field), 1 for Brownian motion.
    """
    from envs.waterworld.params import GameParams

    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"--steps must be an int >= 1, got {steps!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"--seed must be an int >= 0, got {seed!r}")
    if fps < 1:
        raise ValueError(f"--fps must be >= 1, got {fps}")
    out = Path(out)
    if out.suffix.lower() != ".gif":
        raise ValueError(f"--out {out}: the animation is written as a GIF; name it *.gif")
    params = GameParams()
    a = make_agent_for(agent, checkpoint, params, seed, train_steps)
    if grid is None:
        grid = default_grid(a)
    elif isinstance(grid, bool) or not 1 <= int(grid) <= int(min(params.extent)):
        raise ValueError(f"--grid must be in [1, {int(min(params.extent))}], got {grid!r}")
    learnt = a.steps
    rec = record(a, params, int(steps), int(seed), frozen=frozen)
    mode = "frozen" if frozen else "learning"
    title = (f"{a.name}: {learnt:,} steps learnt before, {mode}; seed {seed}"
             if a.resolutions else f"{a.name}; seed {seed}")
    return render_gif(rec, params, out, grid=grid, title=title, fps=fps, progress=progress)


def main(args) -> int:
    path = animate(args.agent, args.steps, args.checkpoint, args.grid, args.seed, args.out,
                   args.train_steps, args.frozen, args.fps, progress=not args.quiet)
    print(path)
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "animate", help="film an agent driving on the board into a GIF",
        description="Play an agent through the Gymnasium env (every frame a real step) and "
                    "write a GIF: the board with creeps, the player's trail, a map's grid and "
                    "the chosen thrust, plus the arbiter's field for the creeps on the board.")
    p.add_argument("--agent", default=None,
                   help=f"brownian, N<k> or a +-joined set (default {DEFAULT_AGENT}, or the "
                        "checkpoint's)")
    p.add_argument("--steps", type=int, default=600, help="steps = GIF frames (default 600)")
    p.add_argument("--checkpoint", default=None, help="start from this agent checkpoint")
    p.add_argument("--frozen", action="store_true", help="do not learn while filming")
    p.add_argument("--train-steps", type=int, default=0,
                   help="pre-train a fresh agent this many steps with the fast loop first")
    p.add_argument("--grid", type=int, default=None,
                   help="draw the N x N grid of this map (default: the agent's coarsest map)")
    p.add_argument("--seed", type=int, default=0, help="seed of the board and of a fresh agent")
    p.add_argument("--fps", type=int, default=25, help="GIF frames per second (default 25)")
    p.add_argument("--out", default="results/run.gif",
                   help="GIF to write (default results/run.gif: results/ is git-ignored)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)
