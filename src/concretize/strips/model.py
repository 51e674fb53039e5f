"""Lifted typed-STRIPS models: immutable, hashable, cheap to extend by one atom.

A `Domain` is the planning model M = <O, R> of the paper: operators over typed
parameters with precondition / add / delete lists of atoms. Everything here is a
frozen dataclass of tuples, so models can be dictionary keys, and `with_atom`
builds the successor model of a model-space edit by replacing one operator.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import IntEnum
from functools import cached_property

OBJECT = "object"
EQUALS = "="  # an `Atom("=", (x, y))` edit stands for the equality (or, in the NEG list, inequality) of two terms


class Part(IntEnum):
    """One list of an operator: its precondition, add or delete list, or its negative precondition.

    As an int it is the list's place in model-space keys; `label` is its name in text
    (diffs, manifests): `pre`, `add`, `del`, `neg`. The model space of the search edits
    the first three (`EDITED`), and negative preconditions too where the domain declares
    `:negative-preconditions` (`edited_parts`); safe completions (learning/completion.py)
    add them as well.
    """

    PRE = 0
    ADD = 1
    DEL = 2
    NEG = 3

    @property
    def label(self) -> str:
        return ("pre", "add", "del", "neg")[self]

    def describe(self, operator: str, atom: Atom) -> str:
        """The edit in a diff's words, e.g. `pre(stack): (pred_1 ?i2)`, `pre(pick): (not (pred_1 ?b))`."""
        if self == Part.NEG:
            return f"pre({operator}): (not {atom})"
        return f"{self.label}({operator}): {atom}"


EDITED = (Part.PRE, Part.ADD, Part.DEL)  # the lists the model space edits in every domain
NEGATIVE = ":negative-preconditions"


def allows_negative(requirements: frozenset[str]) -> bool:
    """Whether a domain with these requirements may have negative preconditions (`:adl` implies them)."""
    return NEGATIVE in requirements or ":adl" in requirements


def edited_parts(requirements: frozenset[str]) -> tuple[Part, ...]:
    """The lists the model space edits: `EDITED`, and `Part.NEG` where negative preconditions are allowed."""
    return (*EDITED, Part.NEG) if allows_negative(requirements) else EDITED


@dataclass(frozen=True, slots=True, order=True)
class Atom:
    """A predicate applied to terms: variables (`?x`) or object / constant names."""

    predicate: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"({' '.join((self.predicate, *self.args))})"

    def substitute(self, binding: dict[str, str]) -> Atom:
        """The atom with every variable replaced by its value in `binding`."""
        return Atom(self.predicate, tuple(binding.get(a, a) for a in self.args))


@dataclass(frozen=True, slots=True)
class TypedName:
    """A parameter, object or constant with its type (a tuple for `either`)."""

    name: str
    types: tuple[str, ...] = (OBJECT,)

    @property
    def type_str(self) -> str:
        if len(self.types) == 1:
            return self.types[0]
        return f"(either {' '.join(self.types)})"

    def __str__(self) -> str:
        return f"{self.name} - {self.type_str}"


@dataclass(frozen=True, slots=True)
class PredicateDef:
    """A declared predicate (or function) with its typed arguments."""

    name: str
    parameters: tuple[TypedName, ...] = ()

    @property
    def arity(self) -> int:
        return len(self.parameters)

    def __str__(self) -> str:
        return f"({' '.join((self.name, *map(str, self.parameters)))})"


@dataclass(frozen=True)
class TypeHierarchy:
    """Declared types with their parents; `object` is the root."""

    parents: tuple[tuple[str, str], ...] = ()

    @cached_property
    def _parent(self) -> dict[str, str]:
        return dict(self.parents)

    @cached_property
    def names(self) -> frozenset[str]:
        return frozenset({OBJECT, *self._parent, *self._parent.values()})

    def parent(self, type_name: str) -> str | None:
        return self._parent.get(type_name, None if type_name == OBJECT else OBJECT)

    def ancestors(self, type_name: str) -> tuple[str, ...]:
        """`type_name` followed by its supertypes up to `object`."""
        chain = [type_name]
        seen = {type_name}
        current = self.parent(type_name)
        while current is not None and current not in seen:
            chain.append(current)
            seen.add(current)
            current = self.parent(current)
        if chain[-1] != OBJECT:
            chain.append(OBJECT)
        return tuple(chain)

    def is_subtype(self, sub: str, sup: str) -> bool:
        return sup in self.ancestors(sub)

    def fits(self, types: tuple[str, ...], target: tuple[str, ...]) -> bool:
        """Whether every type in `types` is a subtype of some type in `target`."""
        return all(any(self.is_subtype(t, s) for s in target) for t in types)

    def covering_type(self, types: set[str] | frozenset[str]) -> str:
        """The most specific declared type that has every type in `types` below it."""
        common: list[str] | None = None
        for t in types:
            chain = list(self.ancestors(t))
            common = chain if common is None else [a for a in common if a in chain]
        return common[0] if common else OBJECT

    @cached_property
    def children(self) -> dict[str, tuple[str, ...]]:
        kids: dict[str, list[str]] = {}
        for child, parent in self.parents:
            kids.setdefault(parent, []).append(child)
        return {k: tuple(sorted(v)) for k, v in kids.items()}


@dataclass(frozen=True, slots=True)
class Operator:
    """An action schema. `cost` is an int or a static function atom (IPC action costs)."""

    name: str
    parameters: tuple[TypedName, ...] = ()
    pre: tuple[Atom, ...] = ()
    pre_neg: tuple[Atom, ...] = ()
    equalities: tuple[tuple[str, str, bool], ...] = ()  # (term, term, must_be_equal)
    add: tuple[Atom, ...] = ()
    delete: tuple[Atom, ...] = ()
    cost: int | Atom = 1

    def atoms(self, part: Part) -> tuple[Atom, ...]:
        """The positive precondition, add, delete or negative precondition list."""
        return (self.pre, self.add, self.delete, self.pre_neg)[part]

    def with_atom(self, part: Part, atom: Atom) -> Operator:
        """This operator with `atom` added to its precondition / add / delete / negative precondition list
        (an `EQUALS` atom in PRE or NEG: the equality or inequality of its two terms)."""
        if atom.predicate == EQUALS and part in (Part.PRE, Part.NEG):
            equality = (*atom.args, part == Part.PRE)
            return self if equality in self.equalities else replace(self, equalities=(*self.equalities, equality))
        if atom in self.atoms(part):
            return self
        if part == Part.PRE:
            return replace(self, pre=(*self.pre, atom))
        if part == Part.ADD:
            return replace(self, add=(*self.add, atom))
        if part == Part.NEG:
            return replace(self, pre_neg=(*self.pre_neg, atom))
        return replace(self, delete=(*self.delete, atom))

    def without_predicates(self, names: frozenset[str]) -> Operator:
        return replace(
            self,
            pre=tuple(a for a in self.pre if a.predicate not in names),
            pre_neg=tuple(a for a in self.pre_neg if a.predicate not in names),
            add=tuple(a for a in self.add if a.predicate not in names),
            delete=tuple(a for a in self.delete if a.predicate not in names),
        )

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)


@dataclass(frozen=True)
class Domain:
    """A typed STRIPS domain with optional negative preconditions, equality and costs."""

    name: str
    requirements: frozenset[str] = frozenset({":strips", ":typing"})
    types: TypeHierarchy = field(default_factory=TypeHierarchy)
    constants: tuple[TypedName, ...] = ()
    predicates: tuple[PredicateDef, ...] = ()
    functions: tuple[PredicateDef, ...] = ()
    operators: tuple[Operator, ...] = ()

    @cached_property
    def _operator_index(self) -> dict[str, int]:
        return {op.name: i for i, op in enumerate(self.operators)}

    @cached_property
    def _predicate_index(self) -> dict[str, PredicateDef]:
        return {p.name: p for p in self.predicates}

    def operator(self, name: str) -> Operator:
        return self.operators[self._operator_index[name]]

    def has_operator(self, name: str) -> bool:
        return name in self._operator_index

    def predicate(self, name: str) -> PredicateDef:
        return self._predicate_index[name]

    def has_predicate(self, name: str) -> bool:
        return name in self._predicate_index

    @property
    def has_action_costs(self) -> bool:
        return ":action-costs" in self.requirements

    def with_predicate(self, pred: PredicateDef) -> Domain:
        """This domain with one more declared predicate."""
        return replace(self, predicates=(*self.predicates, pred))

    def with_atom(self, operator: str, part: Part, atom: Atom) -> Domain:
        """This domain with `atom` added to one list of one operator (a model-space edit)."""
        i = self._operator_index[operator]
        new_op = self.operators[i].with_atom(part, atom)
        ops = (*self.operators[:i], new_op, *self.operators[i + 1 :])
        return replace(self, operators=ops)

    def without_predicates(self, names: frozenset[str]) -> Domain:
        """The projection M~ of the paper: the predicates gone from every list."""
        return replace(
            self,
            predicates=tuple(p for p in self.predicates if p.name not in names),
            operators=tuple(op.without_predicates(names) for op in self.operators),
        )

    def objects_by_type(self, objects: tuple[TypedName, ...]) -> dict[str, tuple[str, ...]]:
        """For every declared type, the names (constants first) of the objects of that type."""
        result: dict[str, dict[str, None]] = {t: {} for t in self.types.names}
        for obj in (*self.constants, *objects):
            covered: set[str] = set()
            for t in obj.types:
                covered.update(self.types.ancestors(t))
            for t in covered:
                result.setdefault(t, {})[obj.name] = None
        return {t: tuple(v) for t, v in result.items()}


@dataclass(frozen=True)
class Problem:
    """A planning problem: objects, initial state, goal literals, optional cost metric."""

    name: str
    domain_name: str
    objects: tuple[TypedName, ...] = ()
    init: frozenset[Atom] = frozenset()
    goal: tuple[Atom, ...] = ()
    goal_neg: tuple[Atom, ...] = ()
    numeric_init: tuple[tuple[Atom, int], ...] = ()  # cost function values, exact integers
    metric: bool = False
    file: str | None = field(default=None, compare=False)  # the file it was read from, for errors

    def with_init(self, atoms: frozenset[Atom]) -> Problem:
        return replace(self, init=atoms)

    def without_predicates(self, names: frozenset[str]) -> Problem:
        """The projected problem: removed predicates dropped from the initial state."""
        return replace(self, init=frozenset(a for a in self.init if a.predicate not in names))
