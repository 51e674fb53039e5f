"""The model space of the paper (III.E): M~ plus new predicates and edits, in canonical form.

An edit puts a new predicate into the precondition, add or delete list of one
operator (or, where M~ declares `:negative-preconditions`, its negative precondition),
binding each of its arguments to a parameter of that operator (or a domain constant).
A model is a multiset of new predicates, each given by the set of its edits; its cost
is the number of edits. docs/spec.md §3's equivalences are built in, so that only
canonical forms exist:

(a) predicates carry no names here; they are numbered pred_1, pred_2, ... in
    canonical order only when a model is written out;
(b) the argument order of a predicate is the one that makes its sorted edit list
    smallest;
(c) argument types are not chosen but derived: each is the most specific declared
    type covering the parameters bound to it;
(d) arguments that are bound to the same parameter in every edit are merged (and so
    are arguments bound to the same constant in every edit, which no action can
    tell apart from a lower-arity predicate either).

A model that requires an atom and its negation in one operator (`(op, PRE, b)` and
`(op, NEG, b)`) is not a model: the operator can never apply, and every such pair on an
operator behaves alike (`contradictory`). None is generated, tested or counted.

Bindings are tuples of ints: `i >= 0` is the operator's i-th parameter and
`-1 - j` is the domain's j-th constant.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property
from itertools import combinations_with_replacement, permutations, product
from operator import itemgetter

from concretize.strips.model import EDITED, OBJECT, Atom, Domain, Part, PredicateDef, TypedName, edited_parts

Binding = tuple[int, ...]
EditKey = tuple[int, Part, Binding]  # (operator index, list, binding)
PredicateKey = tuple[int, tuple[EditKey, ...]]  # (arity, sorted edits)
ModelKey = tuple[PredicateKey, ...]  # sorted predicates


def pair_bit(op: int, part: int) -> int:
    """The (operator, list) pair as a one-bit mask: bit len(Part) * operator + list."""
    return 1 << (len(Part) * op + part)


def twin(edit: EditKey) -> EditKey | None:
    """The edit that contradicts `edit` (the same atom required and required false), if it is a precondition."""
    op, part, b = edit
    if part == Part.PRE:
        return op, Part.NEG, b
    if part == Part.NEG:
        return op, Part.PRE, b
    return None


def contradictory(edits) -> bool:
    """Whether some operator requires an atom of the predicate and its negation (the same binding)."""
    pres = {(op, b) for op, part, b in edits if part == Part.PRE}
    return any((op, b) in pres for op, part, b in edits if part == Part.NEG)


def canonical_predicate(arity: int, edits, genuine: bool = False) -> PredicateKey:
    """The canonical (arity, edits) of a predicate: merged columns, best argument order.

    `genuine`: the caller knows the edits are distinct and no column needs merging (an
    edit added to a canonical predicate without widening it), so only the order is sought.
    """
    if not genuine:
        edits = list(dict.fromkeys(edits))
        # (d): drop a column equal to an earlier one in every edit, or constant across edits.
        kept: list[int] = []
        for c in range(arity):
            duplicate = any(all(e[2][c] == e[2][k] for e in edits) for k in kept)
            first = edits[0][2][c]
            constant = first < 0 and all(e[2][c] == first for e in edits)
            if not duplicate and not constant:
                kept.append(c)
        if len(kept) < arity:
            edits = list(dict.fromkeys((op, part, tuple(b[c] for c in kept)) for op, part, b in edits))
            arity = len(kept)
    if arity <= 1:
        return arity, tuple(sorted(edits))
    # (b): the argument order giving the smallest sorted edit list.
    if arity == 2:
        straight = sorted(edits)
        swapped = sorted([(op, part, (b[1], b[0])) for op, part, b in edits])
        return 2, tuple(min(straight, swapped))
    # Only the orders whose smallest edit is the smallest of all can win: sort just those.
    picked = [[(op, part, pick(b)) for op, part, b in edits] for pick in _PICKS[arity]]
    least = min(min(p) for p in picked)
    return arity, tuple(min(sorted(p) for p in picked if min(p) == least))


_PICKS = {a: [itemgetter(*perm) for perm in permutations(range(a))] for a in range(2, 5)}


def canonical_model(predicates) -> ModelKey:
    return tuple(sorted(predicates))


def model_key(space: ModelSpace, domain: Domain, predicates: Iterable[str]) -> ModelKey:
    """The canonical key of `domain` in `space`: M~ plus the atoms of `predicates` in its operators.

    This reads a written model back (a candidate file, or M* with its removed predicates).
    """
    op_index = {op.name: i for i, op in enumerate(space.domain.operators)}
    constants = {c: -1 - j for j, c in enumerate(space.constants)}
    preds = []
    for name in sorted(predicates):
        edits = []
        for op in domain.operators:
            terms = {p: i for i, p in enumerate(op.parameter_names)} | constants
            for part in Part:
                edits += [
                    (op_index[op.name], part, tuple(terms[t] for t in a.args))
                    for a in op.atoms(part)
                    if a.predicate == name
                ]
        preds.append(canonical_predicate(domain.predicate(name).arity, edits))
    return canonical_model(preds)


def expansions(arity: int, max_arity: int) -> list[tuple[int, ...]]:
    """Ways to widen a predicate of `arity` by duplicating columns, as column maps.

    Each map lists, for every column of the wider predicate, the column of the
    original it copies; the identity comes first. A 0-ary predicate cannot widen.
    """
    maps: list[tuple[int, ...]] = [tuple(range(arity))]
    if arity == 0:
        return maps
    for wider in range(arity + 1, max_arity + 1):
        for extra in combinations_with_replacement(range(arity), wider - arity):
            maps.append((*range(arity), *extra))
    return maps


@dataclass(frozen=True)
class ModelSpace:
    """The edit vocabulary of an incomplete domain: operators, parameters, constants, arity bound."""

    domain: Domain
    max_arity: int = 2
    negative: bool = True  # negative preconditions are edits too, where M~ allows them (`learn --negative-edits`)

    @cached_property
    def constants(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.domain.constants)

    @cached_property
    def parts(self) -> tuple[Part, ...]:
        """The lists an edit may go into: pre, add, del, and neg where M~ allows negative preconditions (and
        `negative`)."""
        return edited_parts(self.domain.requirements) if self.negative else EDITED

    @cached_property
    def term_types(self) -> list[dict[int, tuple[str, ...]]]:
        """Per operator: binding term -> its declared types."""
        const_types = {-1 - j: c.types for j, c in enumerate(self.domain.constants)}
        return [{**{i: p.types for i, p in enumerate(op.parameters)}, **const_types} for op in self.domain.operators]

    @cached_property
    def terms(self) -> list[tuple[int, ...]]:
        """Per operator: every term an argument may be bound to."""
        return [
            (*range(len(op.parameters)), *(-1 - j for j in range(len(self.constants)))) for op in self.domain.operators
        ]

    def bindings(self, op: int, arity: int) -> list[Binding]:
        """All bindings of `arity` arguments to terms of operator `op`."""
        return list(product(self.terms[op], repeat=arity))

    def argument_types(self, pred: PredicateKey) -> tuple[str, ...]:
        """docs/spec.md §3(c): per argument, the most specific type covering every bound term."""
        arity, edits = pred
        result = []
        for c in range(arity):
            types: set[str] = set()
            for op, _, b in edits:
                types.update(self.term_types[op][b[c]])
            result.append(self.domain.types.covering_type(types) if types else OBJECT)
        return tuple(result)

    def term_name(self, op: int, term: int) -> str:
        if term >= 0:
            return self.domain.operators[op].parameters[term].name
        return self.constants[-1 - term]


def new_predicate_names(domain: Domain, count: int) -> list[str]:
    """`pred_1`, `pred_2`, ...: fresh names that clash with nothing in `domain`."""
    taken = {p.name for p in domain.predicates} | {f.name for f in domain.functions}
    taken |= {op.name for op in domain.operators}
    names, i = [], 1
    while len(names) < count:
        name = f"pred_{i}"
        if name not in taken:
            names.append(name)
        i += 1
    return names


@dataclass(frozen=True)
class CandidateModel:
    """A canonical model with the vocabulary to write it out."""

    space: ModelSpace
    key: ModelKey

    @property
    def cost(self) -> int:
        return sum(len(edits) for _, edits in self.key)

    @property
    def n_predicates(self) -> int:
        return len(self.key)

    @cached_property
    def names(self) -> list[str]:
        return new_predicate_names(self.space.domain, len(self.key))

    @cached_property
    def predicate_defs(self) -> list[PredicateDef]:
        defs = []
        for name, pred in zip(self.names, self.key, strict=True):
            types = self.space.argument_types(pred)
            defs.append(PredicateDef(name, tuple(TypedName(f"?a{i + 1}", (t,)) for i, t in enumerate(types))))
        return defs

    def edit_atoms(self) -> list[tuple[str, Part, Atom]]:
        """Every edit as (operator name, list, lifted atom)."""
        result = []
        ops = self.space.domain.operators
        for name, (_, edits) in zip(self.names, self.key, strict=True):
            for op, part, b in edits:
                atom = Atom(name, tuple(self.space.term_name(op, t) for t in b))
                result.append((ops[op].name, Part(part), atom))
        return result

    @cached_property
    def domain(self) -> Domain:
        """The model as a full domain: M~ with the new predicates and edits."""
        d = self.space.domain
        for p in self.predicate_defs:
            d = d.with_predicate(p)
        for op_name, part, atom in self.edit_atoms():
            d = d.with_atom(op_name, part, atom)
        return d

    def diff(self) -> list[str]:
        """Readable changes against M~, e.g. `+ pre(stack): (pred_1 ?i2)`."""
        lines = [f"+ predicate {p}" for p in self.predicate_defs]
        lines += [f"+ {part.label}({op}): {atom}" for op, part, atom in self.edit_atoms()]
        return lines
