"""``horde reproduce``: both experiments of the paper, their figures and the claims report.

One command, one Ray instance for both experiments, results in
``OUT/single-res`` and ``OUT/multi-res``, figures in ``OUT/<experiment>/figures``,
the report in ``OUT/report.md`` and ``OUT/report.json``.  Resumable like
``horde run``: re-running skips the runs on disk.  ``--quick`` keeps the
paper's agents and run length (150,000 steps: the claims are about that
horizon) and scales down only the number of runs, so that the whole thing
finishes in a few minutes on a 2-core machine (a minute or two more when the numba
cache is cold and the kernels compile first); its confidence intervals are
correspondingly wider.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from experiments.jobs import batch
from experiments.jobs.batch import add_config_arguments
from experiments.config import build_config

EXPERIMENTS = ("single-res", "multi-res")
# --quick: runs per agent (steps and agents unchanged).
QUICK_RUNS = {"single-res": 20, "multi-res": 40}


def reproduce(out: str | Path, quick: bool = False, workers: int | None = None, address: str | None = None,
              seed: int | None = None, set_items: list[str] | None = None, config: str | None = None,
              checkpoint: bool = False, progress: bool = True, file=None) -> int:
    """Run both experiments into OUT, plot them, write the report; return the exit code."""
    from experiments import store
    from experiments.analysis import report
    from experiments.views import plots

    file = file or sys.stdout
    out = store.check_out_dir(out)
    cfgs = []
    for name in EXPERIMENTS:  # validate everything before any Ray work
        cfg = build_config(name, config, {"seed": seed}, set_items)
        if quick:
            cfg = replace(cfg, runs=QUICK_RUNS[name])
        cfgs.append(cfg)
    ray, started = batch.init_ray(workers, address)
    rc = 0
    try:
        for cfg in cfgs:
            outcome = batch.run_experiment(cfg, out / cfg.name, workers=workers, address=address,
                                           checkpoint=checkpoint, progress=progress)
            rc = max(rc, batch.report_outcome(outcome, cfg, file=file))
    finally:
        if started:
            ray.shutdown()
    for p in plots.plot_all([out / c.name for c in cfgs]):
        print(f"figure: {p}", file=file)
    rep = report.build_report([out / c.name for c in cfgs])
    (out / "report.md").write_text(report.to_markdown(rep) + "\n")
    (out / "report.json").write_text(report.to_json(rep) + "\n")
    print(f"report: {out / 'report.md'}, {out / 'report.json'}", file=file)
    for c in rep["claims"]:
        print(f"claim {c['claim']}: {c['verdict']} ({c['size']})", file=file)
    return rc


def cmd_reproduce(args: argparse.Namespace) -> int:
    out = args.out or ("results/quick" if args.quick else "results/reproduce")
    return reproduce(out, quick=args.quick, workers=args.workers, address=args.address, seed=args.seed,
                     set_items=args.set_items, config=args.config, checkpoint=args.checkpoint,
                     progress=not args.no_progress)


def register(subparsers) -> None:
    quick = ", ".join(f"{k}: {v} runs" for k, v in QUICK_RUNS.items())
    p = subparsers.add_parser(
        "reproduce", help="run both experiments, plot them, report the claims",
        description="Reproduce the paper: experiment 1 (single-res: brownian, N10..N90) and\n"
                    "experiment 2 (multi-res: N3, N7, N23, N3+N7+N23), 100 runs x 150,000 steps each,\n"
                    "then the figures (OUT/<experiment>/figures) and the claims report\n"
                    "(OUT/report.md, OUT/report.json).",
        epilog=f"--quick keeps every agent and the 150,000 steps per run and runs fewer runs\n"
               f"per agent ({quick}): a few minutes on 2 cores, a minute or two more on a\n"
               f"cold numba cache (the first run compiles the kernels); wider confidence\n"
               f"intervals, so more claims may be inconclusive.\n"
               f"Resumable: re-running skips runs already on disk. --set/--config apply to both\n"
               f"experiments (keys as in `horde run --help`).",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help=f"fewer runs per agent ({quick}); a few minutes on 2 cores")
    p.add_argument("--out", metavar="DIR",
                   help="output root (default results/reproduce, or results/quick with --quick)")
    p.add_argument("--seed", type=int, metavar="S", help="experiment seed of both experiments (default 0)")
    add_config_arguments(p)
    p.set_defaults(func=cmd_reproduce)
