"""``bench sorting``: the episode it times, and its arguments (no timing asserted)."""

from __future__ import annotations

import argparse

import pytest

from bt_clutter.benchmarks import sorting


def _args(**over: object) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    sorting.add_arguments(parser)
    args = parser.parse_args([])
    for key, value in over.items():
        setattr(args, key, value)
    return args


def test_a_repeat_below_one_is_refused(capsys):
    assert sorting.main(_args(repeat=0)) == 2
    assert "--repeat must be at least 1, got 0" in capsys.readouterr().err


@pytest.mark.sim
def test_one_small_episode_is_timed_by_stage():
    result = sorting.run_size(_args(), 6)
    summary, spent = result["summary"], result["spent"]
    assert summary["metrics"]["sorted_correctly"] == 6
    assert set(spent) <= set(sorting.STAGES)
    assert spent["physics"] > 0 and spent["render"] > 0 and spent["perception"] > 0
