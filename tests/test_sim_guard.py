"""The conftest guard makes the ``sim`` marker hold: an unmarked test that starts
pybullet fails, even when the code under test catches the error or a module fixture
connects."""

from __future__ import annotations

from pathlib import Path

import pybullet
import pytest

INNER_TESTS = '''
import pybullet
import pytest


def test_unmarked_connect():
    pybullet.connect(pybullet.DIRECT)


def test_unmarked_connect_caught():
    try:
        pybullet.connect(pybullet.DIRECT)
    except Exception:
        pass


def test_unmarked_connect_swallowed():
    try:
        pybullet.connect(pybullet.DIRECT)
    except BaseException:
        pass


@pytest.fixture(scope="module")
def module_world():
    return pybullet.connect(pybullet.DIRECT)


def test_unmarked_module_fixture(module_world):
    pass


@pytest.mark.sim
def test_marked_connect():
    client = pybullet.connect(pybullet.DIRECT)
    assert client >= 0
    pybullet.disconnect(client)


def test_unmarked_without_pybullet():
    assert 1 + 1 == 2
'''


def test_unmarked_pybullet_connect_fails_and_marked_runs(
        pytester: pytest.Pytester, monkeypatch: pytest.MonkeyPatch) -> None:
    # Lift this test's own guard (the inner run installs its own), so the inner sim test
    # connects for real and a refusal can only come from the inner guard.
    monkeypatch.setattr(pybullet, "connect", pybullet.connect.real_connect)
    pytester.makeconftest((Path(__file__).parent / "conftest.py").read_text())
    pytester.makeini("[pytest]\nmarkers =\n    sim: starts pybullet\n")
    pytester.makepyfile(test_inner=INNER_TESTS)
    result = pytester.runpytest("-p", "no:cacheprovider", "-p", "no:dash")
    result.assert_outcomes(passed=3, failed=2, errors=2)
    failed = {report.nodeid: report for report in result.reprec.getreports()
              if report.failed}
    assert {(nodeid, report.when) for nodeid, report in failed.items()} == {
        ("test_inner.py::test_unmarked_connect", "call"),
        ("test_inner.py::test_unmarked_connect_caught", "call"),
        ("test_inner.py::test_unmarked_connect_swallowed", "teardown"),
        ("test_inner.py::test_unmarked_module_fixture", "setup")}
    for nodeid, report in failed.items():
        assert (f"{nodeid} called pybullet.connect but is not marked sim: "
                "mark it @pytest.mark.sim") in report.longreprtext
