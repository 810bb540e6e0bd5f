"""The sorting experiment with an injected fake runner: no physics, deterministic."""

from __future__ import annotations

import argparse
import csv
import zlib
from pathlib import Path
from typing import Any

import pytest
from scipy import stats as sps

from bt_clutter.experiments import sorting
from bt_clutter.experiments.backends import InlineBackend, LocalBackend
from bt_clutter.experiments.engine import redraw
from bt_clutter.sim import scene_geometry, scenes
from bt_clutter.sim.scene_file import load_scene_file

TREES = {"naive": "trees/naive_sort.yaml", "manipulation": "trees/sort.yaml"}


def fake_run(tree_path: str, *, scene: list, seed: int, params: dict | None = None,
             max_ticks: int | None = None, **_: Any) -> dict[str, Any]:
    """A deterministic stand-in for bt_clutter.runner.run_tree."""
    assert params == {"sort_by": "color"}
    n = len(scene)
    h = zlib.crc32(f"{tree_path}:{seed}:{len(scene)}".encode())
    naive = "naive" in tree_path
    failures = h % 5 + (4 if naive else 0)
    sorted_ok = n - h % 3 - (1 if naive else 0)
    return {"status": "success", "ticks": 50 + h % 20, "metrics": {
        "objects": n, "sorted_correctly": sorted_ok, "empty_grasps": failures,
        "double_grasps": 0, "lost_objects": 0, "failures": failures,
        # manipulation-aided always does exactly 3 more: zero-variance difference
        "manipulations": n + h % 4 + (0 if naive else 3),
        "pickup_attempts": n + failures, "spreads": 0 if naive else 2,
        "tumbles": 0 if naive else 1, "sim_time_s": 100.0 + h % 10, "wall_time_s": 0.0,
        "occupancy_density": 0.0}}


def broken_run(tree_path: str, **kwargs: Any) -> dict[str, Any]:
    if "naive" in tree_path and kwargs["seed"] % 2:
        raise RuntimeError("simulated crash")
    return fake_run(tree_path, **kwargs)


def fast(tmp_path: Path, **kwargs: Any) -> sorting.Result:
    args: dict[str, Any] = dict(trees=TREES, densities=(276.5, 526.3), n_bricks=8, trials=3,
                                seed=1, out_dir=tmp_path, run=fake_run, progress=False,
                                figures=False, backend=InlineBackend())
    args.update(kwargs)
    return sorting.run_experiment(**args)


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


def test_runs_csv_has_one_row_per_run_on_shared_scenes(tmp_path: Path) -> None:
    result = fast(tmp_path)
    rows = read_csv(tmp_path / "runs.csv")
    assert len(rows) == 2 * 3 * 2
    assert [(r["density"], r["trial"], r["approach"]) for r in rows[:3]] == [
        ("276.5", "0", "naive"), ("276.5", "0", "manipulation"), ("276.5", "1", "naive")]
    for naive, manip in zip(rows[::2], rows[1::2], strict=True):  # same scene for both
        assert naive["seed"] == manip["seed"] and naive["scene"] == manip["scene"]
    assert len({r["seed"] for r in rows}) == 6
    for r in rows:
        scene = load_scene_file(tmp_path / r["scene"])
        assert len(scene.bricks) == 8
        assert scene.density == pytest.approx(float(r["density"]), rel=0.01)
        assert float(r["pct_sorted"]) == pytest.approx(
            100 * int(r["sorted_correctly"]) / int(r["objects"]))
    assert result.runs[0]["status"] == "success"


def test_ttests_match_scipy_and_zero_variance_is_na(tmp_path: Path) -> None:
    result = fast(tmp_path)
    rows = result.runs
    for t in result.ttests:
        a = [r[t["metric"]] for r in rows if r["density"] == t["density"]
             and r["approach"] == "naive"]
        b = [r[t["metric"]] for r in rows if r["density"] == t["density"]
             and r["approach"] == "manipulation"]
        if t["metric"] == "manipulations":
            assert t["t"] == "n/a" and t["p"] == "n/a"
            continue
        ref = sps.ttest_rel(a, b)
        assert t["t"] == pytest.approx(float(ref.statistic))
        assert t["p"] == pytest.approx(float(ref.pvalue))
    assert {t["metric"] for t in result.ttests} == {"failures", "sorted_correctly",
                                                    "manipulations", "manipulations_per_sorted"}
    assert len(read_csv(tmp_path / "ttests.csv")) == 8


@pytest.mark.slow
def test_summary_table_and_figures(tmp_path: Path) -> None:
    result = fast(tmp_path, figures=True)
    naive_276 = [r for r in result.runs if r["density"] == 276.5 and r["approach"] == "naive"]
    mean_f = sum(r["failures"] for r in naive_276) / 3
    summary = read_csv(tmp_path / "summary.csv")
    assert len(summary) == 4
    assert float(summary[0]["failures_mean"]) == pytest.approx(mean_f)
    md = (tmp_path / "summary.md").read_text()
    assert md == result.markdown
    assert "| Density (bricks/m²) | Approach | Runs | Empty grasps |" in md
    line = next(x for x in md.splitlines() if x.startswith("| 276.5 | naive |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[6] == f"{mean_f:.1f} ± {result.summary[0]['failures_std']:.1f}"
    assert "| 276.5 | manipulations |" in md and "n/a | n/a |" in md
    for name in ("figures.png", "fig_pct_failures.png", "fig_pct_sorted.png",
                 "fig_pickups_per_object.png", "fig_sim_time_s.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


@pytest.mark.slow
def test_parallel_workers_give_the_same_rows(tmp_path: Path) -> None:
    serial = fast(tmp_path / "a", densities=(526.3,), trials=2)
    parallel = fast(tmp_path / "b", densities=(526.3,), trials=2, backend=LocalBackend(2))

    def strip(rows: list[dict]) -> list[dict]:
        return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]

    assert strip(serial.runs) == strip(parallel.runs)


@pytest.mark.slow
def test_report_redraws_the_tables_from_the_results_file(tmp_path: Path) -> None:
    result = fast(tmp_path)
    for name in ("summary.md", "runs.csv", "ttests.csv"):
        (tmp_path / name).unlink()
    results, markdown = redraw(tmp_path)
    assert markdown == result.markdown == (tmp_path / "summary.md").read_text()
    assert len(read_csv(tmp_path / "runs.csv")) == len(results.rows) == 12


def test_a_crashing_run_is_recorded_not_fatal(tmp_path: Path) -> None:
    result = fast(tmp_path, run=broken_run)
    errors = [r for r in result.runs if r["status"] == "error"]
    assert errors and all(r["approach"] == "naive" for r in errors)
    assert errors[0]["error"] == "RuntimeError: simulated crash"
    assert sum(g["n_errors"] for g in result.summary) == len(errors)
    assert "failed)" in result.markdown


def test_scene_seeds_are_derived_and_piling_grows_with_density() -> None:
    assert sorting.scene_seed(0, 1, 2) == sorting.scene_seed(0, 1, 2)
    assert len({sorting.scene_seed(0, d, t) for d in range(3) for t in range(5)}) == 15
    assert [sorting.piled_for(d) for d in sorting.DENSITIES] == [0, 2, 4]
    bricks = scenes.generate_scene(18, 857.1, sorting.piled_for(857.1), sorting.scene_seed(0, 2, 0))
    assert scene_geometry.piled_count(bricks) >= 4


@pytest.mark.slow
def test_cli_options_and_main(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                              capsys: pytest.CaptureFixture[str]) -> None:
    parser = argparse.ArgumentParser()
    sorting.add_arguments(parser)
    args = parser.parse_args(["--densities", "300", "--trials", "2", "--bricks", "6",
                              "--seed", "3", "--out", str(tmp_path), "--sort-by", "color"])
    assert (args.densities, args.trials, args.bricks, args.workers) == ([300.0], 2, 6, 1)
    monkeypatch.setattr(sorting, "default_run", fake_run)
    monkeypatch.setattr(sorting.engine, "backend_from", lambda args: InlineBackend())
    assert sorting.main(args) == 0
    out = capsys.readouterr()
    for pair in ("naive vs thesis", "naive vs efficient", "thesis vs efficient"):
        assert f"## Paired t-tests ({pair}, paired by scene)" in out.out
    runs = read_csv(tmp_path / "runs.csv")
    assert len(runs) == 2 * 3 and {r["tree"] for r in runs} == {"naive_sort", "sort_thesis", "sort"}
    assert {t["pair"] for t in read_csv(tmp_path / "ttests.csv")} == {
        "naive vs thesis", "naive vs efficient", "thesis vs efficient"}
    bad = parser.parse_args(["--trials", "0"])
    assert sorting.main(bad) == 2


@pytest.mark.slow
def test_pathological_sweep_runs_the_packed_scene_with_table_2_2(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    parser = argparse.ArgumentParser()
    sorting.add_arguments(parser)
    args = parser.parse_args(["--pathological", "--trials", "2", "--bricks", "6",
                              "--approaches", "naive", "thesis", "--out", str(tmp_path)])
    monkeypatch.setattr(sorting, "default_run", fake_run)
    monkeypatch.setattr(sorting.engine, "backend_from", lambda args: InlineBackend())
    assert sorting.main(args) == 0
    md = capsys.readouterr().out
    assert "| pathological | naive |" in md and "| pathological | thesis |" in md
    assert "## Thesis Table 2.2" in md and "| thesis | 1 | 0 | 0 | 1 | 18 | 29 |" in md
    scene = (tmp_path / "scenes" / "pathological-t0.yaml").read_text()
    assert scene.startswith("# pathological_scene(n_bricks=6")
