"""Jobs: what runs learning.

:mod:`~experiments.jobs.run` (the fast loop of a neoRL run), :mod:`~experiments.jobs.mono_run`
(the monolithic tabular learner), :mod:`~experiments.jobs.sb3` (Stable-Baselines3 DQN / PPO,
optional extra), :mod:`~experiments.jobs.batch` (runs spread over Ray workers, resumable),
:mod:`~experiments.jobs.reproduce` (``horde run``), :mod:`~experiments.jobs.sweep`,
:mod:`~experiments.jobs.ablate`, :mod:`~experiments.jobs.moving_rewards`,
:mod:`~experiments.jobs.bench`, and the horde through PettingZoo's dicts
(:mod:`~experiments.jobs.pettingzoo_policy`, :mod:`~experiments.jobs.pettingzoo_demo`).
"""
