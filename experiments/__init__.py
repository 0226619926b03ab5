"""The experiments around the horde: one CLI (``horde``, :mod:`experiments.cli`), by concern.

- ``experiments`` itself: what every concern shares — the configuration of
  experiments and runs (:mod:`experiments.config`, the deep-RL settings in
  :mod:`experiments.baseline_config`), the results store (:mod:`experiments.store`),
  the seeds rule (:mod:`experiments.seeds`) and the start-up check for shadowed
  packages (:mod:`experiments.shadowing`);
- :mod:`experiments.jobs`: what runs learning — the fast loop, the monolithic and the
  SB3 baselines, Ray batch dispatch, the experiments, sweeps, ablation, moving rewards,
  benchmarks, and the horde through PettingZoo's dicts;
- :mod:`experiments.analysis`: what reads results — statistics, the report of the
  paper's claims, the baselines' report;
- :mod:`experiments.views`: figures, animations, watching an agent play, and the
  per-learner inspection tools.
"""
