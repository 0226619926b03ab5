"""The neoRL method: NRES place-cell maps, OVF learners, the arbiter, agents, checkpoints.

Knows no game and no Ray: agents see observations and positions, nothing else.
"""
try:
    from importlib.metadata import PackageNotFoundError, version as _version

    __version__ = _version("neorl-horde")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
