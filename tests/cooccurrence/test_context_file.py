"""Context files: the shipped priors load; every mistake is reported with its position."""

from __future__ import annotations

import pytest

from bt_clutter.cooccurrence.context_file import load_context, loads_context
from bt_clutter.yamlsrc import SourceFileError


def test_shipped_default_is_the_thesis_setup() -> None:
    m = load_context("default")
    assert m.categories == ("Mugs & Glasses", "Bowls", "Plates", "Breakfast Food",
                            "Breakfast Drinks")
    assert m.groups == ((0, 1, 2), (3, 4))
    assert "synthetic" in m.prior and "designed potentials" in m.prior
    assert "tea bags" in m.objects[4]


def test_swapped_keeps_no_true_correlation() -> None:
    d, s = load_context("default"), load_context("swapped")
    assert d.categories == s.categories and d.levels == s.levels
    for a in range(5):
        for b in range(5):
            if a != b and d.relation(a, b) == "correlated":
                assert s.relation(a, b) == "uncorrelated"


def test_full_file_round_trip() -> None:
    m = loads_context("""
context: tiny
prior: designed potentials (synthetic)
categories:
  - {name: A, objects: [apple]}
  - B
groups: [[A, B]]
levels: {high: 3, medium: 1, low: 0.5}
bands: {near: 1.0, medium: 2.0}
table:
  near: {same: medium}
free: {free: 1.5, object: 0.9}
""")
    assert m.name == "tiny" and m.objects == (("apple",), ())
    assert m.levels["high"] == 3.0 and m.bands == (1.0, 2.0)
    assert m.table["near"]["same"] == "medium" and m.table["far"]["same"] == "low"
    assert m.free_free == 1.5 and m.free_object == 0.9


def problems(text: str) -> list[str]:
    with pytest.raises(SourceFileError) as err:
        loads_context(text, "ctx.yaml")
    return [str(p) for p in err.value.problems]


def test_every_problem_at_once_with_positions_and_suggestions() -> None:
    out = problems("""categories: [Bowls, Plates]
groups: [[Bowls, Plate]]
levles: {high: 2}
levels: {high: -1, medum: 1}
table: {near: {same: hihg}}
""")
    text = "\n".join(out)
    assert "ctx.yaml:2:18: unknown category 'Plate' (did you mean 'Plates'?)" in text
    assert "ctx.yaml:3:1: unknown context key 'levles' (did you mean 'levels'?)" in text
    assert "ctx.yaml:4:16: levels.high: expected a positive number, got -1" in text
    assert "unknown levels key 'medum' (did you mean 'medium'?)" in text
    assert "unknown level 'hihg' (did you mean 'high'?)" in text
    assert len(out) == 5


@pytest.mark.parametrize("text,message", [
    ("groups: [[A]]\n", "a context needs 'categories'"),
    ("categories: []\n", "expected a non-empty list"),
    ("categories: [A, A]\n", "category 'A' is listed twice"),
    ("categories: [A, B]\ngroups: [[A], [A, B]]\n", "already in the group at line 2"),
    ("categories: [A]\nbands: {near: 3, medium: 2}\n", "must not exceed medium"),
    ("categories: [A]\nfree: {free: zero}\n", "free.free: expected a positive number"),
    ("- A\n", "expected a context (a mapping)"),
])
def test_bad_files(text: str, message: str) -> None:
    assert any(message in p for p in problems(text))


def test_unknown_shipped_name() -> None:
    with pytest.raises(SourceFileError, match="did you mean 'default'"):
        load_context("defualt")


def test_the_number_of_categories_is_bounded_before_anything_is_built() -> None:
    from bt_clutter.cooccurrence.context_file import MAX_CATEGORIES

    names = "\n".join(f"  - c{i}" for i in range(MAX_CATEGORIES + 1))
    with pytest.raises(SourceFileError) as err:
        loads_context(f"categories:\n{names}\n", "big.yaml")
    [p] = err.value.problems
    assert (p.file, p.line, p.col) == ("big.yaml", 2, 3)
    assert f"at most {MAX_CATEGORIES} categories" in p.message
    ok = "\n".join(f"  - c{i}" for i in range(MAX_CATEGORIES))
    assert len(loads_context(f"categories:\n{ok}\n").categories) == MAX_CATEGORIES
