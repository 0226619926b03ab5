"""PLE's own counts under uniformly random thrusts, and the same measurement of this game.

The idea: a re-implementation is faithful to PLE's WaterWorld when, under the same
random play, it catches creeps and wins boards at the same rates. Both games are
measured by one protocol, described in docs/waterworld-rules.md ("Checked against
PLE"): independent runs, each a freshly dealt board (8 creeps) played for 10,000
steps of a uniformly random choice among the four thrusts, in fixed-step time
(dt = 1 / fps), continuing play (a board that is over is dealt anew). A run gives
three counts: GOOD creeps caught, BAD creeps caught, boards reset (wins, and boards
dealt without a GOOD creep). :data:`PLE_RANDOM_THRUSTS` holds PLE's mean and
standard error of each count over its runs; :func:`random_thrust_counts` makes the
same runs of this game; :func:`compare` puts the two side by side.

``python -m envs.waterworld.fidelity [--runs K]`` prints the comparison at both
recorded settings (256 × 256 at 30 fps, and the paper's 250 × 250 at 50 fps).
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from .core import play_random
from .params import GameParams
from .state import WaterWorldState

STEPS_PER_RUN = 10_000
"""Steps of one run of the protocol; every count is per run, i.e. per 10,000 steps."""

COUNTS = ("good", "bad", "resets")
"""The three counts of a run."""

PLE_COMMIT = "3dbe79dc0c35559bb441b9359948aabf9bb3d331"
"""The commit of PLE (ntasfi/PyGame-Learning-Environment) whose WaterWorld was measured."""

PLE_RANDOM_THRUSTS: dict[tuple[int, float], dict[str, object]] = {
    (256, 30.0): {"runs": 400, "good": (190.32, 0.76), "bad": (186.81, 0.78), "resets": (0.65, 0.04)},
    (250, 50.0): {"runs": 182, "good": (130.82, 0.93), "bad": (128.47, 0.95), "resets": (0.43, 0.05)},
}
"""(board width = height, fps) -> PLE's runs and, per count, (mean, standard error) per 10,000 steps.

Recorded with pygame 2.6.1 (SDL's dummy video driver) on PLE at :data:`PLE_COMMIT`:
``PLE(WaterWorld(width=W, height=W, num_creeps=8), fps=fps, force_fps=True,
frame_skip=1, num_steps=1, add_noop_action=False, rng=seed)`` for seeds 0..runs−1,
the thrust of each step drawn by a separate ``RandomState(10**6 + seed)``;
captures observed by wrapping ``pygame.sprite.spritecollide`` (behaviour
unchanged), a reset counted and ``reset_game()`` called whenever ``game_over()``
holds after a step. docs/waterworld-rules.md tells the whole procedure.
"""


def random_thrust_counts(params: GameParams, runs: int, seed: int = 0,
                         steps: int = STEPS_PER_RUN) -> dict[str, np.ndarray]:
    """This game under the protocol: per count, an int64[runs] array (run i uses ``default_rng([seed, i])``)."""
    if not isinstance(runs, (int, np.integer)) or runs < 2:
        raise ValueError(f"runs={runs!r}: need an int >= 2 (a standard error needs two runs)")
    if not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps={steps!r}: need an int >= 1")
    kp = params.kernel_params()
    out = {k: np.zeros(runs, dtype=np.int64) for k in COUNTS}
    for i in range(runs):
        rng = np.random.default_rng([seed, i])
        state = WaterWorldState.dealt(params, rng)
        g, b, r, _ = play_random(kp, state.player, state.creeps, int(steps), rng, params.num_actions)
        out["good"][i], out["bad"][i], out["resets"][i] = g, b, r
    return out


def mean_se(x: np.ndarray) -> tuple[float, float]:
    """(mean, standard error of the mean) of the runs' counts."""
    x = np.asarray(x, dtype=float)
    return float(x.mean()), float(x.std(ddof=1) / np.sqrt(len(x)))


def z_scores(reference: dict, counts: dict[str, np.ndarray]) -> dict[str, float]:
    """Per count, (this game's mean − PLE's mean) / combined standard error (both samples' s.e. in quadrature)."""
    out = {}
    for key in COUNTS:
        p_mean, p_se = reference[key]
        o_mean, o_se = mean_se(counts[key])
        out[key] = (o_mean - p_mean) / float(np.hypot(p_se, o_se))
    return out


def reference_for(width: int, fps: float) -> dict[str, object]:
    """PLE's recorded counts at a board of ``width`` × ``width`` and ``fps``; ValueError naming the known ones."""
    try:
        return PLE_RANDOM_THRUSTS[(int(width), float(fps))]
    except KeyError:
        known = ", ".join(f"{w} x {w} at {f:g} fps" for w, f in PLE_RANDOM_THRUSTS)
        raise ValueError(f"no PLE reference for {width} x {width} at {fps:g} fps; recorded: {known}") from None


def compare(width: int, fps: float, runs: int, seed: int = 0) -> list[dict[str, object]]:
    """Per count, PLE's (mean, se) against this game's over ``runs`` runs at the same setting, and z."""
    ple = reference_for(width, fps)
    ours = random_thrust_counts(GameParams(width=int(width), height=int(width), num_creeps=8, fps=float(fps)),
                                runs, seed)
    z = z_scores(ple, ours)
    return [{"count": key, "ple": ple[key], "ple_runs": ple["runs"], "ours": mean_se(ours[key]),
             "runs": runs, "z": z[key]} for key in COUNTS]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m envs.waterworld.fidelity",
                                 description="PLE's counts under uniformly random thrusts against this game's.")
    ap.add_argument("--runs", type=int, default=400, help="runs of this game per setting (default 400)")
    ap.add_argument("--seed", type=int, default=0, help="seed of this game's runs (default 0)")
    args = ap.parse_args(argv)
    if args.runs < 2:
        print(f"--runs {args.runs}: need at least 2", file=sys.stderr)
        return 2
    print("| setting | count | PLE, mean ± s.e. (runs) | this game, mean ± s.e. (runs) | z |")
    print("| --- | --- | ---: | ---: | ---: |")
    for width, fps in PLE_RANDOM_THRUSTS:
        for row in compare(width, fps, args.runs, args.seed):
            (pm, ps), (om, os_) = row["ple"], row["ours"]
            print(f"| {width} × {width}, {fps:g} fps | {row['count']} | {pm:.2f} ± {ps:.2f} ({row['ple_runs']}) "
                  f"| {om:.2f} ± {os_:.2f} ({row['runs']}) | {row['z']:+.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
