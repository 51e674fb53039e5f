"""Invariants the demonstrations never broke: a state no trace showed is a state to avoid.

The safe completion of a candidate (learning/completion.py) keeps them beside its edits,
and robust planning (robust/worlds.py) counts a run that breaks one as a failure in the
completion's worlds.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from concretize.strips.model import Atom

Step = tuple[str, tuple[str, ...]]  # a ground step: (operator, arguments)


@dataclass(frozen=True)
class AtMostOne:
    """An invariant no trace broke: at most one atom of `predicate` holds at a time (per value of
    argument `per`, or over all atoms when `per` is None)."""

    predicate: str
    per: int | None = None

    def broken(self, state: Iterable[Atom]) -> bool:
        """Whether the state has two atoms of the predicate (with the same value of argument `per`)."""
        seen = set()
        for a in state:
            if a.predicate == self.predicate:
                key = None if self.per is None else a.args[self.per]
                if key in seen:
                    return True
                seen.add(key)
        return False

    def describe(self) -> str:
        if self.per is None:
            return f"at most one ({self.predicate} ...) at a time"
        return f"at most one ({self.predicate} ...) per argument {self.per + 1} at a time"

    def to_json(self) -> dict:
        return {"predicate": self.predicate, "per": self.per}

    @classmethod
    def from_json(cls, entry: dict) -> AtMostOne:
        """Raises TypeError unless `predicate` is a name and `per` an argument position or null."""
        predicate, per = entry["predicate"], entry["per"]
        if not isinstance(predicate, str) or not (per is None or (isinstance(per, int) and not isinstance(per, bool))):
            raise TypeError("an invariant needs a predicate name and an argument position or null")
        return cls(predicate, per)


@dataclass(frozen=True, order=True)
class Link:
    """A causal link the traces showed: `consumer` needed an atom of `predicate` that `producer` made
    ('' for the start state), with these (producer argument, consumer argument) positions bound alike."""

    producer: str
    consumer: str
    predicate: str
    equal: tuple[tuple[int, int], ...]

    def covers(self, other: Link) -> bool:
        """Whether a link of the plan keeps every binding this demonstrated one had (more may coincide)."""
        same = (self.producer, self.consumer, self.predicate) == (other.producer, other.consumer, other.predicate)
        return same and set(self.equal) <= set(other.equal)

    def to_json(self) -> list:
        return [self.producer, self.consumer, self.predicate, [list(e) for e in self.equal]]

    @classmethod
    def from_json(cls, entry: list) -> Link:
        producer, consumer, predicate, equal = entry
        return cls(producer, consumer, predicate, tuple(tuple(e) for e in equal))


def link_of(producer: Step | None, consumer: Step, predicate: str) -> Link:
    """The link from a ground producer step (None: the start state) to a ground consumer step."""
    if producer is None:
        return Link("", consumer[0], predicate, ())
    equal = tuple((i, j) for i, a in enumerate(producer[1]) for j, b in enumerate(consumer[1]) if a == b)
    return Link(producer[0], consumer[0], predicate, equal)


def links_in(domain, new: set[str], init: Iterable[Atom], steps) -> list[tuple[int, Link]]:
    """The causal links of a GE run of ground `steps` in `domain` on atoms of the predicates `new`:
    (consumer step index, link) for each new-predicate precondition of an applied step."""
    made: dict[Atom, Step | None] = {a: None for a in init if a.predicate in new}
    state = set(init)
    result = []
    for k, (name, args) in enumerate(steps):
        op = domain.operator(name)
        binding = dict(zip(op.parameter_names, args, strict=True))
        pre = [a.substitute(binding) for a in op.pre]
        if not all(a in state for a in pre) or any(a.substitute(binding) in state for a in op.pre_neg):
            continue
        if not all((binding.get(x, x) == binding.get(y, y)) == eq for x, y, eq in op.equalities):
            continue
        result += [(k, link_of(made.get(a), (name, args), a.predicate)) for a in pre if a.predicate in new]
        for a in op.delete:
            g = a.substitute(binding)
            state.discard(g)
            made.pop(g, None)
        for a in op.add:
            g = a.substitute(binding)
            state.add(g)
            if g.predicate in new:
                made[g] = (name, args)
    return result
