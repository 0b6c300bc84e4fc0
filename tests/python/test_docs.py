"""The documentation's shape (issue 32): a README of one screen that names every doc, and a model.md
that is a reference (history lives in docs/lab-notes.md, reached by "lab-notes.md §..." pointers)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_readme_is_short_and_its_layout_names_examples_and_every_doc():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 160
    layout = text[text.index("## Layout"):]
    assert "examples/" in layout
    for doc in sorted((ROOT / "docs").glob("*.md")):
        assert f"docs/{doc.name}" in layout, doc.name


def test_model_md_has_no_dates_run_tags_or_issue_numbers_outside_history_pointers():
    stale = re.compile(r"\b20\d\d-\d\d-\d\d\b|\b[Ii]ssue \d+|\bruns/[a-z]")
    found = [f"{k}: {line}" for k, line in enumerate((ROOT / "docs" / "model.md").read_text(encoding="utf-8").splitlines(), 1)
             if stale.search(line) and "lab-notes.md" not in line]
    assert found == []


def test_every_history_pointer_names_a_section_of_the_lab_notes():
    notes = (ROOT / "docs" / "lab-notes.md").read_text(encoding="utf-8")
    sections = set(re.findall(r"^## (\d+(?:\.\d+)?)", notes, re.M))
    model = (ROOT / "docs" / "model.md").read_text(encoding="utf-8")
    pointed = set(re.findall(r"lab-notes\.md §(\d+(?:\.\d+)?)", model))
    assert pointed and pointed <= sections, pointed - sections
