"""Statistics shared by the experiments: mean ± std tables, paired t-tests, Markdown.

The thesis reports per-condition means over trials (Table 2.1) and compares two
approaches run on the same scenes with a paired t-test (section 2.6). These
helpers work on plain lists of row dicts, one row per run, so any experiment
(sorting, exploration, ...) can reuse them:

* :func:`mean_std` -- mean and sample std (``ddof=1``; 0 for a single value),
  NaN-free: ``None``/NaN values are skipped.
* :func:`group_summary` -- rows grouped by some keys -> one dict per group with
  ``n``, ``<metric>_mean`` and ``<metric>_std`` for each metric.
* :func:`paired_ttest` -- :func:`scipy.stats.ttest_rel` on paired samples, as a
  :class:`TTest`; when it is undefined (fewer than 2 pairs, or the differences
  have zero variance) ``statistic``/``pvalue`` are ``None`` and print as "n/a".
* :func:`paired_tests` -- one :class:`TTest` per group and metric, pairing rows
  of two approaches by a key (e.g. the trial/scene).
* :func:`fmt_mean_std`, :func:`fmt_p`, :func:`fmt_number` -- text for tables.
* :func:`markdown_table` -- GitHub Markdown table from headers and rows.
* :func:`write_csv` -- rows of dicts to CSV (columns in first-seen order).
* :func:`write_report` -- a sweep's rows to CSV and its tables to Markdown, noting
  jobs that are missing or failed.

    >>> rows = [{"a": "x", "v": 1}, {"a": "x", "v": 3}, {"a": "y", "v": 2}]
    >>> [(g["a"], g["v_mean"], g["n"]) for g in group_summary(rows, ["a"], ["v"])]
    [('x', 2.0, 2), ('y', 2.0, 1)]
    >>> fmt_mean_std(2.0, 1.41421)
    '2.00 ± 1.41'
    >>> print(markdown_table(["k", "v"], [["a", 1]]))
    | k | v |
    |---|---|
    | a | 1 |
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from bt_clutter.experiments.results import Results

import numpy as np

NA = "n/a"


def _values(values: Iterable[Any]) -> np.ndarray:
    out = []
    for v in values:
        if v is None or isinstance(v, str):
            continue
        f = float(v)
        if math.isfinite(f):
            out.append(f)
    return np.asarray(out, dtype=float)


def mean_std(values: Iterable[Any]) -> tuple[float, float]:
    """Mean and sample standard deviation of the finite values (NaN, NaN if none)."""
    v = _values(values)
    if v.size == 0:
        return math.nan, math.nan
    return float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0


def group_summary(rows: Sequence[dict[str, Any]], keys: Sequence[str],
                  metrics: Sequence[str]) -> list[dict[str, Any]]:
    """One dict per distinct value of ``keys`` (in first-seen order) with the group's
    key values, ``n`` (rows in the group) and ``<m>_mean``, ``<m>_std`` per metric."""
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(k) for k in keys), []).append(r)
    out = []
    for key, members in groups.items():
        g: dict[str, Any] = dict(zip(keys, key, strict=True))
        g["n"] = len(members)
        for m in metrics:
            g[f"{m}_mean"], g[f"{m}_std"] = mean_std(r.get(m) for r in members)
        out.append(g)
    return out


@dataclass(frozen=True)
class TTest:
    """A paired t-test of ``a`` against ``b`` (``b - a`` is the difference)."""

    n: int
    mean_a: float
    mean_b: float
    statistic: float | None  # None when undefined (zero variance of differences, n < 2)
    pvalue: float | None

    @property
    def mean_diff(self) -> float:
        return self.mean_b - self.mean_a

    @property
    def defined(self) -> bool:
        return self.pvalue is not None

    def as_row(self) -> dict[str, Any]:
        return {"n": self.n, "mean_a": self.mean_a, "mean_b": self.mean_b,
                "mean_diff": self.mean_diff,
                "t": NA if self.statistic is None else self.statistic,
                "p": NA if self.pvalue is None else self.pvalue}


def paired_ttest(a: Sequence[float | None], b: Sequence[float | None]) -> TTest:
    """Paired t-test (:func:`scipy.stats.ttest_rel`) of equal-length samples; pairs
    with a missing/NaN side are dropped. Undefined cases give ``None``, never NaN."""
    from scipy import stats

    if len(a) != len(b):
        raise ValueError(f"paired samples differ in length: {len(a)} vs {len(b)}")
    pairs = [(float(x), float(y)) for x, y in zip(a, b, strict=True)
             if x is not None and y is not None and math.isfinite(float(x))
             and math.isfinite(float(y))]
    n = len(pairs)
    xa = np.array([p[0] for p in pairs], dtype=float)
    xb = np.array([p[1] for p in pairs], dtype=float)
    mean_a = float(xa.mean()) if n else math.nan
    mean_b = float(xb.mean()) if n else math.nan
    diff = xb - xa
    if n < 2 or float(np.ptp(diff)) <= 1e-12 * max(1.0, float(np.abs(diff).max(initial=0.0))):
        return TTest(n, mean_a, mean_b, None, None)
    res = stats.ttest_rel(xa, xb)
    t, p = float(res.statistic), float(res.pvalue)
    if not (math.isfinite(t) and math.isfinite(p)):
        return TTest(n, mean_a, mean_b, None, None)
    return TTest(n, mean_a, mean_b, t, p)


def paired_tests(rows: Sequence[dict[str, Any]], *, group: str, approach: str, pair: str,
                 a: str, b: str, metrics: Sequence[str]) -> list[dict[str, Any]]:
    """For each value of ``group`` and each metric, a paired t-test between rows whose
    ``approach`` is ``a`` and ``b``, paired by equal ``pair`` values. Returns row
    dicts: ``group``, ``metric``, ``n``, ``mean_<a>``, ``mean_<b>``, ``t``, ``p``
    (``"n/a"`` when undefined)."""
    out = []
    groups: list[Any] = []
    for r in rows:
        if r.get(group) not in groups:
            groups.append(r.get(group))
    for g in groups:
        side_a = {r[pair]: r for r in rows if r.get(group) == g and r.get(approach) == a}
        side_b = {r[pair]: r for r in rows if r.get(group) == g and r.get(approach) == b}
        keys = [k for k in side_a if k in side_b]
        for m in metrics:
            t = paired_ttest([side_a[k].get(m) for k in keys], [side_b[k].get(m) for k in keys])
            out.append({group: g, "metric": m, "n": t.n, f"mean_{a}": t.mean_a,
                        f"mean_{b}": t.mean_b,
                        "t": NA if t.statistic is None else t.statistic,
                        "p": NA if t.pvalue is None else t.pvalue})
    return out


def fmt_number(value: Any, digits: int = 2) -> str:
    """A table cell: numbers with ``digits`` decimals (integers as is), NaN/None as n/a."""
    if value is None:
        return NA
    if isinstance(value, bool | str):
        return str(value)
    if isinstance(value, int):
        return str(value)
    f = float(value)
    return NA if not math.isfinite(f) else f"{f:.{digits}f}"


def fmt_mean_std(mean: float, std: float, digits: int = 2) -> str:
    """``"mean ± std"``, or n/a when the mean is undefined."""
    if mean is None or not math.isfinite(float(mean)):
        return NA
    return f"{fmt_number(float(mean), digits)} ± {fmt_number(float(std), digits)}"


def fmt_p(p: Any) -> str:
    """A p-value: 3 significant digits, ``<0.001`` for tiny ones, n/a when undefined."""
    if p is None or isinstance(p, str) or not math.isfinite(float(p)):
        return NA
    return "<0.001" if float(p) < 0.001 else f"{float(p):.3g}"


def markdown_table(headers: Sequence[str], rows: Iterable[Sequence[Any]],
                   align: Sequence[str] | None = None) -> str:
    """A GitHub Markdown table; ``align`` per column: "l", "r", "c" or "" (default)."""
    marks = {"l": ":---", "r": "---:", "c": ":---:", "": "---"}
    align = list(align) if align is not None else [""] * len(headers)
    if len(align) != len(headers):
        raise ValueError("align needs one entry per header")

    def cell(v: Any) -> str:
        text = v if isinstance(v, str) else fmt_number(v)
        return text.replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(cell(h) for h in headers) + " |",
             "|" + "|".join(marks[a] for a in align) + "|"]
    for r in rows:
        r = list(r)
        if len(r) != len(headers):
            raise ValueError(f"row has {len(r)} cells, table has {len(headers)} columns")
        lines.append("| " + " | ".join(cell(v) for v in r) + " |")
    return "\n".join(lines)


def write_csv(path: str | Path, rows: Sequence[dict[str, Any]],
              fieldnames: Sequence[str] | None = None) -> Path:
    """Write ``rows`` to ``path`` (parents created); columns in first-seen order."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    if fieldnames is None:
        seen: dict[str, None] = {}
        for r in rows:
            for k in r:
                seen.setdefault(k, None)
        fieldnames = list(seen)
    with p.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(fieldnames), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    return p


def write_report(results: Results, out_dir: Path, *, rows_csv: str, markdown: str, label: str,
                 tables: Callable[[Sequence[dict[str, Any]], Path], str]) -> str:
    """A report from a results file alone: every row (failed ones too) to ``rows_csv``,
    ``tables(finished rows, out_dir)`` (Markdown; figures it draws go to ``out_dir``) to
    ``markdown``, with a line after its title when some of the ``label`` (``"searches"``)
    are missing or failed. Returns the Markdown."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(out_dir / rows_csv, results.rows)
    text = tables(results.finished, out_dir)
    if results.shortfall(label):
        text = text.replace("\n\n", f"\n\n{results.shortfall(label)}; the tables use the "
                                    "rest.\n\n", 1)
    (out_dir / markdown).write_text(text, encoding="utf-8")
    return text


def save_figure(fig: Any, path: Path, dpi: int) -> Path:
    """Lay ``fig`` out, write it to ``path`` and close it (pyplot keeps every open figure)."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
