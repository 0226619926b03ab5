"""The `horde` command line: one entry point, one sub-command per job.

Each sub-command lives in its own module, which exposes ``register(subparsers)``
(adding its parser and setting ``func``); this file only lists the modules, so
that adding a command never means editing another command's code.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

# Modules that provide sub-commands, in the order `horde --help` lists them.
COMMAND_MODULES = [
    "experiments.jobs.batch",
    "experiments.jobs.reproduce",
    "experiments.views.plots",
    "experiments.analysis.report",
    "experiments.analysis.compare",
    "experiments.jobs.bench",
    "experiments.views.play",
    "experiments.views.inspection",
    "experiments.views.animate",
    "experiments.jobs.pettingzoo_demo",
    "experiments.jobs.sweep",
    "experiments.jobs.ablate",
    "experiments.jobs.unlearning",
    "experiments.analysis.baseline_report",
    "experiments.analysis.blocks",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="horde",
        description=(
            "neoRL agents on WaterWorld: run the paper's experiments (locally or on a Ray "
            "cluster), plot and report them, inspect learners, benchmark the kernels."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from experiments.shadowing import shadowed

    problems = shadowed()  # before any command imports a package of the wrong folder
    if problems:
        for p in problems:
            print(f"horde: error: {p}", file=sys.stderr)
        return 2
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        rc = args.func(args)
    except KeyboardInterrupt as exc:  # a batch job says what it kept (experiments.jobs.batch.dispatch)
        print(f"horde {args.command}: {exc}" if str(exc) else "interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (`horde report DIR | head`): stop quietly
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except OSError:
            pass
        return 0
    except ValueError as exc:  # bad input: one clear line, no traceback
        print(f"horde {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the filesystem refused (a path the checks could not foresee): one line
        if exc.filename is None:
            raise
        where = exc.filename if exc.filename2 is None else f"{exc.filename} -> {exc.filename2}"
        print(f"horde {args.command}: error: {where}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
