"""The monolithic baseline's kernels against plain Python: joint state, Q-learning update, action."""
import math

import numpy as np
import pytest

from horde import mono
from horde.nres import PlaceCellMap


def _eois(rng, c):
    """c weighed EoI rows (x, y, w), w = ±1 (on WaterWorld: a GOOD or a BAD creep)."""
    rows = np.zeros((c, 3))
    rows[:, :2] = rng.uniform(-5, 240, size=(c, 2))
    rows[:, 2] = rng.choice([-1.0, 1.0], size=c)
    return rows


def _plain_state(x, y, rows, n, extent=(226.0, 226.0)):
    m = PlaceCellMap(n, extent)
    body = m.cell(x, y)
    out = []
    for attractive in (True, False):
        idx = [i for i in range(len(rows)) if (rows[i, 2] > 0) == attractive]
        if not idx:
            out.append(body)
            continue
        dist = [math.hypot(rows[i, 0] - x, rows[i, 1] - y) for i in idx]
        j = idx[int(np.argmin(dist))]  # first minimum: ties to the lower index
        out.append(m.cell(rows[j, 0], rows[j, 1]))
    k = n * n
    return (body * k + out[0]) * k + out[1]


@pytest.mark.parametrize("n", [1, 3, 7])
def test_joint_state_matches_plain_python(n):
    rng = np.random.default_rng(n)
    for _ in range(300):
        x, y = rng.uniform(-3, 230, size=2)
        rows = _eois(rng, int(rng.integers(1, 9)))
        s = mono.joint_state(x, y, rows, n, 226.0, 226.0)
        assert s == _plain_state(x, y, rows, n) and 0 <= s < n ** 6


def test_nearest_ties_go_to_the_lower_index_and_a_missing_sign_is_the_body_cell():
    rows = np.array([[100.0, 50.0, 1.0], [50.0, 100.0, 1.0], [200.0, 200.0, 1.0]])
    # EoIs 0 and 1 are at the same distance from (50, 50): EoI 0 wins
    assert mono.nearest(50.0, 50.0, rows, True) == 0
    assert mono.nearest(50.0, 50.0, rows, False) == -1
    n, k = 7, 49
    body = PlaceCellMap(7, (226.0, 226.0)).cell(50.0, 50.0)
    good = PlaceCellMap(7, (226.0, 226.0)).cell(100.0, 50.0)
    assert mono.joint_state(50.0, 50.0, rows, n, 226.0, 226.0) == (body * k + good) * k + body


def test_update_matches_a_plain_loop_bit_for_bit():
    rng = np.random.default_rng(3)
    s_count = 3 ** 6
    q = rng.normal(size=(s_count, 4)).astype(np.float32)
    ref = q.copy()
    alpha, gamma = np.float32(0.3), np.float32(0.9)
    for _ in range(5000):
        s, s2 = (int(v) for v in rng.integers(s_count, size=2))
        a = int(rng.integers(4))
        r = np.float32(rng.choice([-1.0, 0.0, 0.0, 1.0, 6.0]))
        mono.q_learning_update(q, s, a, r, s2, alpha, gamma)
        # plain scalar rule in float32
        q_t = max(ref[s2, 0], ref[s2, 1], ref[s2, 2], ref[s2, 3])
        y = np.float32(r + np.float32(gamma * q_t))
        ref[s, a] = np.float32(ref[s, a] + np.float32(alpha * np.float32(y - ref[s, a])))
    assert q.tobytes() == ref.tobytes()


def test_action_is_greedy_with_random_ties():
    q = np.zeros((2, 4), dtype=np.float32)
    q[0] = [0.0, 2.0, 2.0, -1.0]
    q[1] = [0.0, 0.0, 5.0, 0.0]
    buf = np.zeros(4)
    rng = np.random.default_rng(0)
    picks = {mono.mono_action(q, 0, 0.0, rng, buf) for _ in range(200)}
    assert picks == {1, 2}
    assert {mono.mono_action(q, 1, 0.0, rng, buf) for _ in range(50)} == {2}
    assert len({mono.mono_action(q, 1, 1.0, rng, buf) for _ in range(200)}) == 4  # ε = 1: uniform


@pytest.mark.parametrize("n", [0, 21, 2.5, True, "7"])
def test_bad_resolution_is_refused(n):
    with pytest.raises(ValueError, match=r"mono resolution N must be an integer in \[1, 20\]"):
        mono.allocate_table(n)


def test_table_shape():
    q = mono.allocate_table(4)
    assert q.shape == (4 ** 6, 4) and q.dtype == np.float32 and not q.any()
