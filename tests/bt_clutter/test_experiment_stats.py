"""Experiment statistics: summaries, paired t-tests (against scipy), Markdown tables."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest
from scipy import stats as sps

from bt_clutter.experiments import stats


def test_mean_std_uses_sample_std_and_skips_missing() -> None:
    mean, std = stats.mean_std([1, 2, 3, None, math.nan, "x"])
    assert mean == 2.0 and std == pytest.approx(1.0)
    assert stats.mean_std([4]) == (4.0, 0.0)
    assert all(math.isnan(v) for v in stats.mean_std([]))


def test_group_summary_groups_in_first_seen_order() -> None:
    rows = [{"d": 2, "a": "x", "v": 1.0}, {"d": 1, "a": "x", "v": 5.0},
            {"d": 2, "a": "x", "v": 3.0}]
    out = stats.group_summary(rows, ["d", "a"], ["v"])
    assert [(g["d"], g["n"], g["v_mean"]) for g in out] == [(2, 2, 2.0), (1, 1, 5.0)]
    assert out[0]["v_std"] == pytest.approx(math.sqrt(2.0))


def test_paired_ttest_matches_scipy() -> None:
    a, b = [12, 9, 14, 10, 11], [2, 1, 3, 1, 2]
    t = stats.paired_ttest(a, b)
    ref = sps.ttest_rel(a, b)
    assert t.statistic == pytest.approx(float(ref.statistic))
    assert t.pvalue == pytest.approx(float(ref.pvalue))
    assert t.n == 5 and t.mean_diff == pytest.approx(-9.4)


@pytest.mark.parametrize("a,b", [([1, 2, 3], [1, 2, 3]), ([1, 2, 3], [2, 3, 4]), ([1], [2])])
def test_undefined_ttest_is_none_and_prints_na(a: list, b: list) -> None:
    t = stats.paired_ttest(a, b)
    assert t.statistic is None and t.pvalue is None and not t.defined
    assert t.as_row()["p"] == "n/a" and stats.fmt_p(t.pvalue) == "n/a"


def test_paired_tests_pair_rows_by_key() -> None:
    rows = [{"g": 1, "ap": "A", "k": k, "m": v} for k, v in [(0, 5), (1, 7), (2, 4)]]
    rows += [{"g": 1, "ap": "B", "k": k, "m": v} for k, v in [(2, 1), (0, 3), (1, 3)]]
    (res,) = stats.paired_tests(rows, group="g", approach="ap", pair="k", a="A", b="B",
                                metrics=["m"])
    ref = sps.ttest_rel([5, 7, 4], [3, 3, 1])
    assert res["t"] == pytest.approx(float(ref.statistic))
    assert res["p"] == pytest.approx(float(ref.pvalue))
    assert res["mean_A"] == pytest.approx(16 / 3) and res["n"] == 3


def test_formatting() -> None:
    assert stats.fmt_mean_std(1.8, 0.4472) == "1.80 ± 0.45"
    assert stats.fmt_mean_std(math.nan, 0.0) == "n/a"
    assert stats.fmt_p(0.0004) == "<0.001" and stats.fmt_p(0.04321) == "0.0432"
    assert stats.fmt_number(3) == "3" and stats.fmt_number(None) == "n/a"


def test_markdown_table_escapes_and_aligns() -> None:
    text = stats.markdown_table(["a", "b|c"], [["x", 1.5], ["y", math.nan]], ["l", "r"])
    assert text.splitlines() == ["| a | b\\|c |", "|:---|---:|", "| x | 1.50 |", "| y | n/a |"]
    with pytest.raises(ValueError):
        stats.markdown_table(["a"], [[1, 2]])


def test_write_csv_uses_first_seen_columns(tmp_path: Path) -> None:
    path = stats.write_csv(tmp_path / "sub" / "r.csv", [{"a": 1}, {"b": 2, "a": 3}])
    with path.open() as f:
        assert list(csv.reader(f)) == [["a", "b"], ["1", ""], ["3", "2"]]
