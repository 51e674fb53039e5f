"""How many canonical models a model space has at each cost, without listing them (BF's count).

BF judges every canonical model of a cost level; most are refuted in bulk by the repair
argument (docs/search.md, "Brute force by refutation"), so the level's size is counted
here rather than by walking it. The count depends on the model space alone, not on the
traces.

A canonical predicate of arity a with j edits is an orbit, under the permutations of
its a columns, of *genuine* j-sets of edits of arity a (no two columns equal in every
edit, no column the same constant in every edit: docs/spec.md §3(b, d), `enumeration.py`).
Burnside's lemma counts orbits as the average number of sets a permutation fixes; a
fixed set is a union of the permutation's cycles on the edits, so those of each size
are the coefficients of a product of (1 + x^len(cycle)). Genuine sets are counted by
inclusion-exclusion over the *events* "columns c and d are equal in every edit" and
"column c is constant k in every edit": the sets in which every event of a set T holds
are the subsets of the edits satisfying T. A set holding both an edit and its *twin* (the
same binding in the other precondition list: a contradiction, not a model, modelspace.py)
is not counted: a permutation maps twins to twins, so the cycles come in twin pairs of one
length and one event mask, of which a fixed set takes at most one, 1 + 2x^len. A model is a multiset of canonical
predicates (its cost the sum of theirs), counted by the cycle index of the symmetric
group (Newton's identity for complete homogeneous polynomials).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from math import comb, factorial

from concretize.learning.modelspace import twin

Poly = list[int]  # coefficients by degree, truncated at the largest cost asked for


def _mul(p: Poly, q: Poly) -> Poly:
    out = [0] * len(p)
    for i, a in enumerate(p):
        if a:
            for j in range(len(p) - i):
                out[i + j] += a * q[j]
    return out


def _cycles_poly(size: int, count: int, top: int, ways: int = 1) -> Poly:
    """(1 + ways x^size)^count, truncated at degree `top` (ways 2: a pair of twin cycles, at most one taken)."""
    out = [0] * (top + 1)
    for i in range(min(count, top // size) + 1):
        out[i * size] = comb(count, i) * ways**i
    return out


def _nothing() -> None:
    pass


def predicate_counts(
    universe: list, perms: list[list[int]], n_constants: int, arity: int, top: int, check: Callable[[], None] = _nothing
) -> Poly:
    """The number of canonical predicates of `arity` with j edits, j = 0 .. top.

    `universe`: the edits (operator, list, binding) of this arity; `perms`: every
    non-identity column permutation as a map on their indices (`ModelEnumerator`).
    """
    pairs = [(c, d) for d in range(arity) for c in range(d)]
    events = [("eq", c, d) for c, d in pairs] + [("const", c, -1 - k) for c in range(arity) for k in range(n_constants)]

    def holds(binding: tuple[int, ...], event) -> bool:
        kind, c, d = event
        return binding[c] == binding[d] if kind == "eq" else binding[c] == d

    masks = [sum(1 << i for i, ev in enumerate(events) if holds(b, ev)) for _, _, b in universe]
    index = {e: i for i, e in enumerate(universe)}
    twins = [index.get(twin(e), -1) for e in universe]
    total = [0] * (top + 1)
    for perm in [list(range(len(universe))), *perms]:
        check()
        # The permutation's cycles on the edits, grouped by (events every member satisfies, length, 1 for a
        # single cycle or 2 for a twin pair of cycles).
        groups: Counter[tuple[int, int, int]] = Counter()
        seen = [False] * len(universe)
        for start in range(len(universe)):
            if seen[start]:
                continue
            mask, length, i = -1, 0, start
            while not seen[i]:
                seen[i] = True
                mask &= masks[i]
                length += 1
                i = perm[i]
            ways = 1
            if twins[start] >= 0:  # its twin's cycle: the same length and events (twins share the binding)
                ways, i = 2, twins[start]
                while not seen[i]:
                    seen[i] = True
                    i = perm[i]
            groups[(mask, length, ways)] += 1
        for k, v in enumerate(_signed_fixed_sets(list(groups.items()), len(events), top, check)):
            total[k] += v
    order = factorial(arity)
    assert all(t % order == 0 for t in total[1:]), "Burnside's average must be whole"
    return [0, *(t // order for t in total[1:])]


def _signed_fixed_sets(
    groups: list[tuple[tuple[int, int, int], int]], n_events: int, top: int, check: Callable[[], None] = _nothing
) -> Poly:
    """Sum over event sets T of (-1)^|T| times the fixed sets inside the cycles satisfying T.

    Event sets are grown one event at a time; once no cycle satisfies T, T and every larger
    set contribute only the empty set, which cancels out and is not counted (degree 0).
    """
    out = [0] * (top + 1)

    def visit(first: int, sign: int, live: list) -> None:
        check()
        poly = [1] + [0] * top
        for (_, length, ways), count in live:
            poly = _mul(poly, _cycles_poly(length, count, top, ways))
        for k in range(1, top + 1):
            out[k] += sign * poly[k]
        for e in range(first, n_events):
            bit = 1 << e
            narrower = [(g, n) for g, n in live if g[0] & bit]
            if narrower:
                visit(e + 1, -sign, narrower)

    visit(0, 1, groups)
    return out


def model_counts(per_cost: Poly, top: int, predicates: int, check: Callable[[], None] = _nothing) -> Poly:
    """The number of multisets of exactly `predicates` canonical predicates by total cost,
    given how many predicates there are of each cost (`per_cost[0]` is ignored)."""
    if predicates > top:  # every predicate costs at least one edit
        return [0] * (top + 1)
    p = [0, *per_cost[1 : top + 1]] + [0] * max(0, top + 1 - len(per_cost))
    power_sums = [[0] * (top + 1)]  # p_m(x) = sum_j p_j x^(j m)
    for m in range(1, predicates + 1):
        pm = [0] * (top + 1)
        for j in range(1, top // m + 1):
            pm[j * m] = p[j]
        power_sums.append(pm)
    h = [[1] + [0] * top]
    for n in range(1, predicates + 1):
        acc = [0] * (top + 1)
        for m in range(1, n + 1):
            check()
            for k, v in enumerate(_mul(power_sums[m], h[n - m])):
                acc[k] += v
        assert all(v % n == 0 for v in acc), "Newton's identity gives whole counts"
        h.append([v // n for v in acc])
    return h[predicates]


def level_sizes(enum, top: int, check: Callable[[], None] = _nothing) -> list[Poly]:
    """Per number of predicates n = 0 .. enum.max_predicates, the canonical models with exactly n
    predicates by cost 0 .. top (`enum`: a `ModelEnumerator`). `check` is called between the steps
    (it may raise to stop: the counts of huge bounds take long)."""
    per_cost = [0] * (top + 1)
    for a in range(enum.max_arity + 1):
        counts = predicate_counts(enum.universe[a], enum.perms[a], len(enum.space.constants), a, top, check)
        per_cost = [x + y for x, y in zip(per_cost, counts, strict=True)]
    return [model_counts(per_cost, top, n, check) for n in range(enum.max_predicates + 1)]
