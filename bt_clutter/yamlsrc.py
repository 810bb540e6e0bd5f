"""YAML with positions: every value knows the file, line and column it came from.

All of the project's files (trees, scenes, grid worlds) are read through
:func:`load_yaml_file`, so every error can say ``FILE:LINE:COL: message``.
Reading is ``yaml.safe_load``-level safe and hostile input fails fast:

* no tag constructs a Python object (non-standard tags are an error);
* alias expansion is bounded (a "billion laughs" file is rejected);
* nesting depth and file size are bounded (the size by what is read, so devices
  and pipes too);
* syntax errors, tabs and empty files become :class:`Problem` s, never tracebacks.

    >>> doc = loads("a: [1, 2]\\n", "t.yaml")
    >>> doc["a"].items[1].value, doc["a"].items[1].line
    (2, 1)
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

# PyYAML's composer reads about 40 KiB a second on this project's machine; 256 KiB (35x
# the largest shipped file) keeps a hostile file's refusal within seconds.
MAX_BYTES = 256 * 1024
MAX_NODES = 200_000
MAX_DEPTH = 64
# Integers beyond 64 bits are typing accidents, not settings: floats lose them, and numpy
# refuses them as sizes or seeds (file fields and parameters refuse them).
MAX_INT = 2**63 - 1

_STANDARD_TAGS = {
    "tag:yaml.org,2002:str",
    "tag:yaml.org,2002:int",
    "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
    "tag:yaml.org,2002:map",
    "tag:yaml.org,2002:seq",
}


@dataclass(frozen=True, order=True)
class Problem:
    """One error in a source file, 1-based line and column."""

    file: str
    line: int
    col: int
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}: {self.message}"


class SourceFileError(Exception):
    """A file could not be used; carries every problem found."""

    def __init__(self, problems: list[Problem]) -> None:
        self.problems = sorted(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


@dataclass
class YNode:
    """Base of positioned YAML values."""

    file: str
    line: int
    col: int

    def problem(self, message: str) -> Problem:
        return Problem(self.file, self.line, self.col, message)

    def plain(self) -> Any:
        raise NotImplementedError

    @property
    def kind(self) -> str:
        return "value"


@dataclass
class YScalar(YNode):
    value: Any = None

    def plain(self) -> Any:
        return self.value

    @property
    def kind(self) -> str:
        return "null" if self.value is None else "scalar"


@dataclass
class YList(YNode):
    items: list[YNode] = field(default_factory=list)

    def plain(self) -> list[Any]:
        return [i.plain() for i in self.items]

    def __iter__(self) -> Iterator[YNode]:
        return iter(self.items)

    def __len__(self) -> int:
        return len(self.items)

    @property
    def kind(self) -> str:
        return "list"


@dataclass
class YMap(YNode):
    entries: dict[str, YNode] = field(default_factory=dict)
    keys: dict[str, YScalar] = field(default_factory=dict)  # key -> its own position

    def plain(self) -> dict[str, Any]:
        return {k: v.plain() for k, v in self.entries.items()}

    def __getitem__(self, key: str) -> YNode:
        return self.entries[key]

    def __contains__(self, key: object) -> bool:
        return key in self.entries

    def get(self, key: str, default: YNode | None = None) -> YNode | None:
        return self.entries.get(key, default)

    def items(self) -> Iterator[tuple[str, YNode]]:
        return iter(self.entries.items())

    def key_node(self, key: str) -> YNode:
        return self.keys.get(key, self)

    def __len__(self) -> int:
        return len(self.entries)

    @property
    def kind(self) -> str:
        return "mapping"


class _Converter:
    def __init__(self, file: str) -> None:
        self.file = file
        self.count = 0
        self.problems: list[Problem] = []
        self.constructor = yaml.SafeLoader("")

    def pos(self, node: yaml.Node) -> tuple[int, int]:
        return node.start_mark.line + 1, node.start_mark.column + 1

    def convert(self, node: yaml.Node, depth: int) -> YNode:
        self.count += 1
        line, col = self.pos(node)
        if self.count > MAX_NODES:
            raise SourceFileError([Problem(self.file, line, col,
                                           f"document expands to more than {MAX_NODES} values "
                                           "(alias bomb?)")])
        if depth > MAX_DEPTH:
            raise SourceFileError([Problem(self.file, line, col,
                                           f"nesting deeper than {MAX_DEPTH} levels")])
        if node.tag not in _STANDARD_TAGS:
            self.problems.append(Problem(self.file, line, col,
                                         f"tag {node.tag!r} is not allowed (plain YAML only)"))
            return YScalar(self.file, line, col, None)
        if isinstance(node, yaml.ScalarNode):
            try:
                value = self.constructor.construct_object(node, deep=True)
            except yaml.YAMLError as exc:
                self.problems.append(Problem(self.file, line, col, f"bad value: {exc}"))
                value = None
            except ValueError:  # an integer beyond Python's int-from-text digit limit
                self.problems.append(Problem(self.file, line, col,
                                             f"number too long ({len(str(node.value))} "
                                             "characters)"))
                value = None
            return YScalar(self.file, line, col, value)
        if isinstance(node, yaml.SequenceNode):
            return YList(self.file, line, col, [self.convert(n, depth + 1) for n in node.value])
        result = YMap(self.file, line, col)
        for key_node, value_node in node.value:
            kline, kcol = self.pos(key_node)
            if not isinstance(key_node, yaml.ScalarNode):
                self.problems.append(Problem(self.file, kline, kcol, "keys must be plain names"))
                continue
            key = str(key_node.value)
            if key == "<<":
                self.problems.append(Problem(self.file, kline, kcol,
                                             "merge keys ('<<') are not supported"))
                continue
            if key in result.entries:
                self.problems.append(Problem(self.file, kline, kcol, f"duplicate key {key!r}"))
                continue
            result.keys[key] = YScalar(self.file, kline, kcol, key)
            result.entries[key] = self.convert(value_node, depth + 1)
        return result


def loads(text: str, file: str = "<string>") -> YNode:
    """Parse one YAML document; raise :class:`SourceFileError` on any problem."""
    if len(text.encode("utf-8", errors="replace")) > MAX_BYTES:
        raise SourceFileError([Problem(file, 1, 1, f"file larger than {MAX_BYTES // 1024} KiB")])
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        what = exc.problem or str(exc)
        if "\\t" in what or "\t" in what or " tab" in what.lower():
            what = "tabs are not allowed for indentation; use spaces"
        elif exc.context:
            what = f"{what} ({exc.context})"
        raise SourceFileError([Problem(file, line, col, f"YAML syntax error: {what}")]) from None
    except yaml.YAMLError as exc:
        raise SourceFileError([Problem(file, 1, 1, f"YAML error: {exc}")]) from None
    except RecursionError:
        line, col = _too_deep_at(text)
        raise SourceFileError([Problem(file, line, col, f"nesting deeper than {MAX_DEPTH} "
                                                        "levels")]) from None
    if node is None:
        raise SourceFileError([Problem(file, 1, 1, "the file is empty")])
    converter = _Converter(file)
    try:
        result = converter.convert(node, 0)
    except RecursionError:
        line, col = _too_deep_at(text)
        raise SourceFileError([Problem(file, line, col, f"nesting deeper than {MAX_DEPTH} "
                                                        "levels")]) from None
    if converter.problems:
        raise SourceFileError(converter.problems)
    return result


def _too_deep_at(text: str) -> tuple[int, int]:
    """Where flow brackets (``[[[...``, ``{{{...``) first nest deeper than
    :data:`MAX_DEPTH`, outside quotes and comments; 1:1 when it is not brackets. Only
    run once PyYAML has given up (it recurses per level), so it may be simple."""
    depth, line, col, quote = 0, 1, 0, ""
    comment = False
    for ch in text:
        col += 1
        if ch == "\n":
            line, col, comment = line + 1, 0, False
            continue
        if comment:
            continue
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            comment = True
        elif ch in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                return line, col
        elif ch in "]}":
            depth = max(0, depth - 1)
    return 1, 1


def _undecodable_at(data: bytes, offset: int) -> tuple[int, int]:
    """Line and column (in characters) of the byte at ``offset``."""
    start = data.rfind(b"\n", 0, offset) + 1
    return data.count(b"\n", 0, offset) + 1, len(data[start:offset].decode("utf-8", "replace")) + 1


def load_yaml_file(path: str | Path) -> YNode:
    """Read and parse ``path``; unreadable files are problems too.

    At most :data:`MAX_BYTES` (+1, to tell) are read, whatever the file is: a
    device or a pipe (``/dev/zero``, ``<(cat tree.yaml)``) reports no size, so the
    limit applies to what is read, not to what ``stat`` says."""
    name = str(path)
    try:
        with Path(path).open("rb") as f:
            data = f.read(MAX_BYTES + 1)
        if len(data) > MAX_BYTES:
            raise SourceFileError([Problem(name, 1, 1,
                                           f"file larger than {MAX_BYTES // 1024} KiB")])
        text = data.decode("utf-8")
    except SourceFileError:
        raise
    except UnicodeDecodeError as exc:
        line, col = _undecodable_at(data, exc.start)
        raise SourceFileError([Problem(name, line, col, f"not a UTF-8 text file (byte "
                                                        f"0x{data[exc.start]:02x})")]) from None
    except OSError as exc:
        raise SourceFileError([Problem(name, 1, 1, f"cannot read file: {exc.strerror}")]) from None
    return loads(text, name)


def did_you_mean(word: str, choices: Iterable[str], cutoff: float = 0.6) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices`` (ignoring case), or ''."""
    by_lower: dict[str, str] = {}
    for choice in choices:
        by_lower.setdefault(str(choice).lower(), str(choice))
    close = difflib.get_close_matches(str(word).lower(), list(by_lower), n=1, cutoff=cutoff)
    return f" (did you mean {by_lower[close[0]]!r}?)" if close else ""
