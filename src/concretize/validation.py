"""The checks the `pddl` package leaves out or reports unclearly, in two stages.

Before parsing, `check_domain_source` / `check_problem_source` read the source as
s-expressions: balanced parentheses, sections and their order, requirements, declared
types, constants and names, and everything outside typed STRIPS (SPEC 1). After
conversion, `check_domain` / `check_problem` check the model: predicates, arities,
variables, objects and their types. Every failure is an `InputError` naming the file,
the line and the problem.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from concretize.errors import InputError, UnsupportedFeatureError, line_of
from concretize.model import OBJECT, Atom, Domain, Operator, Problem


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


def _compatible(domain: Domain, given: tuple[str, ...], expected: tuple[str, ...]) -> bool:
    """Whether some given type meets some expected type (one is a subtype of the other)."""
    h = domain.types
    return any(h.is_subtype(g, e) or h.is_subtype(e, g) for g in given for e in expected)


def check_domain(domain: Domain, text: str, file: str) -> None:
    """Raise `InputError` on the first problem of the actions of `domain` (names, arities, types, costs)."""
    loc = _Locator(text, file)
    for op in domain.operators:
        _check_operator(domain, op, loc)


def _check_operator(domain: Domain, op: Operator, loc: _Locator) -> None:
    start = max(loc.offset(r"\(\s*:action\s+" + re.escape(op.name) + r"(?=[\s()])"), 0)
    where = f"action '{op.name}'"
    params: dict[str, tuple[str, ...]] = {}
    for p in op.parameters:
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

    lists = (
        ("the precondition", op.pre),
        ("the precondition", op.pre_neg),
        ("the effect", op.add),
        ("the effect", op.delete),
    )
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
    for left, right, _ in op.equalities:
        for term in (left, right):
            term_types(term, "the precondition", r"\(\s*=")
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
        if obj.name in constants and constants[obj.name] != obj.types:
            raise loc.error(f"object '{obj.name}' redeclares a domain constant with another type", r"\(\s*:objects")
        objects[obj.name] = obj.types
    init_start = max(loc.offset(r"\(\s*:init\b"), 0)
    goal_start = max(loc.offset(r"\(\s*:goal\b"), 0)
    for atom in sorted(problem.init):
        _check_ground_atom(domain, atom, objects, "the initial state", loc, init_start)
    for atom in (*problem.goal, *problem.goal_neg):
        _check_ground_atom(domain, atom, objects, "the goal", loc, goal_start)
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


# --- checks on the source text, before the `pddl` parser sees it -------------
#
# The `pddl` package rejects some inputs with messages that name neither the line
# nor the construct (missing requirements, undeclared types or constants, duplicate
# names, misplaced sections), silently merges others (an action defined twice) and
# accepts more than typed STRIPS. These checks read the text as s-expressions with
# offsets, so that each of those errors names its construct and its exact line.

# As in the `pddl` grammar, a leading '-' is a token of its own (`?x -type` is `?x - type`)
# and `?` starts a new one (`?x?y` is `?x ?y`).
_TOKEN = re.compile(r"[()]|-(?=[^\s()])|\??[^\s()?]+|\?")

_DOMAIN_ORDER = (":requirements", ":types", ":constants", ":predicates", ":functions")
_DOMAIN_STRUCTURES = (":action", ":derived", ":durative-action")
_PROBLEM_ORDER = (":domain", ":requirements", ":objects", ":init", ":goal", ":metric")
_TOP_LEVEL = frozenset((*_DOMAIN_ORDER, *_DOMAIN_STRUCTURES, *_PROBLEM_ORDER, ":constraints"))

_SUPPORTED_REQUIREMENTS = frozenset({":strips", ":typing", ":negative-preconditions", ":equality", ":action-costs"})
# Declaring these is harmless as long as nothing they allow is used.
_TOLERATED_REQUIREMENTS = frozenset(
    {
        ":adl",
        ":conditional-effects",
        ":disjunctive-preconditions",
        ":existential-preconditions",
        ":universal-preconditions",
        ":quantified-preconditions",
    }
)
_UNSUPPORTED_REQUIREMENTS = {
    ":durative-actions": "durative actions",
    ":duration-inequalities": "durative actions",
    ":continuous-effects": "continuous effects",
    ":derived-predicates": "derived predicates",
    ":numeric-fluents": "numeric fluents",
    ":fluents": "numeric fluents",
    ":object-fluents": "object fluents",
    ":non-deterministic": "non-deterministic effects",
    ":probabilistic-effects": "probabilistic effects",
    ":timed-initial-literals": "timed initial literals",
    ":preferences": "preferences",
    ":constraints": "constraints",
}
_STRIPS_ONLY = "(typed STRIPS with negative preconditions, equality and action costs only)"
_CONDITION_FEATURES = {
    "or": "a disjunction (or ...)",
    "imply": "an implication (imply ...)",
    "exists": "an existential quantifier (exists ...)",
    "forall": "a universal quantifier (forall ...)",
    "<": "a numeric comparison (< ...)",
    ">": "a numeric comparison (> ...)",
    "<=": "a numeric comparison (<= ...)",
    ">=": "a numeric comparison (>= ...)",
    "preference": "a preference (preference ...)",
}
_EFFECT_FEATURES = {
    "when": "a conditional effect (when ...)",
    "forall": "a universal effect (forall ...)",
    "oneof": "a non-deterministic effect (oneof ...)",
    "probabilistic": "a probabilistic effect (probabilistic ...)",
    "decrease": "a numeric effect (decrease ...)",
    "assign": "a numeric effect (assign ...)",
    "scale-up": "a numeric effect (scale-up ...)",
    "scale-down": "a numeric effect (scale-down ...)",
}

# The words the `pddl` package refuses as names (types may still be `object`).
_KEYWORD_LIST = """
    :action :constants :derived :domain :effect :goal :init :metric :objects :parameters :precondition
    :predicates :requirements :types and assign decrease define domain either exists forall imply increase
    maximize minimize not object oneof or problem scale-down scale-up total-cost when
"""
_KEYWORDS = frozenset(_KEYWORD_LIST.split())


@dataclass(frozen=True, slots=True)
class _Sym:
    """A symbol of the source with its offset."""

    text: str
    pos: int

    def __str__(self) -> str:
        return self.text


@dataclass(frozen=True, slots=True)
class _List:
    """A parenthesised list of the source, with the offsets of its two parentheses."""

    items: tuple[_Sym | _List, ...]
    pos: int
    end: int

    @property
    def head(self) -> str | None:
        first = self.items[0] if self.items else None
        return first.text if isinstance(first, _Sym) else None

    def __str__(self) -> str:
        return "(" + " ".join(map(str, self.items)) + ")"


def _describe(items) -> str:
    """`(:action move ...)`: the first symbols of a list, for messages."""
    words = [i.text for i in items[:2] if isinstance(i, _Sym)]
    return f"({' '.join(words)} ...)" if words else "(...)"


class _Source:
    """The lower-cased, comment-free text of one file, read as one `(define ...)`."""

    def __init__(self, text: str, file: str, kind: str) -> None:
        self.text, self.file, self.kind = text, file, kind
        self.root = self._read()
        self.blanks: list[tuple[int, int]] = []  # (start, end) of text the `pddl` parser must not see

    def line(self, pos: int) -> int:
        return line_of(self.text, pos)

    def error(self, message: str, pos: int) -> InputError:
        return InputError(message, file=self.file, line=self.line(pos))

    def unsupported(self, what: str, where: str, pos: int, why: str = _STRIPS_ONLY) -> UnsupportedFeatureError:
        return UnsupportedFeatureError(f"{what} in {where} is not supported {why}", file=self.file, line=self.line(pos))

    def _read(self) -> _List:
        stack: list[tuple[int, list]] = []
        root: _List | None = None
        for m in _TOKEN.finditer(self.text):
            token, pos = m.group(), m.start()
            if root is not None:
                raise self.error(
                    f"the {self.kind} definition is closed on this line, but '{token}' follows at line "
                    f"{self.line(pos)} (one ')' too many?)",
                    root.end,
                )
            if token == "(":
                stack.append((pos, []))
            elif token == ")":
                if not stack:
                    raise self.error("')' without a matching '('", pos)
                start, items = stack.pop()
                node = _List(tuple(items), start, pos)
                if stack:
                    stack[-1][1].append(node)
                else:
                    root = node
            elif not stack:
                raise self.error(f"'{token}' outside the (define ...) form", pos)
            else:
                items = stack[-1][1]
                if not items and token in _TOP_LEVEL and len(stack) > 2:
                    outer_pos, outer_items = stack[-2]
                    where = f"({token} ...) at line {self.line(pos)}"
                    raise self.error(f"{_describe(outer_items)} opened here is not closed before {where}", outer_pos)
                items.append(_Sym(token, pos))
        if stack:
            pos, items = stack[-1]
            raise self.error(f"{_describe(items)} opened here is never closed (the file ends first)", pos)
        if root is None:
            raise InputError(f"no PDDL {self.kind} in the file (expected (define ...))", file=self.file)
        header = root.items[1] if len(root.items) > 1 else None
        if root.head != "define" or not isinstance(header, _List):
            raise self.error(f"expected (define ({self.kind} NAME) ...), found {_describe(root.items)}", root.pos)
        if header.head != self.kind or len(header.items) != 2:
            other = {"domain": "problem", "problem": "domain"}[self.kind]
            if header.head == other:
                raise self.error(f"this file is a PDDL {other}, not a {self.kind}", header.pos)
            raise self.error(f"expected ({self.kind} NAME) after (define, found {header}", header.pos)
        if isinstance(header.items[1], _Sym):
            self.check_name(header.items[1], f"({self.kind} ...)")
        return root

    def sections(self) -> list[_List]:
        """The lists inside `(define ...)` after its header."""
        return [s for s in self.root.items[2:] if isinstance(s, _List)]

    def check_sections(self, order: tuple[str, ...], others: tuple[str, ...]) -> None:
        """Known sections only, in the order PDDL (and the `pddl` grammar) fixes."""
        for item in self.root.items[2:]:
            if isinstance(item, _Sym):
                raise self.error(
                    f"'{item.text}' directly inside (define ...); expected a section like (:init ...)", item.pos
                )
        last = -1
        for section in self.sections():
            head = section.head
            if head == ":constraints":
                raise UnsupportedFeatureError(
                    f"constraints (:constraints ...) are not supported {_STRIPS_ONLY}",
                    file=self.file,
                    line=self.line(section.pos),
                )
            if head not in order and head not in others:
                raise self.error(f"unknown section {_describe(section.items)} in a PDDL {self.kind}", section.pos)
            rank = order.index(head) if head in order else len(order)
            if rank == last and head in order:
                raise self.error(f"a second ({head} ...) section; a PDDL {self.kind} has at most one", section.pos)
            if rank < last:
                raise self.error(
                    f"({head} ...) is out of place: the sections of a {self.kind} come in the order "
                    + ", ".join(order)
                    + (f", then {', '.join(others)}" if others else ""),
                    section.pos,
                )
            last = max(last, rank)

    def typed_list(
        self, items, what: str, allowed: frozenset[str] = frozenset(), untype_object: bool = False
    ) -> list[tuple[_Sym, list[_Sym]]]:
        """`a b - t c - (either u v)` as (name, types) pairs; an untyped name has no types.

        No name may be a PDDL keyword, except those in `allowed`. With `untype_object`, a
        final `- object` is noted in `blanks` (to be dropped: the `pddl` package refuses
        it on terms, and untyped names mean the same); one before other names is an error.
        """
        result: list[tuple[_Sym, list[_Sym]]] = []
        pending: list[_Sym] = []
        i = 0
        while i < len(items):
            item = items[i]
            if isinstance(item, _List):
                raise self.error(f"unexpected {item} in {what}", item.pos)
            if item.text != "-":
                self.check_name(item, what, allowed)
                pending.append(item)
                i += 1
                continue
            if not pending or i + 1 >= len(items):
                raise self.error(f"'-' in {what} must stand between names and their type", item.pos)
            type_item = items[i + 1]
            if isinstance(type_item, _Sym):
                types = [type_item]
                if untype_object and type_item.text == OBJECT:
                    if i + 2 < len(items):
                        raise self.error(
                            f"the `pddl` parser cannot read '- object' before other names in {what}: drop it "
                            "and list these names last (an untyped name is of type object)",
                            item.pos,
                        )
                    self.blanks.append((item.pos, type_item.pos + len(OBJECT)))
            elif type_item.head == "either" and len(type_item.items) > 1:
                types = [t for t in type_item.items[1:] if isinstance(t, _Sym)]
            else:
                raise self.error(f"expected a type or (either TYPE ...) after '-' in {what}", type_item.pos)
            for t in types:
                self.check_name(t, what, frozenset({OBJECT}))
            result += [(name, types) for name in pending]
            pending = []
            i += 2
        return result + [(name, []) for name in pending]

    def check_name(self, sym: _Sym, what: str, allowed: frozenset[str] = frozenset()) -> None:
        """A name must not be a PDDL keyword."""
        if sym.text.lstrip("?") in _KEYWORDS - allowed:
            raise self.error(f"'{sym.text}' is a PDDL keyword and cannot be a name in {what}", sym.pos)

    def unique(self, entries: list[tuple[_Sym, list[_Sym]]], what: str, where: str) -> set[str]:
        """The names of `entries`, each of which must occur once."""
        seen: dict[str, _Sym] = {}
        for name, _ in entries:
            if name.text in seen:
                first = self.line(seen[name.text].pos)
                raise self.error(f"{what} '{name.text}' is declared twice in {where} (first at line {first})", name.pos)
            seen[name.text] = name
        return set(seen)


def _requirements(src: _Source) -> set[str]:
    """The requirements of `src`, with every unknown or unsupported one rejected."""
    names: set[str] = set()
    for section in src.sections():
        if section.head != ":requirements":
            continue
        for item in section.items[1:]:
            if not isinstance(item, _Sym) or not item.text.startswith(":"):
                raise src.error(f"expected a requirement like :strips, found {item}", item.pos)
            names.add(item.text)
        for item in section.items[1:]:
            req = item.text
            if req == ":numeric-fluents" and ":action-costs" in names:
                continue  # some IPC domains declare it for their action-cost functions
            if req in _UNSUPPORTED_REQUIREMENTS:
                raise UnsupportedFeatureError(
                    f"requirement {req} ({_UNSUPPORTED_REQUIREMENTS[req]}) is not supported {_STRIPS_ONLY}",
                    file=src.file,
                    line=src.line(item.pos),
                )
            if req not in _SUPPORTED_REQUIREMENTS | _TOLERATED_REQUIREMENTS:
                raise src.error(f"unknown requirement {req}", item.pos)
    return names


class _Formulas:
    """The checks shared by preconditions and goals: STRIPS literals and their requirements."""

    equality_allowed = True

    def __init__(self, src: _Source, requirements: set[str]) -> None:
        self.src, self.requirements = src, requirements

    def terms(self, node: _List, where: str) -> None:
        """The arguments of an atom: names, none of them a keyword (nor the predicate's)."""
        for term in node.items[1:]:
            if isinstance(term, _List):
                raise self.src.error(f"unexpected {term} as an argument of ({node.head} ...) in {where}", term.pos)
        for item in node.items:
            self.src.check_name(item, where)

    def condition(self, node: _Sym | _List, where: str) -> None:
        src = self.src
        if isinstance(node, _Sym):
            raise src.error(f"expected a formula in {where}, found '{node.text}'", node.pos)
        head = node.head
        if not node.items:
            return  # `()`: the empty condition
        if head == "and":
            for sub in node.items[1:]:
                self.condition(sub, where)
        elif head == "not":
            arg = node.items[1] if len(node.items) == 2 else None
            if not isinstance(arg, _List):
                raise src.error(f"(not ...) in {where} must wrap exactly one formula", node.pos)
            if arg.head in _CONDITION_FEATURES or arg.head in ("and", "not"):
                raise src.unsupported(f"a negation of a compound formula (not ({arg.head} ...))", where, node.pos)
            if arg.head != "=" and not self.requirements & {":negative-preconditions", ":adl"}:
                raise src.error(
                    f"the negative literal {node} in {where} needs the requirement :negative-preconditions", node.pos
                )
            self.condition(arg, where)
        elif head == "=":
            if any(isinstance(t, _List) for t in node.items[1:]):
                raise src.unsupported("a numeric comparison (= ...)", where, node.pos)
            if not self.equality_allowed:
                raise src.unsupported(f"the equality {node}", where, node.pos)
            if not self.requirements & {":equality", ":adl"}:
                raise src.error(f"the equality {node} in {where} needs the requirement :equality", node.pos)
            self.terms(node, where)
        elif head in _CONDITION_FEATURES:
            raise src.unsupported(_CONDITION_FEATURES[head], where, node.pos)
        elif head is None:
            raise src.error(f"expected a predicate name in {where}, found {node}", node.pos)
        else:
            self.terms(node, where)


class _DomainSource(_Formulas):
    """The checks of a domain's source: requirements, declarations, action bodies."""

    def __init__(self, src: _Source) -> None:
        super().__init__(src, _requirements(src))
        self.types: set[str] = {OBJECT}
        self.constants: set[str] = set()
        self.insertions: list[tuple[int, str]] = []

    def check(self) -> None:
        src = self.src
        src.check_sections(_DOMAIN_ORDER, _DOMAIN_STRUCTURES)
        predicates: dict[str, _List] = {}
        actions: dict[str, _List] = {}
        for section in src.sections():
            head = section.head
            if head == ":types":
                self.check_types(section)
            elif head == ":constants":
                entries = self.typed(section.items[1:], "(:constants ...)")
                self.constants = src.unique(entries, "constant", "(:constants ...)")
            elif head == ":predicates":
                for pred in section.items[1:]:
                    if not (isinstance(pred, _List) and pred.head):
                        raise src.error(
                            f"expected a predicate like (name ?x - type) in (:predicates ...), found {pred}", pred.pos
                        )
                    if pred.head in predicates:
                        first = src.line(predicates[pred.head].pos)
                        raise src.error(f"predicate '{pred.head}' is declared twice (first at line {first})", pred.pos)
                    src.check_name(pred.items[0], "(:predicates ...)")
                    predicates[pred.head] = pred
                    args = self.typed(pred.items[1:], f"predicate '{pred.head}'")
                    src.unique(args, "argument", f"predicate '{pred.head}'")
            elif head == ":functions":
                self.check_functions(section)
            elif head == ":action":
                name = self.check_action(section)
                if name in actions:
                    first = src.line(actions[name].pos)
                    raise src.error(f"action '{name}' is defined twice (first at line {first})", section.pos)
                actions[name] = section
            elif head == ":derived":
                raise UnsupportedFeatureError(
                    f"derived predicates (:derived ...) are not supported {_STRIPS_ONLY}",
                    file=src.file,
                    line=src.line(section.pos),
                )
            elif head == ":durative-action":
                raise UnsupportedFeatureError(
                    f"durative actions (:durative-action ...) are not supported {_STRIPS_ONLY}",
                    file=src.file,
                    line=src.line(section.pos),
                )

    def has_typing(self) -> bool:
        return bool(self.requirements & {":typing", ":adl"})

    def typing_error(self, what: str, pos: int) -> InputError:
        req = next((s for s in self.src.sections() if s.head == ":requirements"), None)
        if req is None:
            return self.src.error(
                f"the domain uses types in {what} but has no (:requirements ...) declaring :typing", pos
            )
        return self.src.error(
            f"the domain uses types in {what} at line {self.src.line(pos)}, but its (:requirements ...) do not "
            "declare :typing",
            req.pos,
        )

    def typed(self, items, what: str) -> list[tuple[_Sym, list[_Sym]]]:
        """A typed list whose types are all declared."""
        entries = self.src.typed_list(items, what, untype_object=True)
        for name, types in entries:
            for t in types:
                if not self.has_typing():
                    raise self.typing_error(what, t.pos)
                if t.text not in self.types:
                    raise self.src.error(f"undeclared type '{t.text}' of {name.text} in {what}", t.pos)
        return entries

    def check_types(self, section: _List) -> None:
        src = self.src
        entries = src.typed_list(section.items[1:], "(:types ...)", frozenset({OBJECT}))
        if entries and not self.has_typing():
            raise self.typing_error("(:types ...)", section.pos)
        parents: dict[str, tuple[_Sym, str]] = {}
        for name, types in entries:
            if len(types) > 1:
                raise src.error(f"type '{name.text}' cannot have an (either ...) parent", name.pos)
            parent = types[0].text if types else OBJECT
            if name.text == OBJECT and parent != OBJECT:
                raise src.error("the type 'object' cannot have a parent type", name.pos)
            if name.text in parents:
                first, first_parent = parents[name.text]
                note = f" as a subtype of {first_parent}, here of {parent}" if first_parent != parent else ""
                raise src.error(
                    f"type '{name.text}' is declared twice in (:types ...) (first at line {src.line(first.pos)}{note})",
                    name.pos,
                )
            parents[name.text] = (name, parent)
        for name, (sym, _) in parents.items():
            chain, current = [name], parents[name][1]
            while current in parents and current not in chain:
                chain.append(current)
                current = parents[current][1]
            if current == name:
                raise src.error(f"cyclic type hierarchy: {' -> '.join([*chain, name])}", sym.pos)
        self.types |= set(parents) | {p for _, p in parents.values()}

    def check_functions(self, section: _List) -> None:
        src = self.src
        functions: dict[str, _List] = {}
        for item in section.items[1:]:
            if not isinstance(item, _List):
                continue  # `- number`
            if not item.head:
                raise src.error(
                    f"expected a function like (name ?x - type) in (:functions ...), found {item}", item.pos
                )
            if item.head in functions:
                first = src.line(functions[item.head].pos)
                raise src.error(f"function '{item.head}' is declared twice (first at line {first})", item.pos)
            functions[item.head] = item
            if ":action-costs" in self.requirements:
                src.check_name(item.items[0], "(:functions ...)", frozenset({"total-cost"}))
                args = self.typed(item.items[1:], f"function '{item.head}'")
                src.unique(args, "argument", f"function '{item.head}'")
            elif item.head == "total-cost":
                raise src.error("the function (total-cost) needs the requirement :action-costs", item.pos)
            else:
                raise UnsupportedFeatureError(
                    f"the function {_describe(item.items)} is not supported: functions are allowed only as action "
                    "costs, with the requirement :action-costs",
                    file=src.file,
                    line=src.line(item.pos),
                )

    def check_action(self, section: _List) -> str:
        """Check one `(:action ...)`; returns its name."""
        src = self.src
        name_sym = section.items[1] if len(section.items) > 1 else None
        if not isinstance(name_sym, _Sym) or name_sym.text.startswith(":"):
            raise src.error("(:action ...) needs a name before its :parameters", section.pos)
        src.check_name(name_sym, "(:action ...)")
        where = f"action '{name_sym.text}'"
        body = section.items[2:]
        order = (":parameters", ":precondition", ":effect")
        parts: dict[str, _List] = {}
        for i in range(0, len(body), 2):
            key, value = body[i], body[i + 1] if i + 1 < len(body) else None
            if not (isinstance(key, _Sym) and key.text in order):
                raise src.error(f"expected :parameters, :precondition or :effect in {where}, found {key}", key.pos)
            if any(order.index(k) >= order.index(key.text) for k in parts):
                raise src.error(f"{key.text} of {where} is out of place: the order is {', '.join(order)}", key.pos)
            if not isinstance(value, _List):
                raise src.error(f"{key.text} of {where} must be followed by a list in parentheses", key.pos)
            parts[key.text] = value
        if ":parameters" not in parts:
            raise src.error(f"{where} has no :parameters (write :parameters () for none)", section.pos)
        params = self.typed(parts[":parameters"].items, f"the parameters of {where}")
        src.unique(params, "parameter", f"the parameters of {where}")
        if ":precondition" in parts:
            self.condition(parts[":precondition"], f"the precondition of {where}")
        else:
            self.insertions.append((parts[":parameters"].end + 1, " :precondition (and)"))
        if ":effect" in parts:
            self.effect(parts[":effect"], f"the effect of {where}")
        else:
            self.insertions.append((section.end, " :effect (and)"))
        return name_sym.text

    def terms(self, node: _List, where: str) -> None:
        super().terms(node, where)
        for term in node.items[1:]:
            if not term.text.startswith("?") and term.text not in self.constants:
                raise self.src.error(
                    f"unknown constant '{term.text}' in {where} (not a parameter or a domain constant)", term.pos
                )

    def effect(self, node: _Sym | _List, where: str, nested: bool = False) -> None:
        src = self.src
        if isinstance(node, _Sym):
            raise src.error(f"expected an effect in {where}, found '{node.text}'", node.pos)
        head = node.head
        if not node.items:
            return  # `()`: no effect
        if head == "and":
            if nested:  # the `pddl` grammar has no (and ...) inside (and ...) in effects: flatten it
                src.blanks += [(node.pos, node.items[0].pos + len("and")), (node.end, node.end + 1)]
            for sub in node.items[1:]:
                self.effect(sub, where, nested=True)
        elif head == "not":
            arg = node.items[1] if len(node.items) == 2 else None
            if not isinstance(arg, _List) or arg.head in (None, "and", "not", "=", *_EFFECT_FEATURES):
                raise src.error(f"(not ...) in {where} must wrap exactly one atom", node.pos)
            self.terms(arg, where)
        elif head == "increase":
            self.cost(node, where)
        elif head in _EFFECT_FEATURES:
            raise src.unsupported(_EFFECT_FEATURES[head], where, node.pos)
        elif head is None or head == "=":
            raise src.error(f"expected an atom in {where}, found {node}", node.pos)
        else:
            self.terms(node, where)

    def cost(self, node: _List, where: str) -> None:
        src = self.src
        if len(node.items) == 4 and isinstance(node.items[2], _Sym) and node.items[2].text == "-":
            minus, amount = node.items[2], node.items[3]
            raise src.error(f"the action cost -{amount} in {where} is negative (costs must be non-negative)", minus.pos)
        if len(node.items) != 3:
            raise src.error(f"(increase ...) in {where} takes a function and an amount", node.pos)
        target, amount = node.items[1], node.items[2]
        if not (isinstance(target, _List) and target.head == "total-cost" and len(target.items) == 1):
            raise src.unsupported(
                f"the numeric effect {node}",
                where,
                node.pos,
                "(numeric fluents are not; the only numeric effect allowed is (increase (total-cost) N))",
            )
        if isinstance(amount, _List):
            if amount.head is None or amount.head in ("+", "-", "*", "/"):
                raise src.unsupported(f"the computed action cost {amount}", where, amount.pos)
            self.terms(amount, where)
        elif not re.fullmatch(r"\d+(\.0*)?", amount.text):
            raise src.error(
                f"the action cost '{amount.text}' in {where} is not a non-negative integer or a cost function",
                amount.pos,
            )


class _ProblemSource(_Formulas):
    """The checks of a problem's source against its domain."""

    equality_allowed = False

    def __init__(self, src: _Source, domain: Domain) -> None:
        super().__init__(src, _requirements(src) | set(domain.requirements))
        self.domain = domain

    def check(self) -> None:
        src = self.src
        src.check_sections(_PROBLEM_ORDER, ())
        heads = {section.head for section in src.sections()}
        for required in (":init", ":goal"):
            if required not in heads:
                raise InputError(f"the problem has no ({required} ...) section", file=src.file)
        for section in src.sections():
            head = section.head
            if head == ":domain" and len(section.items) == 2 and isinstance(section.items[1], _Sym):
                src.check_name(section.items[1], "(:domain ...)")
            elif head == ":objects":
                entries = src.typed_list(section.items[1:], "(:objects ...)")
                for name, types in entries:
                    for t in types:
                        if t.text not in self.domain.types.names:
                            raise src.error(f"undeclared type '{t.text}' of object '{name.text}'", t.pos)
                src.unique(entries, "object", "(:objects ...)")
            elif head == ":init":
                for fact in section.items[1:]:
                    self.check_fact(fact)
            elif head == ":metric" and str(section) != "(:metric minimize (total-cost))":
                raise UnsupportedFeatureError(
                    f"the metric {section} is not supported: the only metric is (:metric minimize (total-cost))",
                    file=src.file,
                    line=src.line(section.pos),
                )
            elif head == ":goal":
                if len(section.items) != 2:
                    raise src.error("(:goal ...) must hold exactly one formula, e.g. (and ...)", section.pos)
                self.condition(section.items[1], "the goal")

    def check_fact(self, fact: _Sym | _List) -> None:
        src = self.src
        if isinstance(fact, _Sym) or fact.head is None:
            raise src.error(f"expected a fact like (pred obj ...) in (:init ...), found {fact}", fact.pos)
        if fact.head == "not":
            raise src.error(
                f"the negative literal {fact} in (:init ...): the initial state lists only the facts that hold",
                fact.pos,
            )
        if fact.head == "=":
            self.check_value(fact)
            return
        if any(isinstance(t, _List) for t in fact.items[1:]):
            raise UnsupportedFeatureError(
                f"the initial fact {fact} (timed initial literals or nested terms) is not supported {_STRIPS_ONLY}",
                file=src.file,
                line=src.line(fact.pos),
            )
        self.terms(fact, "(:init ...)")

    def check_value(self, fact: _List) -> None:
        """`(= (function obj ...) N)`: a cost function's value (checked against the domain later)."""
        src = self.src
        items = fact.items[1:]
        function = items[0] if items else None
        if not (isinstance(function, _List) and function.head):
            raise src.error(f"expected (= (function obj ...) NUMBER) in (:init ...), found {fact}", fact.pos)
        for i, item in enumerate(function.items):
            if isinstance(item, _List):
                raise src.error(f"unexpected {item} in {function} in (:init ...)", item.pos)
            src.check_name(item, "(:init ...)", frozenset({"total-cost"}) if i == 0 else frozenset())
        if len(items) == 3 and isinstance(items[1], _Sym) and items[1].text == "-":
            raise src.error(f"the value -{items[2]} of {function} in (:init ...) is negative", items[1].pos)
        if len(items) != 2 or isinstance(items[1], _List):
            raise src.error(f"expected (= (function obj ...) NUMBER) in (:init ...), found {fact}", fact.pos)


def check_domain_source(text: str, file: str) -> str:
    """Check a domain's lower-cased, comment-free source before parsing; returns the text for the parser.

    The returned text means the same to the `pddl` package, which mishandles some valid
    forms: it drops each final `- object` on terms (refused by the package; an untyped name
    means the same), flattens an effect's nested `(and ...)` and gives every action without
    `:precondition` or `:effect` an empty one (the grammar requires both). Every line stays
    where it was.
    """
    src = _Source(text, file, "domain")
    checks = _DomainSource(src)
    checks.check()
    for start, end in src.blanks:
        text = text[:start] + " " * (end - start) + text[end:]
    for pos, insert in sorted(checks.insertions, reverse=True):
        text = text[:pos] + insert + text[pos:]
    return text


def check_problem_source(text: str, domain: Domain, file: str) -> None:
    """Check a problem's lower-cased, comment-free source against `domain` before parsing."""
    _ProblemSource(_Source(text, file, "problem"), domain).check()
