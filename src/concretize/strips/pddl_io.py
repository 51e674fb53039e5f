"""PDDL in and out through the `pddl` package, plus the checks it does not make.

Reading: the text is lower-cased (PDDL is case-insensitive; the `pddl` grammar
is not), a byte-order mark dropped, a domain rewritten where the package refuses
valid PDDL (`concretize.strips.pddl_compat`, which keeps every line), and parsed
with the `pddl` package's grammar (sections in any order, put back in the grammar's order
by `validation.sections_in_order`) into a parse tree that keeps lines, on which
`concretize.strips.validation` checks what the package leaves out; the package's
own transformer then builds its objects, which are converted into
`concretize.strips.model` objects (the rewrite undone) and validated again. A domain that
uses requirements or constants it does not declare is read a second time with them declared
(`validation.Lenient`), with a warning per assumption (`errors.warn_input`).
Writing goes back through `pddl` objects and its formatter, so a written model
re-reads as the same model.
"""

from __future__ import annotations

import math
import os
import re
import stat
from contextlib import contextmanager
from dataclasses import replace
from functools import cache
from pathlib import Path

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedInput, VisitError

from concretize.errors import InputError, UnsupportedFeatureError, line_of, warn_input
from concretize.outputs import settle_input
from concretize.strips import validation
from concretize.strips.model import (
    OBJECT,
    Atom,
    Domain,
    Operator,
    PredicateDef,
    Problem,
    TypedName,
    TypeHierarchy,
)
from concretize.strips.pddl_compat import ReadableDomain, readable_domain

# The one change to the package's grammar: the sections of a domain or a problem in any order, as
# planners read them; `validation.sections_in_order` puts the tree back in the grammar's order (the
# package's transformer reads them in that order) and refuses a section given twice.
_RULES = {
    "domain:        LPAR DEFINE domain_def [requirements] [types] [constants] [predicates] [functions] "
    "structure_def* RPAR": "domain: LPAR DEFINE domain_def _domain_section* RPAR\n"
    "_domain_section: requirements | types | constants | predicates | functions | structure_def",
    "problem:           LPAR DEFINE problem_def problem_domain [requirements] [objects] init goal [metric_spec] "
    "RPAR": "problem: LPAR DEFINE problem_def problem_domain _problem_section* RPAR\n"
    "_problem_section: requirements | objects | init | goal | metric_spec",
}


@cache
def _grammar() -> Lark:
    """The `pddl` package's grammar as one parser, built once: positions kept, no transformer; sections in
    any order (`_RULES`)."""
    from pddl.parser import GRAMMAR_FILE, PARSERS_DIRECTORY

    grammar = GRAMMAR_FILE.read_text()
    for rule, any_order in _RULES.items():
        if rule not in grammar:
            raise RuntimeError(f"the `pddl` package's grammar has changed: no rule `{rule.split(':')[0]}` as expected")
        grammar = grammar.replace(rule, any_order)
    return Lark(
        grammar,
        parser="lalr",
        import_paths=[PARSERS_DIRECTORY],
        start=["domain", "problem"],
        propagate_positions=True,
    )


@cache
def _terminals() -> dict[str, str]:
    """How to name each terminal of the grammar in a message: `')'`, `a name`."""
    names = {"NAME": "a name", "NUMBER": "a number"}
    for t in _grammar().terminals:
        if t.pattern.type == "str":
            names.setdefault(t.name, f"'{t.pattern.value}'")
    return names


MAX_INPUT_BYTES = 64 << 20  # an input file, or what is read from a pipe: at most this much


def read_input(source: str | Path, expected: str = "a PDDL file") -> bytes:
    """The bytes of an input: a regular file, or a pipe that a process writes to (`<(...)`).

    Refused up front, without blocking: a device (/dev/zero, a terminal), a socket, a named
    pipe that no process writes to, and a file larger than MAX_INPUT_BYTES. Part of a result whose write
    was stopped half-way is finished first, or refused (outputs.settle_input)."""
    path = Path(source)
    shown = str(path)
    if "\0" in shown:
        raise InputError(f"the path {shown!r} holds a NUL character, which no file name can")
    settle_input(path)  # not half of a result whose write was stopped
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputError("no such file", file=shown) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", file=shown) from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise InputError(f"is a directory, expected {expected}", file=shown)
        if not (stat.S_ISREG(st.st_mode) or stat.S_ISFIFO(st.st_mode)):
            raise InputError(f"is a device or a socket, not a file: expected {expected}", file=shown)
        if st.st_size > MAX_INPUT_BYTES:
            raise InputError(
                f"is too large: {st.st_size / (1 << 20):.1f} MiB, more than the {MAX_INPUT_BYTES >> 20} MiB "
                f"concretize reads as {expected}",
                file=shown,
            )
        chunks, size = [], 0
        if stat.S_ISFIFO(st.st_mode):
            try:
                first = os.read(fd, MAX_INPUT_BYTES + 1)
            except BlockingIOError:  # a writer, nothing written yet: wait for it
                first = None
            if first == b"":
                raise InputError(f"is a pipe with nothing to read (no process writes to it): expected {expected}",
                                 file=shown)  # fmt: skip
            if first:
                chunks, size = [first], len(first)
        os.set_blocking(fd, True)
        while size <= MAX_INPUT_BYTES:
            chunk = os.read(fd, MAX_INPUT_BYTES + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", file=shown) from None
    finally:
        os.close(fd)
    if size > MAX_INPUT_BYTES:
        raise InputError(f"is a pipe that gives more than {MAX_INPUT_BYTES >> 20} MiB: expected {expected}", file=shown)
    return b"".join(chunks)


def read_source(source: str | Path, expected: str = "a PDDL file") -> tuple[str, str]:
    """The text of an input file and its name (see `read_input`)."""
    return read_input(source, expected).decode("utf-8", errors="replace"), str(Path(source))


def _strip_comments(text: str) -> str:
    """Lower-case the text, drop a byte-order mark and blank out `;` comments, keeping every line."""
    return re.sub(r";[^\n]*", lambda m: " " * len(m.group(0)), text.removeprefix("\ufeff").lower())


def _tree(kind: str, text: str, file: str, shown: str | None = None) -> Tree:
    """The parse tree of a domain or problem; what the grammar refuses is explained by `validation`.

    `shown` is the text to quote in messages, with the offsets of `text` (see `pddl_compat`).
    """
    try:
        return _grammar().parse(text, start=kind)
    except UnexpectedInput as exc:
        raise validation.syntax_error(exc, shown or text, file, kind, _terminals()) from None


def _transform(kind: str, tree: Tree, file: str):
    """The `pddl` objects of a checked tree, by the package's own transformer."""
    from pddl.parser.domain import DomainTransformer
    from pddl.parser.problem import ProblemTransformer

    transformer = DomainTransformer() if kind == "domain" else ProblemTransformer()
    try:
        return transformer.transform(tree)
    except VisitError as exc:
        if isinstance(exc.orig_exc, RecursionError):
            raise exc.orig_exc from None
        message = str(exc.orig_exc).strip().partition("\n")[0] or type(exc.orig_exc).__name__
        raise InputError(f"the {kind} is not valid PDDL for the `pddl` parser: {message}", file=file) from None


@contextmanager
def _nesting_guard(file: str):
    """Report formulas nested too deeply for Python's recursion limit as bad input."""
    try:
        yield
    except RecursionError:
        raise InputError("formulas nested too deeply to read", file=file) from None


def _term_name(term) -> str:
    """`?x` for a variable, the name for a constant."""
    from pddl.logic.terms import Variable

    return f"?{term.name}" if isinstance(term, Variable) else str(term.name)


def _type_tags(term, placeholder: str | None = None) -> tuple[str, ...]:
    """The types of a term, `(object,)` when it has none; `placeholder` stands for `object`."""
    tags = {OBJECT if t == placeholder else str(t) for t in term.type_tags}
    return (OBJECT,) if not tags or OBJECT in tags else tuple(sorted(tags))


def _section_offsets(text: str, keyword: str) -> dict[str, int]:
    """Offsets of `(keyword NAME` in `text` (e.g. every `(:action NAME`)."""
    pattern = re.compile(r"\(\s*" + re.escape(keyword) + r"\s+([^\s()]+)")
    offsets: dict[str, int] = {}
    for m in pattern.finditer(text):
        offsets.setdefault(m.group(1), m.start())
    return offsets


class _FormulaConverter:
    """Turns the `pddl` formulas of one action into our lists.

    `validation.check_domain_tree` has rejected everything outside typed STRIPS
    before parsing, so anything else met here is reported as unexpected.
    """

    def __init__(self, text: str, file: str, offset: int, where: str) -> None:
        self.text, self.file, self.offset, self.where = text, file, offset, where

    def fail(self, what: str, token: str | None = None) -> UnsupportedFeatureError:
        found = self.text.find(token, self.offset) if token else -1
        return UnsupportedFeatureError(
            f"{what} in {self.where} is not supported", file=self.file, line=line_of(self.text, max(found, self.offset))
        )

    @staticmethod
    def atom(p) -> Atom:
        return Atom(str(p.name), tuple(_term_name(t) for t in p.terms))

    def condition(self, formula, pos: list, neg: list, eq: list) -> None:
        from pddl.logic.base import And, Not, Or
        from pddl.logic.predicates import EqualTo, Predicate

        if formula is None or (isinstance(formula, Or) and not formula.operands):
            return  # no precondition, or `()`
        if isinstance(formula, And):
            for sub in formula.operands:
                self.condition(sub, pos, neg, eq)
        elif isinstance(formula, Predicate):
            pos.append(self.atom(formula))
        elif isinstance(formula, EqualTo):
            eq.append((_term_name(formula.left), _term_name(formula.right), True))
        elif isinstance(formula, Not) and isinstance(formula.argument, Predicate):
            neg.append(self.atom(formula.argument))
        elif isinstance(formula, Not) and isinstance(formula.argument, EqualTo):
            arg = formula.argument
            eq.append((_term_name(arg.left), _term_name(arg.right), False))
        else:
            raise self.fail(f"the condition {formula}")

    def effect(self, formula, add: list, delete: list, costs: list) -> None:
        from pddl.logic.base import And, Not, Or
        from pddl.logic.functions import Increase, NumericFunction, NumericValue
        from pddl.logic.predicates import Predicate

        if formula is None or (isinstance(formula, Or) and not formula.operands):
            return  # no effect, or `()`
        if isinstance(formula, And):
            for sub in formula.operands:
                self.effect(sub, add, delete, costs)
        elif isinstance(formula, Predicate):
            add.append(self.atom(formula))
        elif isinstance(formula, Not) and isinstance(formula.argument, Predicate):
            delete.append(self.atom(formula.argument))
        elif isinstance(formula, Increase) and isinstance(formula.operands[1], NumericValue):
            value = formula.operands[1].value
            cost = exact_integer(value)
            if cost is None:
                raise InputError(
                    f"the action cost in {self.where} has a decimal point and is 2^53 or more, too large to be "
                    "read exactly that way; write it as an integer",
                    file=self.file,
                    line=line_of(self.text, max(self.text.find("(increase", self.offset), self.offset)),
                )
            costs.append(cost)
        elif isinstance(formula, Increase) and isinstance(formula.operands[1], NumericFunction):
            costs.append(self.atom(formula.operands[1]))
        else:
            raise self.fail(f"the effect {formula}")


def exact_integer(value: int | float) -> int | None:
    """A number read by the `pddl` package as an exact integer (`5`, `5.0`); None if a float cannot be exact."""
    if isinstance(value, int):
        return value
    if math.isfinite(value) and value.is_integer() and abs(value) < 2**53:  # below 2^53 a float is exact
        return int(value)
    return None


def _convert_domain(parsed, readable: ReadableDomain, file: str) -> Domain:
    """Our model of the package's domain, with what `pddl_compat` rewrote read back."""
    text, placeholder = readable.shown, readable.placeholder

    def typed(term) -> TypedName:
        return TypedName(_term_name(term), _type_tags(term, placeholder))

    parents = []
    for t, parent in (parsed.types or {}).items():
        if str(t) not in (OBJECT, placeholder):
            parents.append((str(t), str(parent) if parent else OBJECT))  # a parent is never the placeholder
    types = TypeHierarchy(tuple(sorted(parents)))

    requirements = frozenset(":" + str(r.value).lstrip(":") for r in parsed.requirements) - readable.added
    if parents:
        requirements |= {":typing"}  # implied by (:types ...), as planners read it (IPC miconic omits it)
    if ":action-costs" in requirements:
        requirements -= {":numeric-fluents"}  # the package wants it beside cost functions; we do not

    constants = tuple(sorted((typed(c) for c in parsed.constants), key=lambda c: c.name))

    # Declarations are sets in PDDL: predicates and operators are kept sorted by name,
    # so that the same model read from differently ordered files compares equal.
    predicates = tuple(
        sorted(
            (PredicateDef(str(p.name), tuple(typed(t) for t in p.terms)) for p in parsed.predicates),
            key=lambda p: p.name,
        )
    )
    functions = tuple(
        sorted(
            (PredicateDef(str(f.name), tuple(typed(t) for t in f.terms)) for f in parsed.functions),
            key=lambda f: f.name,
        )
    )

    offsets = _section_offsets(text, ":action")
    operators = []
    for action in sorted(parsed.actions, key=lambda a: str(a.name)):
        name = str(action.name)
        conv = _FormulaConverter(text, file, offsets.get(name, 0), f"action '{name}'")
        pos: list[Atom] = []
        neg: list[Atom] = []
        eq: list[tuple[str, str, bool]] = []
        add: list[Atom] = []
        delete: list[Atom] = []
        costs: list = []
        conv.condition(action.precondition, pos, neg, eq)
        conv.effect(action.effect, add, delete, costs)
        if len(costs) > 1:
            raise conv.fail("more than one (increase (total-cost) ...) effect", "(increase")
        operators.append(
            Operator(
                name=name,
                parameters=tuple(typed(v) for v in action.parameters),
                pre=tuple(dict.fromkeys(pos)),
                pre_neg=tuple(dict.fromkeys(neg)),
                equalities=tuple(dict.fromkeys(eq)),
                add=tuple(dict.fromkeys(add)),
                delete=tuple(dict.fromkeys(delete)),
                cost=costs[0] if costs else (0 if ":action-costs" in requirements else 1),
            )
        )
    return Domain(
        name=str(parsed.name),
        requirements=requirements,
        types=types,
        constants=constants,
        predicates=predicates,
        functions=functions,
        operators=tuple(operators),
    )


def parse_domain_text(raw: str, file: str = "<domain>") -> Domain:
    """Parse and validate a domain given as text; `file` names it in errors."""
    text = _strip_comments(raw)
    if not text.strip():
        raise InputError("empty file, expected a PDDL domain", file=file)
    readable = readable_domain(text)
    with _nesting_guard(file):
        tree = _tree("domain", readable.text, file, readable.shown)
        for message, line in validation.sections_in_order(tree, "domain", file):
            warn_input(message, file, line)
        lenient = validation.check_domain_tree(tree, readable.shown, file)
        if lenient:  # read again with what the file uses declared, as planners read it
            for message, line in lenient.warnings():
                warn_input(message, file, line)
            constants = {name: t for name, (t, _, _) in lenient.constants.items()}
            readable = readable_domain(text, tuple(lenient.requirements), constants)
            tree = _tree("domain", readable.text, file, readable.shown)
            validation.sections_in_order(tree, "domain", file)
            validation.check_domain_tree(tree, readable.shown, file)
        domain = _convert_domain(_transform("domain", tree, file), readable, file)
    validation.check_domain(domain, readable.shown, file)
    return domain


def parse_domain(path: str | Path) -> Domain:
    """Read, parse and validate a PDDL domain file."""
    raw, file = read_source(path)
    return parse_domain_text(raw, file)


def _objects(entries: list[tuple[Token, list[Token]]]) -> tuple[TypedName, ...]:
    """The objects of the checked (:objects ...) list, by name (read from the tree: the `pddl` package's
    typed-list reader costs about 0.3 ms per object)."""
    objects = []
    for name, tokens in entries:
        types = {str(t) for t in tokens}
        objects.append(TypedName(str(name), (OBJECT,) if not types or OBJECT in types else tuple(sorted(types))))
    return tuple(sorted(objects, key=lambda o: o.name))


def _convert_problem(parsed, text: str, file: str, objects: tuple[TypedName, ...]) -> Problem:
    from pddl.logic.base import And, Not
    from pddl.logic.functions import EqualTo as NumEqualTo
    from pddl.logic.functions import NumericFunction, NumericValue
    from pddl.logic.predicates import Predicate

    def fail(what: str, token: str) -> UnsupportedFeatureError:
        pos = text.find(token)
        return UnsupportedFeatureError(
            f"{what} is not supported", file=file, line=line_of(text, pos) if pos >= 0 else None
        )

    init: set[Atom] = set()
    numeric: dict[Atom, int | float] = {}
    for fact in parsed.init:
        if isinstance(fact, Predicate):
            init.add(_FormulaConverter.atom(fact))
        elif isinstance(fact, NumEqualTo):
            target, value = fact.operands
            if isinstance(target, NumericFunction) and isinstance(value, NumericValue):
                atom = _FormulaConverter.atom(target)
                number = exact_integer(value.value)
                if number is None and not (math.isfinite(value.value) and not value.value.is_integer()):
                    raise InputError(
                        f"the value of {atom} has a decimal point and is 2^53 or more, too large to be read "
                        "exactly that way; write it as an integer",
                        file=file,
                        line=_value_line(text, atom),
                    )
                number = value.value if number is None else number  # a fraction: validation reports it
                if atom in numeric and numeric[atom] != number:
                    raise InputError(
                        f"{atom} is given two values, {' and '.join(map(str, sorted((numeric[atom], number))))}; "
                        "give each function value once",
                        file=file,
                        line=_value_line(text, atom, last=True),
                    )
                numeric[atom] = number
            else:
                raise fail(f"the initial numeric fact {fact}", "(=")
        else:
            raise fail(f"the initial fact {fact}", str(fact)[:10])

    goal_pos: list[Atom] = []
    goal_neg: list[Atom] = []

    def walk(formula) -> None:
        if isinstance(formula, And):
            for sub in formula.operands:
                walk(sub)
        elif isinstance(formula, Predicate):
            goal_pos.append(_FormulaConverter.atom(formula))
        elif isinstance(formula, Not) and isinstance(formula.argument, Predicate):
            goal_neg.append(_FormulaConverter.atom(formula.argument))
        else:
            raise fail(f"the goal formula {formula}", "(:goal")

    if parsed.goal is not None:
        walk(parsed.goal)
    return Problem(
        name=str(parsed.name),
        domain_name=str(parsed.domain_name),
        objects=objects,
        init=frozenset(init),
        goal=tuple(dict.fromkeys(goal_pos)),
        goal_neg=tuple(dict.fromkeys(goal_neg)),
        numeric_init=tuple(sorted(numeric.items())),
        metric=parsed.metric is not None,  # (:metric minimize (total-cost)), the only one allowed
    )


def _value_line(text: str, atom: Atom, last: bool = False) -> int | None:
    """The line of the (first or last) `(= (f a b) N)` giving a value to `atom`."""
    pattern = r"\(\s*=\s*\(\s*" + r"\s+".join(map(re.escape, (atom.predicate, *atom.args))) + r"\s*\)"
    found = list(re.finditer(pattern, text))
    if not found:
        return None
    return line_of(text, (found[-1] if last else found[0]).start())


_PAREN = re.compile(r"[()]")
_TOKEN = re.compile(r"[()]|[^\s()]+")
_INIT = re.compile(r"\(\s*:init(?![^\s()])")
_PLAIN_AT = re.compile(r"\s*(\(\s*[a-z][a-z0-9_-]*(?:\s+[a-z][a-z0-9_-]*)*\s*\))")  # names only (the grammar's NAME)


@cache
def _keywords() -> frozenset[str]:
    """The grammar's literal terminals (`and`, `not`, `object`, ...): a name among them is left to the grammar."""
    return frozenset(t.pattern.value for t in _grammar().terminals if t.pattern.type == "str")


def _split_init(text: str) -> tuple[str, frozenset[Atom]]:
    """The problem text with the plain facts of its (:init ...) blanked (lines kept), and those facts.

    A plain fact, `(p a b)` of names only, is what the grammar would read as the atom p(a, b); the
    grammar's pure-Python parser costs about 0.1 ms per element (20,000 facts: 2 s, 200,000 repeats
    of one: 24 s), so they are read here and the grammar reads the rest, repeats of it blanked too (a
    start state is a set). Unbalanced text is left as it is (the parser reports it)."""
    start = _INIT.search(text)
    if start is None:
        return text, frozenset()
    keywords = _keywords()
    plain: dict[str, Atom | None] = {}  # each plain element's text: its fact (None: a keyword among its names)
    seen: set[tuple[str, ...]] = set()
    blanked: list[tuple[int, int]] = []
    at = start.end()
    while True:
        m = _PLAIN_AT.match(text, at)
        if m is not None:  # the common case: one regular expression per fact
            element = m.group(1)
            if element not in plain:
                names = element[1:-1].split()
                plain[element] = Atom(names[0], tuple(names[1:])) if keywords.isdisjoint(names) else None
            opened, end = m.span(1)
            if plain[element] is not None:
                blanked.append((opened, end))
                at = end
                continue
        else:
            m = _PAREN.search(text, at)
            if m is None:
                return text, frozenset()  # unbalanced
            if m.group() == ")":
                break  # the end of (:init ...)
            opened, end = m.start(), _closing(text, m.start())
            if end is None:
                return text, frozenset()
        key = tuple(_TOKEN.findall(text, opened, end))  # an element the grammar reads, once
        if key in seen:
            blanked.append((opened, end))
        else:
            seen.add(key)
        at = end
    parts, at = [], 0
    for a, b in blanked:
        part = text[a:b]
        parts += [text[at:a], " " * len(part) if "\n" not in part else re.sub(r"[^\n]", " ", part)]
        at = b
    facts = frozenset(f for f in plain.values() if f is not None)
    return "".join(parts) + text[at:], facts


def _closing(text: str, opened: int) -> int | None:
    """The offset after the parenthesis closing the one at `opened`, or None when it is never closed."""
    depth = 0
    for m in _PAREN.finditer(text, opened):
        depth += 1 if m.group() == "(" else -1
        if depth == 0:
            return m.end()
    return None


def parse_problem_text(raw: str, domain: Domain, file: str = "<problem>") -> Problem:
    """Parse a problem given as text and validate it against `domain`."""
    text = _strip_comments(raw)
    if not text.strip():
        raise InputError("empty file, expected a PDDL problem", file=file)
    grammar_text, facts = _split_init(text)
    with _nesting_guard(file):
        tree = _tree("problem", grammar_text, file)
        validation.sections_in_order(tree, "problem", file)  # a problem's order is anyone's: no warning
        objects = _objects(validation.check_problem_tree(tree, text, domain, file))
        tree.children = [c for c in tree.children if not (isinstance(c, Tree) and c.data == "objects")]
        problem = _convert_problem(_transform("problem", tree, file), text, file, objects)
    problem = replace(problem, init=problem.init | facts, file=file)
    validation.check_problem(problem, domain, text, file)
    return problem


def parse_problem(path: str | Path, domain: Domain) -> Problem:
    """Read, parse and validate a PDDL problem file against `domain`."""
    raw, file = read_source(path)
    return parse_problem_text(raw, domain, file)


# --- writing ---------------------------------------------------------------


def _pddl_term(name: str, types: dict[str, tuple[str, ...]] | None = None):
    from pddl.logic.terms import Constant, Variable

    if name.startswith("?"):
        tags = types.get(name, ()) if types else ()
        return Variable(name[1:], [t for t in tags if t != OBJECT])
    return Constant(name)


def _pddl_atom(atom: Atom, types: dict[str, tuple[str, ...]] | None = None):
    from pddl.logic.predicates import Predicate

    return Predicate(atom.predicate, *(_pddl_term(a, types) for a in atom.args))


def _single_type(obj: TypedName) -> str | None:
    return None if obj.types == (OBJECT,) else obj.types[0]


def _variables(parameters: tuple[TypedName, ...]) -> list:
    """The `pddl` variables of a typed list; those of type object before a typed one say `- object`.

    The package's formatter writes a variable without types bare, so `(p ?r - object ?b - box)`
    would come out as `(p ?r ?b - box)`, where ?r is a box.
    """
    from pddl.logic.terms import Variable

    last_typed = max((i for i, p in enumerate(parameters) if p.types != (OBJECT,)), default=-1)
    return [
        Variable(p.name.lstrip("?"), [t for t in p.types if t != OBJECT or i < last_typed])
        for i, p in enumerate(parameters)
    ]


def _requirements(names: frozenset[str]):
    from pddl.requirements import Requirements

    by_value = {str(r.value).lstrip(":"): r for r in Requirements}
    return [by_value[n.lstrip(":")] for n in sorted(names) if n.lstrip(":") in by_value]


def domain_to_pddl(domain: Domain) -> str:
    """PDDL text of `domain`, written with the `pddl` package's formatter."""
    from pddl.action import Action
    from pddl.core import Domain as PDomain
    from pddl.formatter import domain_to_string
    from pddl.logic.base import And, Not
    from pddl.logic.functions import Increase, NumericFunction, NumericValue
    from pddl.logic.predicates import EqualTo, Predicate
    from pddl.logic.terms import Constant

    predicates = [Predicate(p.name, *_variables(p.parameters)) for p in domain.predicates]
    functions = {NumericFunction(f.name, *_variables(f.parameters)): "number" for f in domain.functions}
    if domain.has_action_costs and not any(f.name == "total-cost" for f in domain.functions):
        functions[NumericFunction("total-cost")] = "number"
    actions = []
    for op in domain.operators:
        types = {p.name: p.types for p in op.parameters}
        pre = [_pddl_atom(a, types) for a in op.pre]
        pre += [Not(_pddl_atom(a, types)) for a in op.pre_neg]
        for left, right, positive in op.equalities:
            eq = EqualTo(_pddl_term(left, types), _pddl_term(right, types))
            pre.append(eq if positive else Not(eq))
        eff = [_pddl_atom(a, types) for a in op.add] + [Not(_pddl_atom(a, types)) for a in op.delete]
        if domain.has_action_costs:
            amount = (
                NumericValue(op.cost)
                if isinstance(op.cost, int)
                else NumericFunction(op.cost.predicate, *(_pddl_term(a, types) for a in op.cost.args))
            )
            eff.append(Increase(NumericFunction("total-cost"), amount))
        actions.append(
            Action(
                op.name,
                _variables(op.parameters),
                precondition=And(*pre),
                effect=And(*eff),
            )
        )
    requirements = set(domain.requirements)
    if domain.types.parents:
        requirements.add(":typing")
    if functions:
        requirements.add(":numeric-fluents")  # the `pddl` package wants it for cost functions
    pdomain = PDomain(
        domain.name,
        requirements=_requirements(frozenset(requirements)),
        types=dict(domain.types.parents) or None,  # with `object` as a parent, so that it is a type
        constants=[Constant(c.name, _single_type(c)) for c in domain.constants],
        predicates=predicates,
        functions=functions or None,
        actions=actions,
    )
    text = domain_to_string(pdomain)
    # Only :action-costs is ours to declare; the flag above was for the writer.
    if ":action-costs" in domain.requirements:
        text = text.replace(" :numeric-fluents", "").replace(":numeric-fluents ", "")
    return text + "\n"


def problem_to_pddl(problem: Problem, domain: Domain) -> str:
    """PDDL text of `problem`, written with the `pddl` package's formatter."""
    from pddl.core import Problem as PProblem
    from pddl.formatter import problem_to_string
    from pddl.logic.base import And, Not
    from pddl.logic.functions import EqualTo as NumEqualTo
    from pddl.logic.functions import Metric, NumericFunction, NumericValue
    from pddl.logic.terms import Constant

    init = [_pddl_atom(a) for a in sorted(problem.init)]
    for atom, value in problem.numeric_init:
        number = int(value) if value == int(value) else value
        init.append(NumEqualTo(NumericFunction(atom.predicate, *map(Constant, atom.args)), NumericValue(number)))
    goal_parts = [_pddl_atom(a) for a in problem.goal] + [Not(_pddl_atom(a)) for a in problem.goal_neg]
    pproblem = PProblem(
        problem.name,
        domain_name=problem.domain_name,
        objects=[Constant(o.name, _single_type(o)) for o in problem.objects],
        init=init,
        goal=And(*goal_parts) if len(goal_parts) != 1 else goal_parts[0],
        metric=Metric(NumericFunction("total-cost"), Metric.MINIMIZE) if problem.metric else None,
    )
    return problem_to_string(pproblem) + "\n"
