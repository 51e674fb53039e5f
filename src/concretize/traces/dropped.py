"""The start facts of removed predicates that projection drops, and which of them a teacher's plan needs.

Projection removes the facts of the removed predicates from a problem's start state
(docs/spec.md §1), and learning can only guess them back as a start-state completion mu,
at most `--init-facts` atoms per trace (§3). A fact is *needed* by the plan when a step
requires it in M* before any earlier step added it: M* itself explains the trace only with
every needed fact in mu, so `--init-facts` must be at least their number. `traces` records
both lists per trace in its directory's `.concretize.json` (`record` / `read_record`), and
`learn` reads them back when it finds no candidate.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from concretize.outputs import read_marker
from concretize.strips.model import Atom, Domain, Problem
from concretize.strips.plans import Plan, format_step

RECORD_KEY = "start_facts_dropped"


@dataclass(frozen=True)
class NeededFact:
    """A dropped start fact that step `step` (from 1) of the plan requires in M* before anything added it."""

    step: int
    action: str
    fact: str


@dataclass(frozen=True)
class DroppedFacts:
    """One trace's dropped start facts (as text, sorted) and the ones its plan needs, first use first."""

    facts: tuple[str, ...] = ()
    needed: tuple[NeededFact, ...] = ()

    def to_json(self) -> dict:
        return {"facts": list(self.facts), "needed": [vars(n) for n in self.needed]}

    @classmethod
    def from_json(cls, data: dict) -> DroppedFacts:
        return cls(tuple(data["facts"]), tuple(NeededFact(**n) for n in data["needed"]))


def dropped_facts(complete: Domain, removed: frozenset[str], problem: Problem, plan: Plan) -> DroppedFacts:
    """The facts of `removed` predicates in `problem`'s start state, and those `plan` needs in `complete` (M*)."""
    dropped = {a for a in problem.init if a.predicate in removed}
    if not dropped:
        return DroppedFacts()
    added: set[Atom] = set()
    needed: list[NeededFact] = []
    seen: set[Atom] = set()
    for k, (name, args) in enumerate(plan.steps, start=1):
        op = complete.operator(name)
        binding = dict(zip(op.parameter_names, args, strict=True))
        for atom in op.pre:
            if atom.predicate in removed:
                ground = atom.substitute(binding)
                if ground in dropped and ground not in added and ground not in seen:
                    seen.add(ground)
                    needed.append(NeededFact(k, format_step((name, args)), str(ground)))
        added.update(a.substitute(binding) for a in op.add if a.predicate in removed)
    return DroppedFacts(tuple(sorted(str(a) for a in dropped)), tuple(needed))


def record(dropped: dict[str, DroppedFacts], removed: frozenset[str] | None = None) -> dict:
    """The `.concretize.json` entries of a trace directory: per trace its dropped facts, the removed predicates."""
    out: dict = {RECORD_KEY: {name: d.to_json() for name, d in dropped.items()}}
    if removed is not None:
        out["removed"] = sorted(removed)
    return out


def read_record(directory: str | Path) -> dict[str, DroppedFacts] | None:
    """Per trace its dropped facts, from the trace directory's `.concretize.json`; None when it has no record."""
    entry = read_marker(Path(directory)).get(RECORD_KEY)
    if not isinstance(entry, dict):
        return None
    try:
        return {name: DroppedFacts.from_json(d) for name, d in entry.items()}
    except (KeyError, TypeError):
        return None


def init_facts_needed(dropped: dict[str, DroppedFacts]) -> int:
    """The `--init-facts` that lets M* explain every trace: the most needed facts of one trace."""
    return max((len(d.needed) for d in dropped.values()), default=0)
