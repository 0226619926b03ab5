"""experiments.analysis.stats: differences and ratios with their own CIs (paired and unpaired), goals
judged by their CI, the censored speed measure (time to a level, Kaplan-Meier) on hand-made curves."""
import math

import numpy as np
import pytest

from experiments.analysis import stats as S


# --------------------------------------------------------------------------- differences, ratios
def test_paired_difference_ci_uses_the_pairing():
    """Runs that share their streams: a large run-to-run spread common to both cancels in the pairs."""
    rng = np.random.Generator(np.random.PCG64(1))
    common = rng.normal(0, 10, 100)
    a = common + 1.0 + rng.normal(0, 0.5, 100)
    b = common + rng.normal(0, 0.5, 100)
    d, lo, hi = S.bootstrap_diff_ci(a, b, paired=True)
    assert d == pytest.approx(a.mean() - b.mean())
    assert 0 < lo < 1 < hi < 2 and hi - lo < 0.4  # the true difference 1, measured
    _, ulo, uhi = S.bootstrap_diff_ci(a, b)  # unpaired: the common spread stays in
    assert ulo < 0 < uhi and (uhi - ulo) > 10 * (hi - lo)


def test_unpaired_difference_ci_agrees_with_welch_and_is_reproducible():
    rng = np.random.Generator(np.random.PCG64(2))
    a, b = rng.normal(10, 3, 100), rng.normal(9, 5, 80)
    d, lo, hi = S.bootstrap_diff_ci(a, b)
    wd, wlo, whi = S.diff_ci(a, b)
    assert d == pytest.approx(wd)
    assert (hi - lo) == pytest.approx(whi - wlo, rel=0.1)
    assert S.bootstrap_diff_ci(a, b) == (d, lo, hi)  # a fixed bootstrap seed
    with pytest.raises(ValueError, match="as many runs"):
        S.bootstrap_diff_ci(a, b, paired=True)
    assert all(math.isnan(x) for x in S.bootstrap_diff_ci([1.0], [2.0, 3.0])[1:])


def test_ratio_ci_of_means():
    a = np.array([10.0, 12, 14, 16, 18] * 10)
    b = np.array([4.0, 5, 6, 5, 5] * 10)
    r, lo, hi = S.bootstrap_ratio_ci(a, b)
    assert r == pytest.approx(14 / 5) and lo < 14 / 5 < hi and hi - lo < 0.5
    assert math.isnan(S.bootstrap_ratio_ci(a, np.zeros(50))[0])
    # paired: the same run indices for both (perfectly proportional pairs give a point)
    r, lo, hi = S.bootstrap_ratio_ci(2 * b, b, paired=True)
    assert (r, lo, hi) == pytest.approx((2.0, 2.0, 2.0))


def test_bootstrap_groups_pair_some_samples_and_not_others():
    x = np.arange(50, dtype=float)
    # x paired with itself: x - x is 0 in every resample; against an independent copy it is not
    _, vals = S.bootstrap_values(lambda a, b: a.mean() - b.mean(), x, x, groups=[0, 0], draws=200)
    assert np.all(vals == 0)
    _, vals = S.bootstrap_values(lambda a, b: a.mean() - b.mean(), x, x, groups=[0, 1], draws=200)
    assert vals.std() > 1
    with pytest.raises(ValueError, match="as many runs"):
        S.bootstrap_values(np.mean, x, x[:10], paired=True)


def test_percentile_interval_keeps_infinities_and_drops_nans():
    vals = np.array([1.0] * 50 + [math.inf] * 50)
    lo, hi = S.percentile_interval(vals)
    assert lo == 1.0 and hi == math.inf
    assert S.percentile_interval(np.array([math.nan] * 60 + [1.0] * 40)) == (math.nan, math.nan) or \
        all(math.isnan(v) for v in S.percentile_interval(np.array([math.nan] * 60 + [1.0] * 40)))


# --------------------------------------------------------------------------- goals
@pytest.mark.parametrize("lo, hi, goal, at_least, verdict", [
    (9.4, 21.6, 10, True, "inconclusive"),   # estimate 13.4 above the goal, the CI's lower end below it
    (10.0, 21.5, 10, True, "met"),
    (2.0, 9.9, 10, True, "not met"),
    (0, 300, 2000, False, "met"),            # recovery <= 2,000 steps
    (0, 4730, 2000, False, "inconclusive"),
    (2500, math.inf, 2000, False, "not met"),
    (math.nan, 5.0, 1, True, "inconclusive"),
])
def test_goal_verdict(lo, hi, goal, at_least, verdict):
    assert S.goal_verdict(lo, hi, goal, at_least=at_least) == verdict


# --------------------------------------------------------------------------- Kaplan-Meier
def test_kaplan_meier_by_hand():
    # times 1, 2(censored), 3, 3, 5(censored), 6: S = 5/6, then 5/6 * 2/4, then 0
    t = [1, 2, 3, 3, 5, 6]
    e = [True, False, True, True, False, True]
    ts, s = S.kaplan_meier(t, e)
    assert list(ts) == [1, 3, 6]
    assert s == pytest.approx([5 / 6, 5 / 12, 0.0])
    assert S.km_median(t, e) == 3
    # no censoring: the empirical median (first time S <= 0.5)
    assert S.km_median([4, 1, 3, 2], [True] * 4) == 2
    # fewer than half known to reach: never
    assert S.km_median([5, 9, 9, 9], [True, False, False, False]) == math.inf
    assert math.isnan(S.km_median([], []))


def test_km_median_ci_keeps_censored_runs():
    t = np.array([1000.0 * (i + 1) for i in range(40)] + [150_000.0] * 40)
    e = np.array([True] * 40 + [False] * 40)
    m, lo, hi = S.km_median_ci(t, e, draws=400)
    assert m == 40_000  # the 40th of 80 runs: S falls to 0.5 exactly there
    assert lo < 40_000 and hi == math.inf  # in many resamples fewer than half reach it
    r = S.km_median_ratio(np.column_stack([t, e]), np.column_stack([t / 2, e]))
    assert r == pytest.approx(2.0)


# --------------------------------------------------------------------------- time to a level, hand-made curves
def _curve(runs, steps, rate_of_t, seed=0):
    """int8 rewards: +1 with probability rate_of_t(t) per step."""
    rng = np.random.Generator(np.random.PCG64(seed))
    return (rng.random((runs, steps)) < rate_of_t(np.arange(steps))[None, :]).astype(np.int8)


def test_time_to_level_of_a_step_curve_is_exact():
    # +1 every 100 steps from step 30,000 on: the trailing 30,000-step rate reaches 0.005 (150 rewards)
    # at step 45,000 (evaluated every 1,000 steps), the same for every run
    r = np.zeros((3, 60_000), np.int8)
    r[:, 30_000 + 99::100] = 1
    t, hit = S.time_to_level(r, 0.005, window=30_000)
    assert list(t) == [45_000.0] * 3 and hit.all()
    t, hit = S.time_to_level(r, 0.005, window=30_000, every=1)
    assert list(t) == [45_000.0] * 3  # evaluated every step: the 150th reward is step 44,999's
    r[1] = np.roll(r[1], -999)  # run 1 a little earlier: its 150th reward at step 44,000
    t, hit = S.time_to_level(r, 0.005, window=30_000, every=1)
    assert list(t) == [45_000.0, 44_001.0, 45_000.0]


def test_a_flat_curve_never_learns_fast():
    """A non-learner (flat, noisy) never reaches a level above its rate: every run censored, median never."""
    flat = np.zeros((5, 150_000), np.int8)
    flat[:, ::1000] = 1  # 0.001 per step, exactly
    t, hit = S.time_to_level(flat, 0.004, window=30_000)
    assert not hit.any() and np.all(t == 150_000) and S.km_median(t, hit) == math.inf
    # Brownian-like: +-1 captures, 0.0005 per step on average; noise lets a few runs pass, never most
    r = _curve(50, 150_000, lambda t: np.full(t.size, 0.02)) - _curve(50, 150_000, lambda t: np.full(t.size, 0.0195),
                                                                       seed=1)
    t, hit = S.time_to_level(r, 0.004, window=30_000)
    assert hit.sum() <= 5 and np.all(t[~hit] == 150_000)
    assert S.km_median(t, hit) == math.inf
    # a short window would let noise pass the level in most runs: the window is what keeps them out
    assert S.time_to_level(r, 0.004, window=5_000)[1].sum() > 25
    # and no floor: a learner reaching the level well inside the first window is timed there
    fast = _curve(20, 30_000, lambda t: np.full(t.size, 0.05), seed=2)
    t, hit = S.time_to_level(fast, 0.004, window=30_000)
    assert hit.all() and t.max() <= 4_000


def test_a_decliner_is_not_fast():
    """Early high, then falling: it reaches a common level only if its reward does; below it, never."""
    learner = _curve(40, 150_000, lambda t: 0.01 * (1 - np.exp(-t / 15_000)), seed=3)
    decliner = _curve(40, 150_000, lambda t: 0.003 * np.exp(-t / 50_000), seed=4)  # starts below the level
    level = 0.5 * learner[:, -15_000:].mean()
    tl, hl = S.time_to_level(learner, level, window=30_000)
    td, hd = S.time_to_level(decliner, level, window=30_000)
    assert hl.all() and not hd.any()
    assert S.km_median(td, hd) == math.inf > S.km_median(tl, hl)


def test_censored_runs_are_counted_and_move_the_median():
    reach = _curve(30, 100_000, lambda t: np.where(t > 20_000, 0.02, 0.0), seed=5)
    never = _curve(30, 100_000, lambda t: np.full(t.size, 0.001), seed=6)
    t, hit = S.time_to_level(np.vstack([reach, never]), 0.008, window=30_000)
    assert hit.sum() == 30 and (~hit).sum() == 30
    assert np.all(t[~hit] == 100_000)
    m_all = S.km_median(t, hit)
    m_reach = S.km_median(t[hit], hit[hit])
    assert m_all >= m_reach  # half the runs never reach it: the median is the last of those that do
    t3, hit3 = S.time_to_level(np.vstack([reach[:10], never]), 0.008, window=30_000)
    assert S.km_median(t3, hit3) == math.inf  # most never reach it: "never", not the reachers' median
