"""Analysis: what reads results from disk.

:mod:`~experiments.analysis.stats` (confidence intervals, bootstrap),
:mod:`~experiments.analysis.report` (``horde report``: every claim of the paper checked),
:mod:`~experiments.analysis.baseline_report` (``horde baselines-report``).
"""
