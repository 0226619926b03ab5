"""Views: what draws.

:mod:`~experiments.views.plots` (the paper's figures), :mod:`~experiments.views.animate`,
:mod:`~experiments.views.play` (watch an agent), :mod:`~experiments.views.inspection`
(per-learner value and policy maps, the arbiter's field: ``horde inspect``).
"""
