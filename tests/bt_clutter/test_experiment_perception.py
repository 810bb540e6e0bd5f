"""Evaluation against ground truth and the timing benchmark, on tiny scene sets."""

from __future__ import annotations

import pytest

from bt_clutter.domain.duplo import BRICK_SIZES, BrickSpec
from bt_clutter.experiments.perception import benchmark, evaluate, format_report

H = BRICK_SIZES["2x2"][2]


def _spec(size, color, x, y, level=0):
    return BrickSpec(size=size, color=color, x=x, y=y, z=H / 2 + level * H)


SPARSE = [_spec("2x2", "red", 0.42, -0.1), _spec("2x4", "blue", 0.58, 0.1)]
CLUTTER = [
    _spec("2x2", "red", 0.5, -0.0164),
    _spec("2x2", "green", 0.5, 0.0164),
    _spec("2x2", "yellow", 0.5, 0.0, level=1),
]


@pytest.mark.sim
def test_evaluate_scores_regions_and_bricks():
    result = evaluate([SPARSE, CLUTTER], settle_time=0.25)
    assert result["scenes"] == 2
    sparse, clutter = result["per_scene"]
    assert sparse["true_regions"] == 2 and sparse["region_states"] == [
        ("uncluttered", "uncluttered"),
        ("uncluttered", "uncluttered"),
    ]
    assert clutter["true_regions"] == 1 and clutter["region_states"] == [("piled", "piled")]
    assert result["region_state_accuracy"] == 1.0
    assert result["brick_count_mean_abs_error"] == 0.0
    assert result["color_accuracy"] == 1.0 and result["size_accuracy"] == 1.0
    # The sparse scene's bricks show their whole top faces: their sizes are claimed, and right.
    assert sparse["size_known_bricks"] == 2 and sparse["size_known_hits"] == 2
    assert result["size_known_accuracy"] == 1.0 and 0.0 < result["size_known_share"] <= 1.0
    # ... and the camera sees both top faces whole (ground truth): claimed and right.
    assert sparse["whole_top_bricks"] == 2 and sparse["whole_top_claimed_hits"] == 2
    # The pile's lower bricks are hidden under the yellow one: not seen whole.
    assert clutter["whole_top_bricks"] < clutter["matched_bricks"]
    report = format_report(result)
    assert "size accuracy (matched bricks of known size): 100.0%" in report
    assert "region state accuracy: 100.0%" in report and "piled -> piled: 1" in report
    # Tracking: the sparse scene loses both bricks (taken away), the pile keeps its last one.
    assert sparse["tracked_bricks"] == 0
    assert clutter["tracked_bricks"] >= 1 and clutter["ids_kept"] == clutter["tracked_bricks"]
    assert result["tracking_id_accuracy"] == 1.0


@pytest.mark.sim
def test_wrong_parameters_show_in_the_score():
    # A pile threshold above two layers hides the pile: the evaluation must notice.
    result = evaluate([CLUTTER], settle_time=0.25, params={"pile_height": 0.05})
    assert result["region_state_accuracy"] == 0.0
    assert result["region_state_confusion"] == {"piled": {"cluttered": 1}}


@pytest.mark.sim
def test_benchmark_reports_every_stage():
    ms = benchmark(SPARSE, repeats=2)
    for stage in ("render", "cloud", "passthrough", "plane", "regions", "bricks_states", "total"):
        assert ms[stage] >= 0.0
    assert ms["total"] > 0 and ms["total_min"] <= ms["total"] + 1e-9


@pytest.mark.sim
def test_the_sweep_scores_like_evaluate_and_reports_from_its_results(tmp_path):
    from bt_clutter.experiments import perception
    from bt_clutter.experiments.backends import InlineBackend
    from bt_clutter.experiments.engine import Job, redraw, run_sweep

    jobs = [Job(f"scene{i}", seed=0, scene=tuple(s), world_params={"settle_time": 0.25},
                labels={"scene": i}) for i, s in enumerate([SPARSE, CLUTTER])]
    results = run_sweep(perception.EXPERIMENT, jobs, tmp_path, config={}, backend=InlineBackend(),
                        progress=False)
    direct = evaluate([SPARSE, CLUTTER], settle_time=0.25)
    _, text = redraw(tmp_path)
    assert text == format_report(direct)
    saved = (tmp_path / "perception.json").read_text()
    assert '"region_state_accuracy": 1.0' in saved and len(results.rows) == 2
