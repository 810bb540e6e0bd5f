"""Hostile files fail cleanly and fast, with a position."""

from __future__ import annotations

import contextlib

import pytest

from bt_clutter import yamlsrc
from bt_clutter.loader import load_tree
from bt_clutter.yamlsrc import MAX_BYTES, MAX_NODES, SourceFileError, loads


def message(text: str) -> str:
    with pytest.raises(SourceFileError) as info:
        loads(text, "f.yaml")
    return str(info.value)


def test_positions_are_one_based():
    doc = loads("a:\n  b: [1, 2]\n", "f.yaml")
    item = doc["a"]["b"].items[1]
    assert (item.value, item.line, item.col) == (2, 2, 10)


def test_syntax_error_has_position():
    assert message("a: [1, 2\n").startswith("f.yaml:2:1: YAML syntax error")


def test_tabs():
    assert message("a:\n\tb: 1\n") == ("f.yaml:2:1: YAML syntax error: tabs are not allowed "
                                       "for indentation; use spaces")


def test_empty_file():
    assert message("") == "f.yaml:1:1: the file is empty"
    assert message("# only a comment\n") == "f.yaml:1:1: the file is empty"


def test_python_tags_are_never_constructed(tmp_path):
    marker = tmp_path / "pwned"
    text = f"a: !!python/object/apply:os.system ['touch {marker}']\n"
    assert "is not allowed (plain YAML only)" in message(text)
    assert not marker.exists()


@pytest.mark.slow
def test_alias_bomb_is_rejected_after_bounded_work(monkeypatch):
    # A billion values by aliases: rejected once MAX_NODES values are converted, not
    # after expanding them all (work counted, not timed: speed lives in benchmarks).
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        prev = f"*a{i - 1}"
        lines.append(f"a{i}: &a{i} [{', '.join([prev] * 10)}]")
    calls = [0]
    convert = yamlsrc._Converter.convert

    def counted(self, node, depth):
        calls[0] += 1
        return convert(self, node, depth)

    monkeypatch.setattr(yamlsrc._Converter, "convert", counted)
    assert "alias bomb" in message("\n".join(lines))
    assert calls[0] == MAX_NODES + 1


@pytest.mark.slow
def test_absurd_nesting():
    assert "nesting" in message("[" * 10000 + "]" * 10000)


def test_huge_file(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("a: " + "x" * (MAX_BYTES + 10))
    with pytest.raises(SourceFileError) as info:
        load_tree(path)
    assert "larger than" in str(info.value)


def test_duplicate_keys():
    assert message("a: 1\na: 2\n") == "f.yaml:2:1: duplicate key 'a'"


def test_non_mapping_tree_document(write_tree):
    with pytest.raises(SourceFileError) as info:
        load_tree(write_tree("- just\n- a list\n"))
    assert "expected a tree file (a mapping" in str(info.value)


def test_binary_file(tmp_path):
    path = tmp_path / "bin.yaml"
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(SourceFileError) as info:
        load_tree(path)
    assert ":1:1:" in str(info.value)


def test_size_limit_applies_to_what_is_read(tmp_path):
    # A device reports size 0 and never ends: read at most the limit, then refuse.
    with pytest.raises(SourceFileError, match="/dev/zero:1:1: file larger than"):
        yamlsrc.load_yaml_file("/dev/zero")


def test_pipes_are_read_up_to_the_limit(tmp_path):
    import os
    import threading

    fifo = tmp_path / "tree.yaml"
    os.mkfifo(fifo)

    def write(data: bytes) -> None:
        with open(fifo, "wb") as f, contextlib.suppress(BrokenPipeError):
            f.write(data)

    for data, expected in ((b"a: [1, 2]\n", None), (b"a: " + b"x" * (MAX_BYTES + 10), "larger")):
        writer = threading.Thread(target=write, args=(data,))
        writer.start()
        try:
            doc = yamlsrc.load_yaml_file(fifo)
            assert expected is None and doc["a"].plain() == [1, 2]
        except SourceFileError as exc:
            assert expected is not None and expected in str(exc)
        writer.join()
