"""A hostile corpus generated from the shipped files of every kind (issue 25, item 7).

Each shipped example (a tree, a tabletop scene, a generated scene, a grid, a shelf
scene, a generated shelf scene, a context) is damaged by the same mutations: a
number replaced by a huge integer, infinity, NaN, an overflowing float or a word; a
value nested 10,000 deep; invalid bytes; a broken indentation. ``bt-clutter
validate`` must refuse each damaged file with exit 2 and a ``FILE:LINE:COL`` at the
damaged line (or, for a damage that leaves a valid file, accept it), never with a
traceback, without hanging. Nothing here is tuned to one file: adding a shipped file
to ``SOURCES`` adds its cases."""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from bt_clutter.programs.cli import main
from bt_clutter.shipped import trees_dir

SOURCES = ["sort.yaml", "scenes/piled.yaml", "scenes/dense-generated.yaml", "grids/search_4x4.yaml",
           "shelves/fig-3-10.yaml", "shelves/generated.yaml", "contexts/default.yaml"]

# A plain number as a flow or block mapping value: `key: 0.5` or `{x: 0.5, ...}`.
NUMBER = re.compile(r"(?<=: )-?\d+(?:\.\d+)?(?=\s*(?:[,}\]]|#|$))", re.M)
HOSTILE_NUMBERS = {"huge": "1" + "0" * 400, "inf": ".inf", "nan": ".nan",
                   "overflow": "-1.0e+999", "word": "seven"}
NUMBERS_PER_FILE = 3  # the first, the middle and the last number of each file


def _numbers(text: str) -> list[re.Match[str]]:
    found = list(NUMBER.finditer(text))
    if len(found) <= NUMBERS_PER_FILE:
        return found
    return [found[0], found[len(found) // 2], found[-1]]


def _line_of(text: str, offset: int) -> int:
    return text.count("\n", 0, offset) + 1


def _cases() -> list[object]:
    cases: list[object] = []
    for source in SOURCES:
        text = (trees_dir() / source).read_text()
        for k, match in enumerate(_numbers(text)):
            line = _line_of(text, match.start())
            for name, value in HOSTILE_NUMBERS.items():
                bad = text[:match.start()] + value + text[match.end():]
                cases.append(pytest.param(source, bad.encode(), line,
                                          id=f"{source}-number{k}-{name}"))
        first = NUMBER.search(text) or re.search(r"(?<=: )\S+$", text, re.M)
        assert first is not None, source
        deep = text[:first.start()] + "[" * 10_000 + "]" * 10_000 + text[first.end():]
        cases.append(pytest.param(source, deep.encode(), _line_of(text, first.start()),
                                  id=f"{source}-deep"))
        lines = text.splitlines(keepends=True)
        body = next(i for i, ln in enumerate(lines) if ln.strip() and not ln.startswith("#"))
        garbled = "".join(lines[:body + 1]).encode() + b"\xff\xfe\x00junk\n" + "".join(
            lines[body + 1:]).encode()
        cases.append(pytest.param(source, garbled, body + 2, id=f"{source}-bytes"))
        broken = "".join(lines[:body + 1]) + "\t  broken: [\n" + "".join(lines[body + 1:])
        cases.append(pytest.param(source, broken.encode(), None, id=f"{source}-indent"))
    return cases


@pytest.mark.parametrize("source, data, line", _cases())
def test_a_damaged_file_is_refused_at_its_line_without_a_traceback(capsys, tmp_path, source,
                                                                   data, line):
    path = tmp_path / Path(source)  # keep the folder: it tells the file's kind
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    t0 = time.perf_counter()
    code = main(["validate", str(path)])
    seconds = time.perf_counter() - t0
    out, err = capsys.readouterr()
    assert seconds < 120.0  # a hang guard, not a speed target (seconds on a loaded machine)
    assert "Traceback" not in out + err
    assert code == 2, out
    problems = [ln for ln in err.splitlines() if ln.startswith(f"{path}:")]
    assert problems, err
    positions = [re.match(rf"{re.escape(str(path))}:(\d+):(\d+): \S", ln) for ln in problems]
    assert all(positions), problems
    if line is not None:
        assert line in {int(m.group(1)) for m in positions if m}, problems
