"""A candidate model against the true model M*: which invented predicate is which missing one, the
edits matched, missing and extra, and the syntactic precision and recall of each list.

M* must be M~ plus predicates (the projection of docs/spec.md §1 read backwards): the same
operators with the same parameters, and M~'s atoms in the same lists. An *edit* of a model is
an atom of a predicate M~ lacks in one list of one operator (`pre`, `not-pre` for a negative
precondition, which the model space never adds, `add`, `del`). An *alignment* maps each
invented predicate to a missing predicate of the same arity with an argument order under which
they share an edit, or to nothing; it is chosen to match the most edits (ties: the first in the order of the missing
predicates and of the permutations). The verdict: `equal` (no edit missing or extra),
`sub-model` (only missing edits: every edit of the candidate is one of M*'s), `super-model`
(only extra edits) or `other`. Precision and recall are those action-model-learning papers
report per list, over the edits only (M~'s own atoms are the same in both): matched over
the candidate's edits in the list, matched over M*'s; None where the denominator is 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import permutations, product

from concretize.errors import InputError
from concretize.strips.model import Atom, Domain

LISTS = ("pre", "not-pre", "add", "del")
SCORED = {"pre": ("pre", "not-pre"), "add": ("add",), "del": ("del",)}
VERDICTS = ("equal", "sub-model", "super-model", "other")


@dataclass(frozen=True, order=True)
class ModelEdit:
    """An atom of a predicate M~ lacks, in one list of one operator."""

    operator: str
    part: str
    atom: Atom

    def __str__(self) -> str:
        return f"{self.part}({self.operator}): {self.atom}"


@dataclass(frozen=True)
class Aligned:
    """An invented predicate taken as a missing one: `order[i]` is the invented argument at M*'s position i."""

    predicate: str
    order: tuple[int, ...]


    def describe(self, invented: str) -> str:
        """`pred_1 = on`, or with the arguments reordered `pred_1 = on (arguments 2 1)`."""
        text = f"{invented} = {self.predicate}"
        if self.order != tuple(range(len(self.order))):
            text += f" (arguments {' '.join(str(i + 1) for i in self.order)})"
        return text


@dataclass(frozen=True)
class Score:
    """One list's edits: matched, the candidate's, M*'s; precision and recall (None: nothing to divide by)."""

    matched: int
    candidate: int
    true: int

    @property
    def precision(self) -> float | None:
        return self.matched / self.candidate if self.candidate else None

    @property
    def recall(self) -> float | None:
        return self.matched / self.true if self.true else None

    def to_json(self) -> dict:
        return {**vars(self), "precision": self.precision, "recall": self.recall}


@dataclass(frozen=True)
class Comparison:
    """A candidate against M*: the alignment, the edits (in M*'s names where aligned) and the verdict."""

    alignment: dict[str, Aligned | None]  # invented predicate -> the missing one it is taken as
    matched: tuple[ModelEdit, ...]
    missing: tuple[ModelEdit, ...]  # M*'s edits the candidate lacks
    extra: tuple[ModelEdit, ...]  # the candidate's edits M* lacks, in the candidate's own names
    scores: dict[str, Score]  # pre (with not-pre), add, del

    @property
    def verdict(self) -> str:
        if not self.missing and not self.extra:
            return "equal"
        if not self.extra:
            return "sub-model"
        if not self.missing:
            return "super-model"
        return "other"

    @property
    def overall(self) -> Score:
        return Score(len(self.matched), len(self.matched) + len(self.extra), len(self.matched) + len(self.missing))

    def to_json(self) -> dict:
        return {
            "verdict": self.verdict,
            "alignment": {
                name: None if a is None else {"predicate": a.predicate, "order": list(a.order)}
                for name, a in self.alignment.items()
            },
            "matched": [str(e) for e in self.matched],
            "missing": [str(e) for e in self.missing],
            "extra": [str(e) for e in self.extra],
            "scores": {part: s.to_json() for part, s in self.scores.items()} | {"all": self.overall.to_json()},
        }


def model_edits(domain: Domain, incomplete: Domain) -> tuple[set[ModelEdit], dict[str, int]]:
    """The edits of `domain` against M~ and the arity of each predicate M~ lacks; an `InputError` if
    `domain` is not M~ plus predicates."""
    new = {p.name: p.arity for p in domain.predicates if not incomplete.has_predicate(p.name)}
    ops = {op.name: op for op in domain.operators}
    names, base_names = set(ops), {op.name for op in incomplete.operators}
    if names != base_names:
        raise InputError(
            f"domain '{domain.name}' is not the incomplete model '{incomplete.name}' plus predicates: "
            f"actions only in it: {', '.join(sorted(names - base_names)) or 'none'}; "
            f"only in M~: {', '.join(sorted(base_names - names)) or 'none'}"
        )
    edits = set()
    for base in incomplete.operators:
        op = ops[base.name]
        if op.without_predicates(frozenset(new)) != base:
            raise InputError(
                f"domain '{domain.name}' is not the incomplete model '{incomplete.name}' plus predicates: "
                f"action '{op.name}' differs in more than the predicates M~ lacks"
            )
        for part, atoms in zip(LISTS, (op.pre, op.pre_neg, op.add, op.delete), strict=True):
            edits.update(ModelEdit(op.name, part, a) for a in atoms if a.predicate in new)
    return edits, new


def compare_models(true_domain: Domain, incomplete: Domain, candidate: Domain) -> Comparison:
    """`candidate` (M~ plus invented predicates) against `true_domain` (M*), both over `incomplete` (M~)."""
    true_edits, missing_arity = model_edits(true_domain, incomplete)
    cand_edits, invented_arity = model_edits(candidate, incomplete)
    invented = sorted(invented_arity)
    missing = sorted(missing_arity)
    best: dict[tuple[str, str], tuple[int, Aligned]] = {}  # (invented, missing) -> (matches, alignment)
    for c, t in product(invented, missing):
        if invented_arity[c] != missing_arity[t]:
            continue
        for order in permutations(range(missing_arity[t])):
            n = len({_renamed(e, c, t, order) for e in cand_edits if e.atom.predicate == c} & true_edits)
            if n and ((c, t) not in best or n > best[(c, t)][0]):
                best[(c, t)] = (n, Aligned(t, order))
    alignment = _best_assignment(invented, missing, best)
    renamed = set()
    extra = set()
    for e in cand_edits:
        a = alignment[e.atom.predicate]
        mapped = None if a is None else _renamed(e, e.atom.predicate, a.predicate, a.order)
        if mapped is not None and mapped in true_edits:
            renamed.add(mapped)
        else:
            extra.add(e)
    missed = true_edits - renamed
    scores = {
        label: Score(
            sum(1 for e in renamed if e.part in parts),
            sum(1 for e in cand_edits if e.part in parts),
            sum(1 for e in true_edits if e.part in parts),
        )
        for label, parts in SCORED.items()
    }
    return Comparison(alignment, tuple(sorted(renamed)), tuple(sorted(missed)), tuple(sorted(extra)), scores)


def _renamed(edit: ModelEdit, invented: str, missing: str, order: tuple[int, ...]) -> ModelEdit:
    args = edit.atom.args
    return ModelEdit(edit.operator, edit.part, Atom(missing, tuple(args[i] for i in order)))


def _best_assignment(
    invented: list[str], missing: list[str], best: dict[tuple[str, str], tuple[int, Aligned]]
) -> dict[str, Aligned | None]:
    """The injective map of invented to missing predicates (or to nothing) that matches the most edits."""
    top: tuple[int, dict[str, Aligned | None]] = (-1, {})
    for choice in product([*missing, None], repeat=len(invented)):
        taken = [t for t in choice if t is not None]
        if len(taken) != len(set(taken)):
            continue
        if any(t is not None and (c, t) not in best for c, t in zip(invented, choice, strict=True)):
            continue
        n = sum(best[(c, t)][0] for c, t in zip(invented, choice, strict=True) if t is not None)
        if n > top[0]:
            top = (n, {c: None if t is None else best[(c, t)][1] for c, t in zip(invented, choice, strict=True)})
    return top[1]


def compare_candidates(true_domain: Domain, candidates) -> list[Comparison]:
    """Every candidate of a `CandidateSet` against M*, in the set's order."""
    return [compare_models(true_domain, candidates.incomplete, c.domain) for c in candidates.candidates]
