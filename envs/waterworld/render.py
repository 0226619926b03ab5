"""Drawing a WaterWorld board into an RGB array, with numpy only (no pygame).

Creeps and the player are discs of radius r centred on their positions, as PLE
draws them (so the player, living in [0, W - 2r], can stick half out of the top
and left edges: PLE's drawing offset, kept). An optional NRES grid of resolution
N tiles the player's square [0, W - 2r] x [0, H - 2r] (the paper's discretization
figure), and an optional arrow shows a direction from the player (e.g. Q_tot).
"""
from __future__ import annotations

import numpy as np

from .core import CKIND, CX, CY
from .params import GameParams

BACKGROUND = (255, 255, 255)
GOOD_COLOUR = (40, 140, 40)
BAD_COLOUR = (150, 95, 95)
PLAYER_COLOUR = (60, 60, 140)
GRID_COLOUR = (170, 170, 200)
ARROW_COLOUR = (230, 140, 0)


def _disc(img: np.ndarray, cx: float, cy: float, r: float, colour) -> None:
    h, w, _ = img.shape
    x0, x1 = max(int(cx - r), 0), min(int(cx + r) + 2, w)
    y0, y1 = max(int(cy - r), 0), min(int(cy + r) + 2, h)
    if x0 >= x1 or y0 >= y1:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    mask = (xx + 0.5 - cx) ** 2 + (yy + 0.5 - cy) ** 2 <= r * r
    img[y0:y1, x0:x1][mask] = colour


def _line(img: np.ndarray, x0, y0, x1, y1, colour, width: int = 1) -> None:
    h, w, _ = img.shape
    n = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
    xs = np.rint(np.linspace(x0, x1, n)).astype(int)
    ys = np.rint(np.linspace(y0, y1, n)).astype(int)
    for d in range(-(width // 2), width - width // 2):
        for xo, yo in ((d, 0), (0, d)):
            xx, yy = xs + xo, ys + yo
            ok = (xx >= 0) & (xx < w) & (yy >= 0) & (yy < h)
            img[yy[ok], xx[ok]] = colour


def draw_grid(img: np.ndarray, params: GameParams, n: int) -> None:
    """Cell boundaries of an N x N place-cell map over the player's square."""
    ex, ey = params.extent
    for k in range(n + 1):
        x = min(k * ex / n, img.shape[1] - 1)
        y = min(k * ey / n, img.shape[0] - 1)
        _line(img, x, 0, x, ey, GRID_COLOUR)
        _line(img, 0, y, ex, y, GRID_COLOUR)


def draw_board(params: GameParams, player: np.ndarray, creeps: np.ndarray,
               grid: int | None = None, arrow: tuple[float, float] | None = None) -> np.ndarray:
    """The board as uint8[H, W, 3]; ``arrow`` is a direction (dx, dy) drawn from the player."""
    img = np.empty((params.height, params.width, 3), dtype=np.uint8)
    img[:] = BACKGROUND
    if grid:
        draw_grid(img, params, int(grid))
    r = params.radius
    for i in range(creeps.shape[0]):
        colour = GOOD_COLOUR if creeps[i, CKIND] > 0 else BAD_COLOUR
        _disc(img, creeps[i, CX], creeps[i, CY], r, colour)
    _disc(img, player[0], player[1], r, PLAYER_COLOUR)
    if arrow is not None:
        dx, dy = float(arrow[0]), float(arrow[1])
        norm = (dx * dx + dy * dy) ** 0.5
        if norm > 0:
            length = 3.0 * r
            x1, y1 = player[0] + dx / norm * length, player[1] + dy / norm * length
            _line(img, player[0], player[1], x1, y1, ARROW_COLOUR, width=3)
            _disc(img, x1, y1, max(2.0, r / 3), ARROW_COLOUR)
    return img


class BoardView:
    """Where an env's frames go: returned (``rgb_array``) or shown in a window (``human``).

    The window is a matplotlib figure opened on the first ``human`` frame; it is not
    part of an env's state, so a view pickles without it.
    """

    def __init__(self, fps: int, title: str = "WaterWorld") -> None:
        self.fps = fps
        self.title = title
        self._fig = self._ax = self._image = None

    def present(self, frame: np.ndarray, render_mode: str):
        """The env's ``render()`` result for ``frame``: the frame itself, or None once shown."""
        if render_mode == "rgb_array":
            return frame
        import matplotlib
        import matplotlib.pyplot as plt

        if self._fig is None:
            self._fig, self._ax = plt.subplots(num=self.title)
            self._ax.set_axis_off()
            self._image = self._ax.imshow(frame)
        else:
            self._image.set_data(frame)
        self._fig.canvas.draw_idle()
        if matplotlib.get_backend().lower() != "agg":
            plt.pause(1.0 / max(self.fps, 1))
        else:
            self._fig.canvas.draw()
        return None

    def close(self) -> None:
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = self._ax = self._image = None

    def __getstate__(self):
        return dict(self.__dict__, _fig=None, _ax=None, _image=None)
