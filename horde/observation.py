"""The neutral observation: what the horde acts on and learns from, on any navigation task.

A navigation task gives a body in a bounded square and some elements of interest (EoIs);
this module fixes the arrays that carry them, so that an env brings itself to the horde by
filling them (an *adapter*, :mod:`horde.adapter`) and nothing in horde knows the env:

``body: float64[5]``      ``x, y`` the body's position in the square ``[0, ex] x [0, ey]``
                          (the maps clip positions outside it to their edge cells);
                          ``vx, vy`` its velocity (0 where the env has none); ``heading`` its
                          direction, an angle in radians from +x towards +y (0 where none).
``eois: float64[C, 3]``   per EoI at decision time: ``x, y`` (the body's frame) and ``kind``
                          (0 .. kinds - 1, as a float): the agent weighs an EoI by its
                          priority ``w[kind]`` (static, oracle or learned, horde.arbiter).
``body_t: float64[5]``    the body after the step, before any reset of the env: the s' of
                          the transition the learners learn from.
``eois_t: float64[C, 3]`` per EoI after the step as the streams of object-vector maps see
                          it: ``x, y`` and ``ended`` (1.0: its stream ended this step, e.g.
                          a creep caught where it was caught, or the goal reached).

Buffers are filled in place (no allocation per step; :meth:`Observation.resize` when an env's
count of EoIs changes). NaN in ``body_t`` or ``eois_t``: the env did not say (e.g. no velocity
after the step); a consumer that needs it refuses it. Only the first four body floats are
read by maps without a heading suffix, so an env's own state array (WaterWorld's player
``x, y, vx, vy``) can serve as the body of its compiled loop.
"""
from __future__ import annotations

import numpy as np

BODY_X, BODY_Y, BODY_VX, BODY_VY, BODY_HEADING = range(5)
BODY_SIZE = 5
EOI_X, EOI_Y, EOI_KIND = range(3)
EOI_ENDED = 2
"""Column 2 of ``eois_t``: whether the EoI's stream ended this step."""


class Observation:
    """The four buffers of one body's neutral observation (see the module docstring).

    ``transition``: whether the last step was a body transition (False: nothing is learnt,
    e.g. a board dealt without anything to reach, where the body does not move).
    ``needs_eois_t``: set by the consumer when it reads ``eois_t`` (object-vector maps): an
    adapter that cannot fill it then raises instead of leaving NaN.
    """

    __slots__ = ("body", "eois", "body_t", "eois_t", "transition", "needs_eois_t")

    def __init__(self, num_eois: int):
        c = int(num_eois)
        if c < 0:
            raise ValueError(f"num_eois must be >= 0, got {num_eois!r}")
        self.body = np.zeros(BODY_SIZE, dtype=np.float64)
        self.eois = np.zeros((c, 3), dtype=np.float64)
        self.body_t = np.zeros(BODY_SIZE, dtype=np.float64)
        self.eois_t = np.zeros((c, 3), dtype=np.float64)
        self.transition = True
        self.needs_eois_t = False

    def resize(self, num_eois: int) -> None:
        """New zeroed EoI buffers for ``num_eois`` EoIs (the body's are kept)."""
        c = int(num_eois)
        if c < 0:
            raise ValueError(f"num_eois must be >= 0, got {num_eois!r}")
        self.eois = np.zeros((c, 3), dtype=np.float64)
        self.eois_t = np.zeros((c, 3), dtype=np.float64)

    @property
    def num_eois(self) -> int:
        return int(self.eois.shape[0])

    def __repr__(self):
        return (f"Observation(body={self.body.tolist()}, eois={self.eois.tolist()}, "
                f"body_t={self.body_t.tolist()}, transition={self.transition})")
