"""The figures of docs/results/noisy/README.md are what benchmarks/noisy.py's own summary makes of the committed
records: every table row, per suite and for both, so that a rerun merged into the records without its tables
(or tables edited by hand) fails here."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NOISY = ROOT / "docs" / "results" / "noisy"


def _summary():
    spec = importlib.util.spec_from_file_location("noisy_benchmark", ROOT / "benchmarks" / "noisy.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.summary


def _records(*names: str) -> list[dict]:
    return [json.loads(line) for name in names for line in (NOISY / name).read_text().splitlines() if line.strip()]


@pytest.mark.parametrize(
    ("heading", "files"),
    [
        ("### Both suites (54 configurations)", ("paper.jsonl", "foreign.jsonl")),
        ("### Paper suite (24 configurations)", ("paper.jsonl",)),
        ("### Foreign suite (30 configurations)", ("foreign.jsonl",)),
    ],
)
def test_the_noisy_tables_are_the_summary_of_the_records(heading, files):
    text = (NOISY / "README.md").read_text()
    section = text[text.index(heading) :].split("\n\n")[1]  # the table after the heading
    assert section.splitlines() == _summary()(_records(*files))


def test_the_noisy_readme_total_is_the_tables():
    """The recovery over all kinds the README states (issue 26 asks for at least 90%) is the sum of the rows."""
    rows = _summary()(_records("paper.jsonl", "foreign.jsonl"))[2:]
    found = [cell.split(" of ") for cell in (row.split(" | ")[4] for row in rows)]
    got, of = sum(int(a) for a, _ in found), sum(int(b) for _, b in found)
    text = " ".join((NOISY / "README.md").read_text().split())
    assert f"{got} of {of} cases over all kinds, {100 * got / of:.1f}%" in text
