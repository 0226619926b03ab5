"""Place-cell maps and learner names (horde.nres)."""
import math

import numpy as np
import pytest

from horde.nres import MapSet, PlaceCellMap, cell_of, parse_resolutions


def test_cell_formula_matches_definition():
    rng = np.random.default_rng(0)
    ex, ey = 226.0, 200.0
    for n in (1, 3, 7, 23, 90):
        pcm = PlaceCellMap(n, (ex, ey))
        for x, y in rng.uniform(-20, 250, size=(200, 2)):
            col = min(max(math.floor(x / ex * n), 0), n - 1)
            row = min(max(math.floor(y / ey * n), 0), n - 1)
            assert pcm.cell(x, y) == row * n + col == cell_of(x, y, n, ex, ey)


def test_edges_clipped():
    pcm = PlaceCellMap(7, (226.0, 226.0))
    assert pcm.cell(0.0, 0.0) == 0
    assert pcm.cell(226.0, 226.0) == 48  # the far edge belongs to the last cell
    assert pcm.cell(-5.0, 300.0) == 6 * 7 + 0
    assert pcm.cell(226.0, 0.0) == 6  # x is the column, row-major


def test_names_both_ways():
    ms = MapSet((3, 7, 23), (226.0, 226.0))
    assert ms.num_learners == 587
    assert ms.name == "N3+N7+N23"
    labels = ms.learner_labels()
    for i in range(ms.num_learners):
        assert ms.learner_index(labels[i]) == i
        assert ms.learner_index(f"learner_{i}") == i
        assert ms.learner_label(i) == labels[i]
        assert ms.learner_name(labels[i]) == f"learner_{i}"
    assert ms.learner_index("N7[0,0]") == 9
    assert ms.learner_index("N7[1,2]") == 9 + 7 + 2
    assert ms.learner_index("N23[22,22]") == 586
    assert ms.locate("N7[1,2]") == (1, 9)


@pytest.mark.parametrize("bad", ["learner_587", "N7[7,0]", "N5[0,0]", "bogus", -1, 587, True, None])
def test_unknown_learner_lists_range(bad):
    ms = MapSet((3, 7, 23))
    with pytest.raises(ValueError, match="learner_0 .. learner_586"):
        ms.learner_index(bad)


def test_parse_resolutions():
    assert parse_resolutions("N3+N7+N23") == (3, 7, 23)
    assert parse_resolutions("N90") == (90,)
    for bad, msg in [("N0", "bad map"), ("N3+N3", "twice"), ("N3+", "empty"), ("x", "bad map"),
                     ("", "bad"), ("N-3", "bad map")]:
        with pytest.raises(ValueError, match=msg):
            parse_resolutions(bad)
    with pytest.raises(ValueError):
        MapSet((3, 3))
    with pytest.raises(ValueError):
        PlaceCellMap(0)


def test_unknown_learner_error_repeats_the_name_as_given():
    ms = MapSet((3, 7), extent=(226.0, 226.0))
    with pytest.raises(ValueError, match=r"learner_9999.*learner_0 \.\. learner_57"):
        ms.learner_index("learner_9999")
