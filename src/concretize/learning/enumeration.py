"""Every canonical model, each once, in a fixed order, without remembering the ones seen (BF).

Brute force tests every model of a cost level before the next. Materialising a level
(and a set of every model seen, to drop the copies) takes memory that grows with the
level: six million models at cost 3 in Rovers. This module generates the children of
a model instead, in the style of orderly generation: every canonical model (docs/spec.md §3)
has exactly one *parent*, and a model's children are the models whose parent it is,
so a depth-first walk meets every model of a cost exactly once, holding only its path.

Raw edits. For each arity a, the *universe* U_a is the sorted list of every edit
(operator, list, binding) whose binding has a terms of the operator (parameters or
constants); an edit is named by its index in U_a, so index order is tuple order. A
set of edits of arity a is *genuine* when no two columns are equal in every edit and
no column is the same constant in every edit (otherwise docs/spec.md §3(d) merges it into a
lower arity). A genuine set S is the *representative* of its predicate when no column
permutation gives a smaller sorted index tuple: then (a, S) is exactly the canonical
key `modelspace.canonical_predicate` computes (docs/spec.md §3(b)).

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

Contradictory models (an atom and its negation required by one operator, modelspace.py)
are not models: an edit whose twin (the same binding in the other precondition list) is
in the raw form is no child. Widening maps twins to twins and nothing else to them, so
this is the same test on the canonical key, and a model's parent is never contradictory
when the model is not: the walk still meets every model.

This is every canonical model. The successors of BF before this module (one edit on a
predicate widened by duplicating columns, `repairs.all_single_edits`) reach the same
models when the domain has no constants (every sub-model is then such a widening);
with constants they missed the models none of whose sub-models is one, e.g. (p ?x c)
in one operator and (p c ?y) in another.
"""

from __future__ import annotations

from collections.abc import Iterator
from itertools import permutations, product

from concretize.learning.modelspace import ModelKey, ModelSpace, PredicateKey, canonical_predicate, pair_bit, twin

Raw = tuple[int, ...]  # sorted indices into the universe of one arity


class ModelEnumerator:
    """The canonical models of a model space by cost, with at most `max_predicates` predicates."""

    def __init__(self, space: ModelSpace, max_arity: int, max_predicates: int) -> None:
        self.space = space
        self.max_arity = max_arity
        self.max_predicates = max_predicates
        ops = range(len(space.domain.operators))
        self.universe = [sorted((op, part, b) for op in ops for part in space.parts for b in space.bindings(op, a))
                         for a in range(max_arity + 1)]  # fmt: skip
        self.index = [{e: i for i, e in enumerate(u)} for u in self.universe]
        # Per arity and edit: the index of its twin (the contradicting precondition), or -1.
        self.twins = [[idx.get(twin(e), -1) for e in u] for u, idx in zip(self.universe, self.index, strict=True)]
        # Per arity, every non-identity column permutation as an index map.
        self.perms = [
            [[self.index[a][(op, part, tuple(b[c] for c in p))] for op, part, b in self.universe[a]]
             for p in permutations(range(a)) if list(p) != list(range(a))]
            for a in range(max_arity + 1)
        ]  # fmt: skip
        self.singles = [(a, i) for a in range(max_arity + 1) for i in range(len(self.universe[a])) if self._fresh(a, i)]
        # Per arity and edit: the column pairs its binding makes equal, as a bit mask (for `_after`).
        pairs = [[(c, d) for d in range(a) for c in range(d)] for a in range(max_arity + 1)]
        self.equal_pairs = [
            [sum(1 << k for k, (c, d) in enumerate(pairs[a]) if b[c] == b[d]) for _, _, b in self.universe[a]]
            for a in range(max_arity + 1)
        ]
        self._forms: dict[PredicateKey, list[tuple[int, Raw]]] = {}

    def _fresh(self, a: int, i: int) -> bool:
        """Whether edit i alone is a genuine representative: distinct parameters, in increasing order."""
        b = self.universe[a][i][2]
        return all(t >= 0 for t in b) and list(b) == sorted(set(b))

    # --- predicates --------------------------------------------------------

    def key(self, a: int, raw: Raw) -> PredicateKey:
        u = self.universe[a]
        return a, tuple(u[i] for i in raw)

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
        for child, _ in self.extensions(model):
            yield child

    def extensions(self, model: ModelKey, predicates: int | None = None) -> Iterator[tuple[ModelKey, int]]:
        """The children of `model` (with `predicates` predicates if given), each with the
        (operator, list) pair of the edit it adds as a one-bit mask (`modelspace.pair_bit`)."""
        extend = predicates is None or predicates == len(model)
        add = predicates is None or predicates == len(model) + 1
        u = self.universe
        for a, raw, rest in self._extensions(model, extend, add):
            op, part, _ = u[a][raw[-1]]
            yield (*rest, self.key(a, raw)), pair_bit(op, part)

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
                low = None
                if floor is not None:
                    if floor[0] > a:
                        continue
                    if floor[0] == a:
                        low = tuple(self.index[a][e] for e in floor[1])
                for e in self._after(a, raw):
                    child = (*raw, e)
                    if low is None or child >= low:  # index order is edit order: the key is at least the floor
                        yield a, child, rest
        if add and len(model) < self.max_predicates:
            top = model[-1] if model else None
            for a, i in self.singles:
                if top is None or self.key(a, (i,)) >= top:
                    yield a, (i,), model

    def _after(self, a: int, raw: Raw) -> Iterator[int]:
        """The edits e after raw's last for which raw + e is a genuine representative.

        Decided from a few comparisons per column permutation p instead of sorting p(raw + e):
        with T = sorted p(raw) and i the first index where T and raw differ, p(raw + e) sorts
        at least as high as raw + e iff x = p(e) lands after T[i-1] and then either before
        T[i] and above raw[i], or after T[i] with T[i] > raw[i] (if T = raw: iff x lands last
        and x >= e).
        """
        u = self.universe[a]
        equal = self.equal_pairs[a]
        same = -1
        for i in raw:
            same &= equal[i]  # the column pairs equal in every edit of raw
        bindings = [u[i][2] for i in raw]
        constant = [
            (c, bindings[0][c])
            for c in range(a)
            if bindings[0][c] < 0 and all(b[c] == bindings[0][c] for b in bindings)
        ]
        tests = []
        for p in self.perms[a]:
            t = sorted(p[i] for i in raw)
            first = next((k for k in range(len(raw)) if t[k] != raw[k]), len(raw))
            tests.append((p, t, first))
        m = len(raw)
        twins = self.twins[a]
        present = set(raw)
        for e in range(raw[-1] + 1, len(u)):
            if same & equal[e] or any(u[e][2][c] == v for c, v in constant) or twins[e] in present:
                continue
            for p, t, i in tests:
                x = p[e]
                if i == m:
                    if x < t[-1] or x < e:
                        break
                elif i and x < t[i - 1]:
                    break
                elif x < t[i]:
                    if x < raw[i] or (x == raw[i] and tuple(sorted([*t, x])) < (*raw, e)):
                        break
                elif t[i] < raw[i]:
                    break
            else:
                yield e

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


def parent(model: ModelKey) -> ModelKey:
    """The parent of a non-empty canonical model (see the module's docstring)."""
    *rest, (arity, edits) = model
    if len(edits) == 1:
        return tuple(rest)
    return tuple(sorted([*rest, canonical_predicate(arity, edits[:-1])]))
