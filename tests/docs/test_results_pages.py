"""Numbers in the task pages come from generated results pages, so they cannot go stale.

Every number a task page (``docs/tasks/*.md``) or the README's "Tasks" section
states, outside code, links and references to the thesis (``Fig. 3.4``,
``Table 2.1``, ``chapter 4``, ``Algorithm 1``), must appear in a results page
that ``bt-clutter experiment report DIR --markdown PAGE`` generated (its first
line is the generator's marker). A page that quotes a figure by hand fails here
as soon as it is not in the generated pages; regenerating the pages after a new
sweep shows every quote that went stale.
"""

from __future__ import annotations

import re
from pathlib import Path

from bt_clutter.experiments.report import MARKER

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
REFERENCE = re.compile(
    r"\b(?:Figs?\.?|Figures?|Tables?|chapters?|sections?|Algorithms?|eqs?\.|appendix)"
    r"\s+\d+(?:\.\d+)*(?:\s*(?:-|–|,|and)\s*\d+(?:\.\d+)*)*", re.I)
NUMBER = re.compile(r"(?<![\w.])\d+(?:,\d{3})*(?:\.\d+)?(?![\w])")


def prose(markdown: str) -> str:
    """``markdown`` without code, directives, comments, link targets and references."""
    text = re.sub(r"^```.*?^```", " ", markdown, flags=re.M | re.S)
    text = re.sub(r"\{%.*?%\}", " ", text, flags=re.S)
    text = re.sub(r"<!--.*?-->", " ", text, flags=re.S)
    text = re.sub(r"`[^`\n]*`", " ", text)
    text = re.sub(r"\]\([^)]*\)", "]", text)
    return REFERENCE.sub(" ", text)


def numbers(markdown: str) -> set[str]:
    return set(NUMBER.findall(prose(markdown)))


def generated_pages() -> dict[Path, str]:
    pages = {p: p.read_text(encoding="utf-8") for p in sorted((DOCS / "results").glob("*.md"))}
    return {p: t for p, t in pages.items() if t.startswith(MARKER)}


def readme_tasks() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("\n## Tasks")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


def quoted() -> list[tuple[str, str]]:
    found = [(f"docs/tasks/{p.name}", n) for p in sorted((DOCS / "tasks").glob("*.md"))
             for n in sorted(numbers(p.read_text(encoding="utf-8")))]
    return found + [("README.md (Tasks)", n) for n in sorted(numbers(readme_tasks()))]


def test_the_results_pages_are_generated_and_state_where_they_came_from():
    pages = generated_pages()
    assert {p.stem for p in pages} >= {"sorting", "perception", "exploration", "shelf",
                                       "contextual", "contextual-shelf"}
    for page, text in pages.items():
        for field in ("| command |", "| commit |", "| machine |", "| date |"):
            assert field in text, f"{page.name}: no {field!r} row"


def test_every_number_quoted_in_a_task_page_is_in_a_results_page():
    texts = list(generated_pages().values())
    texts += [t.replace(",", "") for t in texts]  # "20,000" quoted as "20000"
    missing = [f"{page} quotes {number}" for page, number in quoted()
               if not any(re.search(rf"(?<![\w.]){re.escape(number)}(?![\w])", t)
                          for t in texts)]
    assert not missing, ("numbers no generated results page under docs/results/ holds "
                         "(include the results page, or regenerate it):\n" + "\n".join(missing))


def test_the_prose_filter_keeps_figures_and_drops_references():
    text = "Fig. 3.4 and Figs 3.4-3.7, chapter 2, `--seed 3`: found 382 of 400 (95.5 %)."
    assert numbers(text) == {"382", "400", "95.5"}
