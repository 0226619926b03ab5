"""What an env gives the horde: the adapter interface, and its one check.

An adapter is one small object per env (one file in ``envs/``) that translates the env's
state into the neutral observation (:mod:`horde.observation`) and the horde's action index
into the env's action. horde reads adapters by duck typing: nothing here imports an env.

============  ================================================================================
attribute     meaning
============  ================================================================================
extent        ``(ex, ey)``: the body's square ``[0, ex] x [0, ey]``, tiled by the place maps
actions       the env's action for each horde action ``a = 0 .. A - 1`` (``A = len(actions)``)
action_names  a word per horde action, for docs and figures
kinds         the EoIs' kinds (``("goal",)``, ``("good", "bad")``)
kind_weights  each kind's static priority (the reward of reaching it: ``(1.0,)``)
num_eois      EoIs per step (C, fixed)
velocity_max  half-width of the velocity grid of ``v<V>`` maps; None: the body has no velocity
headings      whether the body has a heading (``h<H>`` maps need it)
displacement  ``(E_x, E_y)``: half-widths of the object-vector grid (``O<m>`` maps)
clips         whether positions may leave the extent (then clipped, never refused)
============  ================================================================================

Methods (``o`` is the :class:`horde.observation.Observation` to fill):
``begin(obs, info, o)`` after the env's reset (fills ``o.body``, ``o.eois``);
``observe(obs, o)`` before a decision (the same two); ``after(obs, reward, terminated,
truncated, info, o)`` after the env's step, before any reset (fills ``o.body_t``,
``o.eois_t``, sets ``o.transition``); ``success(reward, terminated, truncated, info)``: did
the episode that just ended reach its goal.

An agent built without its env (``NeoRLAgent(...)``, ``make_agent(config)``) reads an env's
observations through :func:`default_adapter`: the adapter the installed distribution
names as its home env's (the entry point group ``horde.default_adapter`` of
pyproject.toml), so horde's code names no env.
"""
from __future__ import annotations

import math

ATTRIBUTES = ("extent", "actions", "action_names", "kinds", "kind_weights", "num_eois",
              "velocity_max", "headings", "displacement", "clips")
METHODS = ("begin", "observe", "after", "success")
DEFAULT_GROUP = "horde.default_adapter"
"""The entry point group whose one entry makes the default adapter (called with no arguments)."""


def check_adapter(adapter) -> None:
    """Raise ValueError (one line) naming the first attribute or method the adapter lacks or
    holds wrongly; return None if it can drive a horde."""
    name = type(adapter).__name__
    for a in ATTRIBUTES + METHODS:
        if not hasattr(adapter, a):
            raise ValueError(f"{name} is not a horde adapter: it lacks {a!r} "
                             f"(an adapter has {', '.join(ATTRIBUTES + METHODS)})")
    try:
        ex, ey = (float(v) for v in adapter.extent)
    except (TypeError, ValueError):
        raise ValueError(f"{name}.extent={adapter.extent!r}: must be a pair of floats") from None
    if not (ex > 0 and ey > 0 and math.isfinite(ex) and math.isfinite(ey)):
        raise ValueError(f"{name}.extent={adapter.extent!r}: must be two positive finite floats")
    actions = tuple(adapter.actions)
    if not actions or len(set(actions)) != len(actions):
        raise ValueError(f"{name}.actions={adapter.actions!r}: must list >= 1 distinct env actions")
    if len(tuple(adapter.action_names)) != len(actions):
        raise ValueError(f"{name}.action_names has {len(tuple(adapter.action_names))} names for "
                         f"{len(actions)} actions")
    if len(tuple(adapter.kinds)) != len(tuple(adapter.kind_weights)) or not tuple(adapter.kinds):
        raise ValueError(f"{name}: kinds {adapter.kinds!r} and kind_weights "
                         f"{adapter.kind_weights!r} must be of one length >= 1")
    if int(adapter.num_eois) < 1:
        raise ValueError(f"{name}.num_eois={adapter.num_eois!r}: must be >= 1")


_default = []


def default_adapter():
    """A fresh adapter of the distribution's home env (see the module docstring; the entry
    point is looked up once per process). One-line ValueError if none is installed."""
    if not _default:
        from importlib.metadata import entry_points

        found = list(entry_points(group=DEFAULT_GROUP))
        if len(found) != 1:
            raise ValueError(f"no default adapter ({len(found)} entry points in group "
                             f"{DEFAULT_GROUP!r}; reinstall the package: pip install -e .): build "
                             "the agent with its env, make_agent(config, env), or pass adapter=")
        _default.append(found[0].load())
    return _default[0]()
