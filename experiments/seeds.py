"""Seeds of runs: run i of agent A under experiment seed S gets ``run_seed(S, A, i)``.

The one idea: the seed is a pure function of (S, A, i) through
``numpy.random.SeedSequence`` — never of the worker that runs it, the order in
which runs finish, or whether the run was resumed — so a results directory is
the same file for file however it was produced.  The agent name enters as its
CRC-32 (``zlib.crc32``, stable across processes, unlike ``hash()``), the run
index as the spawn key, so runs and agents get independent, non-overlapping
streams.  The integer returned is what ``experiments.jobs.run.run(..., seed)`` takes
(docs/contracts.md, "Seeds across doors").
"""
from __future__ import annotations

import zlib

import numpy as np


def agent_key(agent: str) -> int:
    """Stable 32-bit key of an agent name (CRC-32 of its UTF-8 bytes)."""
    return zlib.crc32(agent.encode("utf-8"))


def run_seed(experiment_seed: int, agent: str, run: int) -> int:
    """Integer seed (0 <= s < 2**63) of run ``run`` of ``agent`` under ``experiment_seed``."""
    if experiment_seed < 0 or run < 0:
        raise ValueError(f"seed and run index must be >= 0, got seed={experiment_seed}, run={run}")
    ss = np.random.SeedSequence(entropy=[int(experiment_seed), agent_key(agent)], spawn_key=(int(run),))
    # 63 bits: fits an int64 anywhere it is stored, and any JSON reader.
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))
