"""docs/spec.md is the specification in the repository: every citation of it names a section it has.

Messages and docstrings cite it as `docs/spec.md §N` (or, in older docstrings, `SPEC N`, which
docs/spec.md says is the same section); a user reading an error can open the section it names.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from concretize.errors import InputError
from concretize.strips.model import Atom, Domain, PredicateDef, Problem
from concretize.traces.projection import check_removable

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "docs" / "spec.md"
CITATION = re.compile(r"(?:spec\.md §|SPEC )(\d)(?:\(([a-d])\))?")


def sections() -> dict[str, str]:
    """Section number -> its text."""
    parts = re.split(r"^## §(\d) ", SPEC.read_text(), flags=re.MULTILINE)
    return dict(zip(parts[1::2], parts[2::2], strict=True))


def cited_files() -> list[Path]:
    return [
        *sorted((ROOT / "src" / "concretize").rglob("*.py")),
        ROOT / "README.md",
        *sorted((ROOT / "docs").glob("*.md")),
    ]


@pytest.mark.consistency
def test_the_spec_is_in_the_repository_and_says_how_it_is_cited():
    text = SPEC.read_text()
    assert "`docs/spec.md §N`" in text
    assert "`SPEC N`" in text
    assert sorted(sections()) == [str(n) for n in range(1, 8)]


@pytest.mark.consistency
def test_every_citation_names_a_section_the_spec_has():
    have = sections()
    seen = 0
    for path in cited_files():
        for number, line in enumerate(path.read_text().splitlines(), start=1):
            for m in CITATION.finditer(line):
                seen += 1
                assert m.group(1) in have, f"{path}:{number}: cites §{m.group(1)}, which docs/spec.md lacks"
                if m.group(2):
                    assert f"({m.group(2)})" in have[m.group(1)], f"{path}:{number}: §{m.group(1)}({m.group(2)})"
    assert seen > 20


def test_the_goal_error_cites_the_spec_by_its_path():
    domain = Domain("d", predicates=(PredicateDef("p"),))
    problem = Problem("pr", "d", goal=(Atom("p"),))
    with pytest.raises(InputError) as info:
        check_removable(domain, frozenset({"p"}), [("pr.pddl", problem)])
    assert "(docs/spec.md §1)" in info.value.message
    assert "SPEC 1" not in info.value.message
