"""Compile the project's larger numba kernels into their on-disk caches (run by conftest.py).

On a fresh clone numba compiles every kernel once, minutes of CPU in all, and the test run
pays it on one core. conftest.py starts this script in a separate process at the start of
the session, so that the kernels the later test files need are compiled on the second core
while the first tests run. It changes nothing a test checks: numba's cache holds the same
machine code whichever process compiled it, and a kernel already cached loads in
milliseconds. Order: roughly the order in which the test files first need them.
"""
from __future__ import annotations


def main() -> None:
    from envs.waterworld.params import GameParams
    from experiments.baseline_config import MonoParams
    from experiments.jobs import mono_run, oracle_run
    from experiments.jobs.unlearning import diagnose
    from horde.agents import AgentConfig

    from experiments.jobs.run import run

    gp = GameParams()
    run(gp, AgentConfig("N3+N7v3+O5"), 200, 0)  # the fast loop: tests/envs compares with it
    oracle_run.run(gp, None, 200, 0)  # tests/envs/test_oracle.py
    mono_run.run(gp, "mono-N3", MonoParams(), 200, 0)  # tests/experiments/test_baselines.py
    diagnose(gp, AgentConfig("N3+N7v3"), 2000, 0, block=1000)  # tests/experiments/test_blocks.py
    from envs.horde_env import WaterWorldHordeEnv
    from experiments.jobs.pettingzoo_policy import HordePolicy, play

    env = WaterWorldHordeEnv(resolutions=(3, 7), max_cycles=50)
    play(env, HordePolicy(env, "N3+N7", seed=0), 20, seed=0)


if __name__ == "__main__":
    main()
