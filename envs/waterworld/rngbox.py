"""The boxed Generator of the per-step doors: it lives in ``horde.rngbox`` (the agents use
it too, and horde imports no env); this name keeps working for the env code and its users."""
from horde.rngbox import BoxedRng, RngBox, RngBoxType  # noqa: F401

__all__ = ["BoxedRng", "RngBox", "RngBoxType"]
