"""A MiniGrid horde's learners over the grid: one learner's values per square and heading.

The idea: a navigator on MiniGrid (horde.navigation, envs.minigrid) has place maps with one
cell per square and the heading suffix ``h4`` (``N16h4``): its learner k holds
``Q_k[s, a]`` with ``s = b * 4 + h``, b the square's place cell (``row * n + col``) and h
MiniGrid's direction (0 east, 1 south, 2 west, 3 north). Its value on square (col, row)
facing h is ``V_k = max_a Q_k[s, a]`` over the adapter's three actions. This module draws
those values over a grid layout taken from the env itself (reset with a seed): walls
masked, the goal square outlined, the agent's start marked; by default the learner whose
target is that layout's goal square (the one the arbiter weighs +1 there).

Two figures: :func:`plot_headings` (one learner, one layout, a panel per heading: what
``horde inspect CHECKPOINT --grid`` draws) and :func:`plot_layouts` (one learner over several
layouts, the maximum over headings, with each layout's walls: FourRooms draws new wall gaps
every episode, while a learner's values are one table for all of them). The agent comes
from a checkpoint (``horde run minigrid-... --checkpoint``: ``OUT/<agent>/run_<i>.agent.npz``).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DIRECTIONS = ("east", "south", "west", "north")
"""MiniGrid's agent_dir 0..3 (the heading cell of ``h4``)."""
NUM_ACTIONS = 3
"""The adapter's actions (left, right, forward): the columns a learner's maximum is taken over."""
ARROW = {0: (1, 0), 1: (0, 1), 2: (-1, 0), 3: (0, -1)}


@dataclass
class Layout:
    """One episode's grid: ``wall`` bool[rows, cols], the goal and the start (col, row), start dir."""

    env: str
    seed: int
    wall: np.ndarray
    goal: tuple[int, int]
    start: tuple[int, int]
    start_dir: int
    episode: int = 0
    """Which episode of the env reset with ``seed`` (0: the first, after the seeded reset)."""
    moves: int | None = None
    """The fewest of the adapter's actions from the start onto the goal (the length of the
    ceiling's plan, ``MiniGridAdapter.shortest_path``), when asked for; else None."""


def layout(env_id: str, seed: int) -> Layout:
    """The grid of ``env_id`` reset with ``seed`` (its walls, goal and start)."""
    return episode_layouts(env_id, seed, 1)[0]


def episode_layouts(env_id: str, seed: int, episodes: int, moves: bool = False) -> list[Layout]:
    """The layouts of the first ``episodes`` episodes of an env reset with ``seed`` once and then
    without a seed, as every run of experiments.jobs.nav_run does (training: the run's seed;
    evaluation: seed + 1000). MiniGrid draws a layout at reset only (turns and moves draw
    nothing), so the sequence is the seed's, whatever the agent did: episode k of a run file
    played layout k. ``moves``: also plan each layout's shortest path (``Layout.moves``; a
    breadth-first search per episode, about 2 ms on FourRooms)."""
    from envs.minigrid import MiniGridAdapter
    from experiments.jobs.nav_run import make_env

    env = make_env(env_id)
    ad = MiniGridAdapter(env)
    u = ad.unwrapped
    out = []
    for k in range(int(episodes)):
        env.reset(seed=int(seed)) if k == 0 else env.reset()
        wall = np.zeros((u.height, u.width), dtype=bool)
        for i, cell in enumerate(u.grid.grid):
            if cell is not None and cell.type == "wall":
                wall[i // u.width, i % u.width] = True
        col, row = (int(v) for v in u.agent_pos)
        out.append(Layout(env_id, int(seed), wall, ad.find_goal(), (col, row), int(u.agent_dir), k,
                          len(ad.shortest_path()) if moves else None))
    env.close()
    return out


def copy_episode_layouts(env_id: str, seed: int, episode_end, copies: int,
                         moves: bool = False) -> list[Layout]:
    """The layouts of a run's episodes, aligned with its ``episode_end``, when the run stepped
    ``copies`` copies of the env in turn: Stable-Baselines3's ``DummyVecEnv``, as the PPO runs
    of experiments.jobs.nav_sb3 do with 8 (``ZooPPO.n_envs``). Copy i is reset with ``seed + i``
    once and then without a seed, and one clock counts every step of every copy, copy 0's first
    in each round, so the episode that ended at step ``e`` was played by copy ``(e - 1) %
    copies``, and it was that copy's next episode. ``copies=1`` gives :func:`episode_layouts`."""
    if isinstance(copies, bool) or not isinstance(copies, (int, np.integer)) or copies < 1:
        raise ValueError(f"copies={copies!r}: the number of env copies, an int >= 1")
    ends = np.asarray(episode_end, dtype=np.int64)
    if ends.size and (ends[0] < 1 or np.any(np.diff(ends) <= 0)):
        raise ValueError("episode_end: the steps the episodes ended at, >= 1 and increasing "
                         f"(got {ends[:5].tolist()}...)")
    which = (ends - 1) % int(copies)
    out: list[Layout | None] = [None] * len(ends)
    for i in range(int(copies)):
        idx = np.flatnonzero(which == i)
        for j, lay in zip(idx, episode_layouts(env_id, int(seed) + i, len(idx), moves)):
            out[j] = lay
    return out


def room(lay: Layout, square: tuple[int, int]) -> int | None:
    """FourRooms' room (0 top left, 1 top right, 2 bottom left, 3 bottom right) of a square
    (col, row), None on the inner walls' lines (a gap); the walls stand at the middle column
    and row (``width // 2``, ``height // 2``)."""
    rows, cols = lay.wall.shape
    c, r = square
    mc, mr = cols // 2, rows // 2
    if c == mc or r == mr:
        return None
    return int(c > mc) + 2 * int(r > mr)


def success_by_room(successes, layouts: list[Layout]) -> dict[str, tuple[int, int]]:
    """(episodes, successes) of the episodes whose goal is in the start's room (``same``) and in
    another room (``other``); episodes starting or ending on a gap are left out."""
    out = {"same": [0, 0], "other": [0, 0]}
    for ok, lay in zip(successes, layouts):
        a, b = room(lay, lay.start), room(lay, lay.goal)
        if a is None or b is None:
            continue
        key = "same" if a == b else "other"
        out[key][0] += 1
        out[key][1] += int(bool(ok))
    return {k: (v[0], v[1]) for k, v in out.items()}


def grid_map(agent):
    """(position, MapSpec) of the agent's map with one place cell per square and a heading: the
    first place map with the heading suffix; ValueError naming the agent's maps otherwise."""
    for m, sp in enumerate(agent.specs):
        if sp.prefix == "N" and sp.h > 1 and sp.v == 1:
            return m, sp
    raise ValueError(f"{agent.name}: no place map with a heading suffix (e.g. N16h4) to draw "
                     "over a MiniGrid grid")


def goal_learner(agent, lay: Layout) -> str:
    """The label (``N16h4[row,col]``) of the learner whose target is the layout's goal square."""
    m, sp = grid_map(agent)
    col, row = lay.goal
    if not (0 <= row < sp.n and 0 <= col < sp.n):
        raise ValueError(f"goal square {lay.goal} is off {sp.name}'s {sp.n} x {sp.n} cells")
    return f"{sp.name}[{row},{col}]"


def heading_values(agent, learner, actions: int = NUM_ACTIONS) -> np.ndarray:
    """float64[H, n, n]: V = max over the first ``actions`` actions of the learner's Q, per heading
    and square [row, col] (the learner's map must be a place map with a heading suffix)."""
    m, _ = agent.mapset.locate(learner)
    sp = agent.specs[m]
    if sp.prefix != "N" or sp.h < 2 or sp.v != 1:
        raise ValueError(f"learner {learner!r} is on {sp.name}: draw a learner of a place map "
                         "with a heading suffix (e.g. N16h4[3,4])")
    q = np.asarray(agent.learner(learner), dtype=np.float64)[:, :actions]
    return q.max(axis=1).reshape(sp.n, sp.n, sp.h).transpose(2, 0, 1)


def greedy_actions(agent, learner, actions: int = NUM_ACTIONS) -> np.ndarray:
    """int64[H, n, n]: argmax over the first ``actions`` actions (lowest on ties), -1 where all tie."""
    m, _ = agent.mapset.locate(learner)
    sp = agent.specs[m]
    q = np.asarray(agent.learner(learner), dtype=np.float64)[:, :actions]
    g = np.where(q.max(axis=1) > q.min(axis=1), q.argmax(axis=1), -1)
    return g.reshape(sp.n, sp.n, sp.h).transpose(2, 0, 1)


def path_steps(lay: Layout, target: tuple[int, int]) -> np.ndarray:
    """int64[rows, cols]: forward moves from each open square to ``target`` (col, row) in this
    layout (breadth-first over the four neighbours, turns not counted); -1 for walls and squares
    that cannot reach it."""
    rows, cols = lay.wall.shape
    d = np.full((rows, cols), -1, dtype=np.int64)
    c0, r0 = target
    d[r0, c0] = 0
    frontier = [(r0, c0)]
    while frontier:
        nxt = []
        for r, c in frontier:
            for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
                rr, cc = r + dr, c + dc
                if 0 <= rr < rows and 0 <= cc < cols and not lay.wall[rr, cc] and d[rr, cc] < 0:
                    d[rr, cc] = d[r, c] + 1
                    nxt.append((rr, cc))
        frontier = nxt
    return d


def greedy_reach(agent, learner, lay: Layout, max_steps: int = 100, seed: int = 0) -> np.ndarray:
    """bool[H, rows, cols]: from which (heading, square) the learner's own greedy policy (argmax
    over the three actions, ties uniform from ``seed``) enters its target within ``max_steps``
    in this layout, walls and target False. MiniGrid's motion: left and right turn, forward
    moves to the square ahead unless it is a wall (then nothing moves). With the layout's goal
    as its only EoI the navigator's greedy policy is its goal learner's, so this is what the
    greedy evaluation would do from every start."""
    q = np.asarray(agent.learner(learner), dtype=np.float64)[:, :NUM_ACTIONS]
    m, k = agent.mapset.target(learner)
    sp = agent.specs[m]
    n, h = sp.n, sp.h
    q = q.reshape(n, n, h, NUM_ACTIONS)
    tc, tr = k % n, k // n
    rng = np.random.Generator(np.random.PCG64(seed))
    rows, cols = lay.wall.shape
    out = np.zeros((4, rows, cols), dtype=bool)
    for r0 in range(rows):
        for c0 in range(cols):
            if lay.wall[r0, c0] or (c0, r0) == (tc, tr):
                continue
            for d0 in range(4):
                r, c, d = r0, c0, d0
                for _ in range(max_steps):
                    v = q[r, c, d]
                    best = np.flatnonzero(v == v.max())
                    a = int(best[0] if best.size == 1 else rng.choice(best))
                    if a == 0:
                        d = (d - 1) % 4
                    elif a == 1:
                        d = (d + 1) % 4
                    else:
                        dc, dr = ARROW[d]
                        if not lay.wall[r + dr, c + dc]:
                            r, c = r + dr, c + dc
                            if (c, r) == (tc, tr):
                                out[d0, r0, c0] = True
                                break
    return out


def _masked(values: np.ndarray, wall: np.ndarray) -> np.ndarray:
    v = np.asarray(values, dtype=np.float64)
    n = wall.shape
    return np.ma.masked_array(v[:n[0], :n[1]], mask=wall)


def _draw(ax, values, lay: Layout, target, vmax, cmap, title, arrows=None):
    from matplotlib.patches import Rectangle

    import matplotlib as mpl

    cm = mpl.colormaps[cmap].with_extremes(bad="0.35")  # walls
    im = ax.imshow(_masked(values, lay.wall), cmap=cm, vmin=0.0, vmax=vmax, origin="upper",
                   interpolation="nearest", extent=(0, lay.wall.shape[1], lay.wall.shape[0], 0))
    tc, tr = target
    ax.add_patch(Rectangle((tc, tr), 1, 1, fill=False, edgecolor="red", lw=1.8))
    sc, sr = lay.start
    dx, dy = ARROW[lay.start_dir]
    ax.annotate("", xy=(sc + 0.5 + 0.35 * dx, sr + 0.5 + 0.35 * dy),
                xytext=(sc + 0.5 - 0.35 * dx, sr + 0.5 - 0.35 * dy),
                arrowprops=dict(arrowstyle="->", color="white", lw=1.5))
    if arrows is not None:  # forward where the learner's best action is forward
        rows, cols = np.nonzero((arrows == 2) & ~lay.wall)
        ax.scatter(cols + 0.5, rows + 0.5, s=3, color="white", alpha=0.6, lw=0)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=8)
    return im


def plot_headings(agent, lay: Layout, learner: str | None = None, cmap: str = "viridis"):
    """One learner over one layout, a panel per heading (east, south, west, north): V = max_a Q
    per square, walls dark grey, the learner's target outlined red, the start an arrow."""
    from experiments.views.inspection import pyplot

    learner = learner or goal_learner(agent, lay)
    values = heading_values(agent, learner)
    m, k = agent.mapset.target(learner)
    n = agent.specs[m].n
    target = (k % n, k // n)
    vmax = float(values.max()) if values.max() > 0 else 1.0
    plt = pyplot()
    fig, axes = plt.subplots(1, values.shape[0], figsize=(3.0 * values.shape[0] + 0.8, 3.4),
                             layout="constrained", squeeze=False)
    for h, ax in enumerate(axes[0]):
        im = _draw(ax, values[h], lay, target, vmax, cmap, f"facing {DIRECTIONS[h % 4]}")
    fig.colorbar(im, ax=axes[0].tolist(), shrink=0.8, label="V = max_a Q (3 actions)")
    label = agent.mapset.learner_label(learner)
    fig.suptitle(f"{agent.mapset.learner_name(learner)} = {label} of {agent.name}, "
                 f"{agent.steps:,} steps learnt; {lay.env} reset with seed {lay.seed} "
                 f"(walls dark, target red, start arrow)", fontsize=9)
    return fig


def plot_layouts(agent, layouts: list[Layout], learner: str, cmap: str = "viridis",
                 gamma: float | None = None):
    """One learner over several layouts: top row its V (max over headings) with each layout's
    walls; bottom row ``gamma ** (forward moves to the target)`` in that layout (turns not
    counted): what a learner of that layout alone would approach."""
    from experiments.views.inspection import pyplot

    values = heading_values(agent, learner).max(axis=0)
    m, k = agent.mapset.target(learner)
    n = agent.specs[m].n
    target = (k % n, k // n)
    g = float(agent.config.gamma if gamma is None else gamma)
    vmax = float(values.max()) if values.max() > 0 else 1.0
    plt = pyplot()
    fig, axes = plt.subplots(2, len(layouts), figsize=(3.1 * len(layouts) + 0.9, 6.4),
                             layout="constrained", squeeze=False)
    for j, lay in enumerate(layouts):
        im = _draw(axes[0, j], values, lay, target, vmax, cmap,
                   f"learnt V, walls of episode {lay.episode}")
        d = path_steps(lay, target)
        ideal = np.where(d >= 0, g ** np.maximum(d, 0), 0.0)
        im2 = _draw(axes[1, j], ideal, lay, target, 1.0, cmap,
                    f"{g:g}^(moves to the target), episode {lay.episode}")
    fig.colorbar(im, ax=axes[0].tolist(), shrink=0.8, label="V = max over heading, action")
    fig.colorbar(im2, ax=axes[1].tolist(), shrink=0.8, label="gamma^(moves)")
    seeds = sorted({lay.seed for lay in layouts})
    fig.suptitle(f"{agent.mapset.learner_label(learner)} of {agent.name} ({agent.steps:,} steps "
                 f"learnt) over {layouts[0].env} layouts\n(episodes of the env reset with seed "
                 f"{', '.join(map(str, seeds))}; walls dark, target red, start arrow)", fontsize=8)
    return fig


# --------------------------------------------------------------------------- from a checkpoint
def env_of_checkpoint(path: Path) -> str | None:
    """The env id of the navigation run a checkpoint belongs to (``OUT/nav.json``), None if unknown."""
    meta = Path(path).parent.parent / "nav.json"
    if not meta.is_file():
        return None
    try:
        return json.loads(meta.read_text()).get("env")
    except (OSError, ValueError):
        return None


def default_layout_seed(path: Path) -> int:
    """The seed of the run's first evaluation episode (its run file's seed + 1000), else 0."""
    from experiments.episodes import load_episodes
    from experiments.jobs.nav_run import EVAL_SEED_OFFSET

    name = Path(path).name
    run = Path(path).with_name(name.replace(".agent.npz", ".npz")) if name.endswith(".agent.npz") else None
    if run is None or not run.is_file():
        return 0
    try:
        return int(load_episodes(run)["seed"]) + EVAL_SEED_OFFSET
    except ValueError:
        return 0
