"""The potential table of thesis 4.3.1, the grid MRF and P_Y / H(Y)."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.cooccurrence.model import THESIS_TABLE, ContextModel
from bt_clutter.cooccurrence.mrf import grid_mrf
from bt_clutter.cooccurrence.target import entropy, target_distribution


def model() -> ContextModel:
    return ContextModel.build(["A", "B", "C"], groups=[["A", "B"]],
                              levels={"high": 4.0, "medium": 1.0, "low": 0.25})


def test_levels_follow_the_thesis_table() -> None:
    m = model()
    level = {"high": 4.0, "medium": 1.0, "low": 0.25}
    for band, row in THESIS_TABLE.items():
        t = m.pair_table(band)
        assert t[1, 1] == level[row["same"]]
        assert t[1, 2] == level[row["correlated"]]
        assert t[1, 3] == level[row["uncorrelated"]]
        assert np.array_equal(t, t.T)
        assert t[0, 0] == m.free_free and t[0, 2] == m.free_object


def test_bands_by_distance() -> None:
    m = model()
    assert [m.band(d) for d in (1.0, 1.5, 2.0, 3.0, 3.2)] == ["near", "near", "medium",
                                                              "medium", "far"]


def test_grid_mrf_pairs_and_factors() -> None:
    mrf = grid_mrf(model(), 4, 5)
    assert len(mrf.pairs) == 190 and mrf.factors.shape == (190, 4, 4)
    e = int(np.flatnonzero((mrf.pairs[:, 0] == 0) & (mrf.pairs[:, 1] == 19))[0])
    assert mrf.distances[e] == pytest.approx(np.hypot(3, 4))
    assert np.array_equal(mrf.factors[e], model().pair_table("far"))
    d = mrf.dense
    assert np.array_equal(d[19, 0], d[0, 19].T) and np.all(d[3, 3] == 1.0)


def test_model_validation() -> None:
    with pytest.raises(ValueError, match="positive"):
        ContextModel.build(["A"], levels={"high": 1.0, "medium": 0.0, "low": 0.5})
    with pytest.raises(ValueError, match="two groups"):
        ContextModel(("A", "B"), groups=((0,), (0, 1)))


def test_p_y_lives_on_unseen_cells() -> None:
    marg = np.array([[0.1, 0.9, 0.0], [0.5, 0.2, 0.3], [0.5, 0.5, 0.0], [1.0, 0.0, 0.0]])
    unseen = np.array([True, True, False, True])
    p = target_distribution(marg, 1, unseen)
    assert p.tolist() == pytest.approx([0.9 / 1.1, 0.2 / 1.1, 0.0, 0.0])
    assert entropy(p) == pytest.approx(-(p[:2] * np.log(p[:2])).sum())
    # no unseen cell can hold c*: uniform over the unseen cells
    assert target_distribution(marg, 2, np.array([True, False, True, True])).tolist() == \
        pytest.approx([1 / 3, 0, 1 / 3, 1 / 3])
    assert entropy(target_distribution(marg, 1, np.zeros(4, bool))) == 0.0
