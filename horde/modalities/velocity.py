"""The velocity suffix ``v<V>``: the body's velocity cell, joined with any modality's state.

A map named ``<base>v<V>`` (``N7v3``, docs/method.md "Modalities") reads the state
``s = b * V² + v``: ``b`` the base modality's state and ``v`` the cell of the body's
velocity ``(vx, vy)`` (pixels per second, at decision time; after the move for s')
on a V x V grid over ``[-vmax, vmax]²``, ``vmax`` the agent's ``velocity_max``:
``vcol = floor((vx + vmax) / (2 vmax) * V)`` clipped to ``[0, V - 1]``, ``vrow``
the same of ``vy``, ``v = vrow * V + vcol`` (row-major, like place cells). Targets,
cumulants and the arbiter's rule stay the base modality's, so ``V = 1`` (one
velocity cell, ``v = 0``) is the base map exactly. The one idea: the suffix is a
product of state spaces, written once here for every modality.
"""
from __future__ import annotations

import math

from numba import njit

from horde.cells import centred_bin

VELOCITY_MAX = 350.0
"""Default ``velocity_max`` (pixels/s); the sweep behind it is in docs/modalities.md."""


@njit(cache=True, inline="always")
def velocity_axis(u, vmax, v):
    """``floor((u + vmax) / (2 vmax) * V)`` clipped to [0, V - 1] (int64)."""
    return centred_bin(u, vmax, v)


@njit(cache=True, inline="always")
def velocity_cell(vx, vy, vmax, v):
    """The body's velocity cell ``vrow * V + vcol`` in a V x V grid over [-vmax, vmax]²."""
    return velocity_axis(vy, vmax, v) * v + velocity_axis(vx, vmax, v)


@njit(cache=True, inline="always")
def join(base, vx, vy, vmax, v):
    """The joint state ``base * V² + velocity_cell``; ``base`` itself when V == 1."""
    if v == 1:
        return base
    return base * (v * v) + velocity_cell(vx, vy, vmax, v)


def check_velocity_max(value) -> float:
    """``velocity_max`` as a float > 0, or a ValueError saying what is allowed."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__float__"):
        raise ValueError(f"velocity_max={value!r}: must be a number of pixels/s > 0")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"velocity_max={value!r}: must be a finite number of pixels/s > 0")
    return v
