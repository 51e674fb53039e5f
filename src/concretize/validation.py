"""Semantic checks the `pddl` package leaves out: names, arities, types, requirements.

Every failure is an `InputError` naming the file, the line (found by locating the
offending text in the lower-cased source) and the problem.
"""

from __future__ import annotations

import re

from concretize.errors import InputError, line_of
from concretize.model import OBJECT, Atom, Domain, Operator, Problem, TypedName


class _Locator:
    """Finds the line of a construct in the (lower-cased, comment-free) source."""

    def __init__(self, text: str, file: str) -> None:
        self.text, self.file = text, file

    def offset(self, pattern: str, start: int = 0) -> int:
        m = re.compile(pattern).search(self.text, start)
        return m.start() if m else -1

    def error(self, message: str, pattern: str | None = None, start: int = 0) -> InputError:
        pos = self.offset(pattern, start) if pattern else -1
        if pos < 0 and start > 0:
            pos = start
        return InputError(message, file=self.file, line=line_of(self.text, pos) if pos >= 0 else None)


def _atom_pattern(atom: Atom) -> str:
    return r"\(\s*" + re.escape(atom.predicate) + r"(?=[\s()])" + "".join(r"\s+" + re.escape(a) for a in atom.args)


def _check_types(domain: Domain, names: tuple[str, ...], what: str, loc: _Locator, pattern: str) -> None:
    for t in names:
        if t not in domain.types.names:
            raise loc.error(f"undeclared type '{t}' in {what}", pattern)


def _compatible(domain: Domain, given: tuple[str, ...], expected: tuple[str, ...]) -> bool:
    """Whether some given type meets some expected type (one is a subtype of the other)."""
    h = domain.types
    return any(h.is_subtype(g, e) or h.is_subtype(e, g) for g in given for e in expected)


def check_domain(domain: Domain, text: str, file: str) -> None:
    """Raise `InputError` on the first semantic problem of `domain`."""
    loc = _Locator(text, file)
    for child, parent in domain.types.parents:
        if parent not in domain.types.names:
            raise loc.error(f"type '{child}' has an undeclared parent type '{parent}'", r"\(\s*:types")
        if child in domain.types.ancestors(parent)[1:] or child == parent:
            raise loc.error(f"type '{child}' is its own ancestor (cyclic type hierarchy)", r"\(\s*:types")
    seen: set[str] = set()
    for c in domain.constants:
        _check_types(domain, c.types, f"constant '{c.name}'", loc, r"\(\s*:constants")
        seen.add(c.name)
    pred_names: set[str] = set()
    for p in domain.predicates:
        if p.name in pred_names:
            raise loc.error(f"predicate '{p.name}' is declared twice", r"\(\s*:predicates")
        pred_names.add(p.name)
        for arg in p.parameters:
            _check_types(domain, arg.types, f"predicate '{p.name}'", loc, r"\(\s*" + re.escape(p.name) + r"\b")
    op_names: set[str] = set()
    for op in domain.operators:
        if op.name in op_names:
            raise loc.error(f"action '{op.name}' is defined twice", r"\(\s*:action\s+" + re.escape(op.name))
        op_names.add(op.name)
        _check_operator(domain, op, loc)


def _check_operator(domain: Domain, op: Operator, loc: _Locator) -> None:
    start = max(loc.offset(r"\(\s*:action\s+" + re.escape(op.name) + r"(?=[\s()])"), 0)
    where = f"action '{op.name}'"
    params: dict[str, tuple[str, ...]] = {}
    for p in op.parameters:
        if p.name in params:
            raise loc.error(f"parameter {p.name} appears twice in {where}", None, start)
        _check_types(domain, p.types, f"parameter {p.name} of {where}", loc, r":parameters")
        params[p.name] = p.types
    consts = {c.name: c.types for c in domain.constants}

    def term_types(term: str, context: str, pattern: str) -> tuple[str, ...]:
        if term.startswith("?"):
            if term not in params:
                raise loc.error(f"undeclared variable {term} in {context} of {where}", pattern, start)
            return params[term]
        if term not in consts:
            raise loc.error(
                f"unknown constant '{term}' in {context} of {where} (not a parameter or domain constant)",
                pattern,
                start,
            )
        return consts[term]

    lists = (("precondition", op.pre), ("precondition", op.pre_neg), ("effect", op.add), ("effect", op.delete))
    for context, atoms in lists:
        for atom in atoms:
            pattern = _atom_pattern(atom)
            if not domain.has_predicate(atom.predicate):
                raise loc.error(f"undeclared predicate '{atom.predicate}' in {context} of {where}", pattern, start)
            decl = domain.predicate(atom.predicate)
            if decl.arity != len(atom.args):
                raise loc.error(
                    f"predicate '{atom.predicate}' takes {decl.arity} argument(s), "
                    f"{context} of {where} gives {len(atom.args)}",
                    r"\(\s*" + re.escape(atom.predicate) + r"(?=[\s()])",
                    start,
                )
            for i, (term, expected) in enumerate(zip(atom.args, decl.parameters, strict=True)):
                given = term_types(term, context, pattern)
                if not _compatible(domain, given, expected.types):
                    raise loc.error(
                        f"argument {i + 1} of '{atom.predicate}' in {context} of {where} is {term} "
                        f"of type {_types(given)}, but '{atom.predicate}' expects {_types(expected.types)}",
                        pattern,
                        start,
                    )
    if op.pre_neg and ":negative-preconditions" not in domain.requirements and ":adl" not in domain.requirements:
        raise loc.error(
            f"negative precondition (not {op.pre_neg[0]}) in {where} needs the requirement :negative-preconditions",
            r"\(\s*not\s+" + _atom_pattern(op.pre_neg[0]),
            start,
        )
    for left, right, _ in op.equalities:
        for term in (left, right):
            term_types(term, "an equality", r"\(\s*=")
        if ":equality" not in domain.requirements and ":adl" not in domain.requirements:
            raise loc.error(f"equality (= {left} {right}) in {where} needs the requirement :equality", r"\(\s*=", start)
    if (isinstance(op.cost, Atom) or op.cost != 1) and not domain.has_action_costs:
        raise loc.error(f"action cost in {where} needs the requirement :action-costs", r"\(\s*increase", start)
    if isinstance(op.cost, Atom):
        funcs = {f.name: f for f in domain.functions}
        if op.cost.predicate not in funcs:
            raise loc.error(
                f"undeclared function '{op.cost.predicate}' in the cost of {where}", r"\(\s*increase", start
            )
        if funcs[op.cost.predicate].arity != len(op.cost.args):
            raise loc.error(
                f"function '{op.cost.predicate}' takes {funcs[op.cost.predicate].arity} argument(s), "
                f"the cost of {where} gives {len(op.cost.args)}",
                r"\(\s*increase",
                start,
            )
        for term in op.cost.args:
            term_types(term, "the cost", r"\(\s*increase")


def _types(types: tuple[str, ...]) -> str:
    return types[0] if len(types) == 1 else f"(either {' '.join(types)})"


def check_problem(problem: Problem, domain: Domain, text: str, file: str) -> None:
    """Raise `InputError` on the first problem of `problem` against `domain`."""
    loc = _Locator(text, file)
    if problem.domain_name != domain.name:
        raise loc.error(
            f"the problem is for domain '{problem.domain_name}', but the domain is '{domain.name}'",
            r"\(\s*:domain",
        )
    constants = {c.name: c.types for c in domain.constants}
    objects: dict[str, tuple[str, ...]] = dict(constants)
    for obj in problem.objects:
        _check_types(domain, obj.types, f"object '{obj.name}'", loc, r"\(\s*:objects")
        if obj.name in constants and constants[obj.name] != obj.types:
            raise loc.error(f"object '{obj.name}' redeclares a domain constant with another type", r"\(\s*:objects")
        objects[obj.name] = obj.types
    init_start = max(loc.offset(r"\(\s*:init\b"), 0)
    goal_start = max(loc.offset(r"\(\s*:goal\b"), 0)
    for atom in sorted(problem.init):
        _check_ground_atom(domain, atom, objects, "the initial state", loc, init_start)
    for atom in (*problem.goal, *problem.goal_neg):
        _check_ground_atom(domain, atom, objects, "the goal", loc, goal_start)
    if problem.goal_neg and ":negative-preconditions" not in domain.requirements and ":adl" not in domain.requirements:
        raise loc.error(
            "a negative goal needs the requirement :negative-preconditions in the domain", r"\(\s*not", goal_start
        )
    funcs = {f.name: f for f in domain.functions}
    for atom, value in problem.numeric_init:
        if atom.predicate == "total-cost":
            continue
        if atom.predicate not in funcs:
            raise loc.error(f"undeclared function '{atom.predicate}' in the initial state", r"\(\s*=", init_start)
        if funcs[atom.predicate].arity != len(atom.args):
            raise loc.error(
                f"function '{atom.predicate}' takes {funcs[atom.predicate].arity} argument(s), "
                f"the initial state gives {len(atom.args)}",
                r"\(\s*=\s*\(\s*" + re.escape(atom.predicate),
                init_start,
            )
        for a in atom.args:
            if a not in objects:
                raise loc.error(f"unknown object '{a}' in the initial state", re.escape(a), init_start)
        if value < 0 or value != int(value):
            raise loc.error(
                f"action cost value {value:g} of {atom} must be a non-negative integer",
                r"\(\s*=\s*\(\s*" + re.escape(atom.predicate),
                init_start,
            )


def _check_ground_atom(
    domain: Domain,
    atom: Atom,
    objects: dict[str, tuple[str, ...]],
    where: str,
    loc: _Locator,
    start: int,
) -> None:
    pattern = _atom_pattern(atom)
    if not domain.has_predicate(atom.predicate):
        raise loc.error(f"undeclared predicate '{atom.predicate}' in {where}", pattern, start)
    decl = domain.predicate(atom.predicate)
    if decl.arity != len(atom.args):
        raise loc.error(
            f"predicate '{atom.predicate}' takes {decl.arity} argument(s), {where} gives {len(atom.args)} in {atom}",
            pattern,
            start,
        )
    for i, (name, expected) in enumerate(zip(atom.args, decl.parameters, strict=True)):
        if name not in objects:
            raise loc.error(f"unknown object '{name}' in {atom} in {where}", pattern, start)
        if not domain.types.fits(objects[name], expected.types):
            raise loc.error(
                f"object '{name}' of type {_types(objects[name])} cannot be argument {i + 1} of "
                f"'{atom.predicate}' (expects {_types(expected.types)}) in {where}",
                pattern,
                start,
            )


def object_types(domain: Domain, problem: Problem) -> dict[str, tuple[str, ...]]:
    """Every object and constant of the problem with its declared types."""
    result = {c.name: c.types for c in domain.constants}
    result.update({o.name: o.types for o in problem.objects})
    return result


def check_object_fits(domain: Domain, types: tuple[str, ...], param: TypedName) -> bool:
    """Whether an object of `types` may be bound to the typed parameter `param`."""
    return domain.types.fits(types, param.types) or param.types == (OBJECT,)
