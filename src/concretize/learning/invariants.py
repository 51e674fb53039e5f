"""Invariants the demonstrations never broke: a state no trace showed is a state to avoid.

The safe completion of a candidate (learning/completion.py) keeps them beside its edits,
and robust planning (robust/worlds.py) counts a run that breaks one as a failure in the
completion's worlds.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from concretize.strips.model import Atom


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
        return cls(entry["predicate"], entry["per"])
