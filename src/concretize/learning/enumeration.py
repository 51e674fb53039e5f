"""Every canonical model, each once, in a fixed order, without remembering the ones seen (BF).

Brute force tests every model of a cost level before the next. Materialising a level
(and a set of every model seen, to drop the copies) takes memory that grows with the
level: six million models at cost 3 in Rovers. This module generates the children of
a model instead, in the style of orderly generation: every canonical model (SPEC 3)
has exactly one *parent*, and a model's children are the models whose parent it is,
so a depth-first walk meets every model of a cost exactly once, holding only its path.

Raw edits. For each arity a, the *universe* U_a is the sorted list of every edit
(operator, list, binding) whose binding has a terms of the operator (parameters or
constants); an edit is named by its index in U_a, so index order is tuple order. A
set of edits of arity a is *genuine* when no two columns are equal in every edit and
no column is the same constant in every edit (otherwise SPEC 3(d) merges it into a
lower arity). A genuine set S is the *representative* of its predicate when no column
permutation gives a smaller sorted index tuple: then (a, S) is exactly the canonical
key `modelspace.canonical_predicate` computes (SPEC 3(b)).

The parent. A model's predicates are sorted (`canonical_model`); its parent drops the
last edit of the representative of its largest predicate (dropping the predicate if
that was its only edit), canonically. Conversely the children of a model Q extend one
predicate X of Q by an edit e after the last edit of one *raw form* R of X (the edits
of X with their columns mapped onto a arguments, each of X's columns used at least
once, any others bound to one constant throughout), keeping R + e when it is a
genuine representative whose predicate is at least every other predicate of Q; or
they add a new predicate of one edit that is at least every predicate of Q. A child
C comes from exactly one (Q, X, R, e): R + e is the representative of C's largest
predicate, R the representative minus its last edit, which is a raw form of its own
canonical predicate X, and Q is C with X in place of that predicate.

This is every canonical model. The successors of BF before this module (one edit on a
predicate widened by duplicating columns, `successors.all_single_edits`) reach the same
models when the domain has no constants (every sub-model is then such a widening);
with constants they missed the models none of whose sub-models is one, e.g. (p ?x c)
in one operator and (p c ?y) in another.
"""

from __future__ import annotations

from collections.abc import Iterator
from itertools import permutations, product

from concretize.learning.modelspace import ModelKey, ModelSpace, PredicateKey, canonical_predicate

Raw = tuple[int, ...]  # sorted indices into the universe of one arity


class ModelEnumerator:
    """The canonical models of a model space by cost, with at most `max_predicates` predicates."""

    def __init__(self, space: ModelSpace, max_arity: int, max_predicates: int) -> None:
        self.space = space
        self.max_arity = max_arity
        self.max_predicates = max_predicates
        ops = range(len(space.domain.operators))
        self.universe = [sorted((op, part, b) for op in ops for part in range(3) for b in space.bindings(op, a))
                         for a in range(max_arity + 1)]  # fmt: skip
        self.index = [{e: i for i, e in enumerate(u)} for u in self.universe]
        # Per arity, every non-identity column permutation as an index map.
        self.perms = [
            [[self.index[a][(op, part, tuple(b[c] for c in p))] for op, part, b in self.universe[a]]
             for p in permutations(range(a)) if list(p) != list(range(a))]
            for a in range(max_arity + 1)
        ]  # fmt: skip
        self.singles = [(a, i) for a in range(max_arity + 1) for i in range(len(self.universe[a])) if self._fresh(a, i)]
        self._forms: dict[PredicateKey, list[tuple[int, Raw]]] = {}

    def _fresh(self, a: int, i: int) -> bool:
        """Whether edit i alone is a genuine representative: distinct parameters, in increasing order."""
        b = self.universe[a][i][2]
        return all(t >= 0 for t in b) and list(b) == sorted(set(b))

    # --- predicates --------------------------------------------------------

    def key(self, a: int, raw: Raw) -> PredicateKey:
        u = self.universe[a]
        return a, tuple(u[i] for i in raw)

    def genuine(self, a: int, raw: Raw) -> bool:
        """No column equal to another in every edit, none the same constant in every edit."""
        u = self.universe[a]
        bindings = [u[i][2] for i in raw]
        for c in range(a):
            first = bindings[0][c]
            if first < 0 and all(b[c] == first for b in bindings):
                return False
            for d in range(c):
                if all(b[c] == b[d] for b in bindings):
                    return False
        return True

    def representative(self, a: int, raw: Raw) -> bool:
        """No column permutation gives a smaller sorted index tuple."""
        return all(tuple(sorted(p[i] for i in raw)) >= raw for p in self.perms[a])

    def raw_forms(self, pred: PredicateKey) -> list[tuple[int, Raw]]:
        """Every (arity, raw form) of a canonical predicate, deduplicated, in a fixed order."""
        forms = self._forms.get(pred)
        if forms is None:
            arity, edits = pred
            consts = [-1 - j for j in range(len(self.space.constants))]
            seen: set[tuple[int, Raw]] = set()
            forms = []
            for a in range(arity, self.max_arity + 1):
                for cols in product([*range(arity), *consts], repeat=a):
                    if not set(range(arity)) <= set(cols):
                        continue
                    idx = self.index[a]
                    raw = tuple(
                        sorted(idx[(op, part, tuple(b[c] if c >= 0 else c for c in cols))] for op, part, b in edits)
                    )
                    if (a, raw) not in seen:
                        seen.add((a, raw))
                        forms.append((a, raw))
            if len(self._forms) < 100_000:
                self._forms[pred] = forms
        return forms

    # --- models ------------------------------------------------------------

    def children(self, model: ModelKey) -> Iterator[ModelKey]:
        """The models whose parent is `model`, in a fixed order."""
        for a, raw, rest in self._extensions(model):
            yield (*rest, self.key(a, raw))

    def _extensions(
        self, model: ModelKey, extend: bool = True, add: bool = True
    ) -> Iterator[tuple[int, Raw, ModelKey]]:
        """The children of `model` as (arity, representative of the extended or added predicate, the
        other predicates): those extending a predicate if `extend`, those adding one if `add`."""
        for j, pred in enumerate(model if extend else ()):
            if j and model[j - 1] == pred:
                continue  # one copy of each predicate
            rest = model[:j] + model[j + 1 :]
            floor = rest[-1] if rest else None
            for a, raw in self.raw_forms(pred):
                for e in range(raw[-1] + 1, len(self.universe[a])):
                    child = (*raw, e)
                    if not (self.genuine(a, child) and self.representative(a, child)):
                        continue
                    if floor is None or self.key(a, child) >= floor:
                        yield a, child, rest
        if add and len(model) < self.max_predicates:
            top = model[-1] if model else None
            for a, i in self.singles:
                if top is None or self.key(a, (i,)) >= top:
                    yield a, (i,), model

    def judge_children(
        self, model: ModelKey, live: set[tuple[int, Raw]], predicates: int | None, limit: int | None = None
    ) -> tuple[int, list[ModelKey], bool]:
        """Count the children of `model` that have `predicates` predicates (None: any), at most
        `limit` of them: (the count, the counted children whose (arity, raw form) is in `live`,
        whether a child was left uncounted)."""
        count = 0
        chosen = []
        extend = predicates is None or predicates == len(model)
        add = predicates is None or predicates == len(model) + 1
        for a, raw, rest in self._extensions(model, extend, add):
            if count == limit:
                return count, chosen, True
            count += 1
            if (a, raw) in live:
                chosen.append((*rest, self.key(a, raw)))
        return count, chosen, False

    def level(self, cost: int, min_predicates: int = 0) -> Iterator[ModelKey]:
        """Every canonical model of `cost` edits with at least `min_predicates` predicates, each once."""
        yield from self._walk((), cost, min_predicates)

    def _walk(self, model: ModelKey, left: int, min_predicates: int) -> Iterator[ModelKey]:
        if len(model) + left < min_predicates:
            return  # each edit adds at most one predicate
        if left == 0:
            yield model
            return
        for child in self.children(model):
            yield from self._walk(child, left - 1, min_predicates)

    def live_set(self, model: ModelKey, candidates) -> set[tuple[int, Raw]]:
        """How `judge_children` names those of `candidates` that are children of `model`: (arity, raw form)."""
        live = set()
        for c in candidates:
            if c and parent(c) == model:
                a, edits = c[-1]
                live.add((a, tuple(self.index[a][e] for e in edits)))
        return live


def parent(model: ModelKey) -> ModelKey:
    """The parent of a non-empty canonical model (see the module's docstring)."""
    *rest, (arity, edits) = model
    if len(edits) == 1:
        return tuple(rest)
    return tuple(sorted([*rest, canonical_predicate(arity, edits[:-1])]))
