"""The checks the `pddl` package leaves out or reports unclearly, in two stages.

On the parse tree of the `pddl` grammar (which keeps lines), before the package's
transformer runs, `check_domain_tree` / `check_problem_tree` check requirements,
declared types, constants and names, and reject everything outside typed STRIPS
(docs/spec.md §1); `syntax_error` explains what the grammar refused (unbalanced parentheses,
unknown sections, unknown requirements) from the parser's state. After
conversion, `check_domain` / `check_problem` check the model: predicates, arities,
variables, objects and their types. Every failure is an `InputError` naming the file,
the line and the problem.

Where a domain evidently uses a requirement it does not declare (a negative precondition
without :negative-preconditions, an equality without :equality) or a constant it does not
declare in (:constants ...), the tree check does not refuse it: `check_domain_tree` returns
what it assumed (`Lenient`), which `pddl_io` declares (`pddl_compat`) and warns of, naming
the line, as Fast Downward's translator reads such files.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache

from lark import Token, Tree
from lark.exceptions import UnexpectedInput, UnexpectedToken

from concretize.errors import InputError, UnsupportedFeatureError, line_of
from concretize.strips.model import OBJECT, Atom, Domain, Operator, Problem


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
    fits = cache(domain.types.fits)  # a few pairs of types, asked once per argument of every fact
    for atom in sorted(problem.init):
        _check_ground_atom(domain, atom, objects, "the initial state", loc, init_start, fits)
    for atom in (*problem.goal, *problem.goal_neg):
        _check_ground_atom(domain, atom, objects, "the goal", loc, goal_start, fits)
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
        if not isinstance(value, int) or value < 0:
            shown = value if isinstance(value, int) else f"{value:g}"
            raise loc.error(
                f"action cost value {shown} of {atom} must be a non-negative integer",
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
    fits: Callable[[tuple[str, ...], tuple[str, ...]], bool],
) -> None:
    if not domain.has_predicate(atom.predicate):
        raise loc.error(f"undeclared predicate '{atom.predicate}' in {where}", _atom_pattern(atom), start)
    decl = domain.predicate(atom.predicate)
    if decl.arity != len(atom.args):
        raise loc.error(
            f"predicate '{atom.predicate}' takes {decl.arity} argument(s), {where} gives {len(atom.args)} in {atom}",
            _atom_pattern(atom),
            start,
        )
    for i, (name, expected) in enumerate(zip(atom.args, decl.parameters, strict=True)):
        if name not in objects:
            raise loc.error(f"unknown object '{name}' in {atom} in {where}", _atom_pattern(atom), start)
        if not fits(objects[name], expected.types):
            raise loc.error(
                f"object '{name}' of type {_types(objects[name])} cannot be argument {i + 1} of "
                f"'{atom.predicate}' (expects {_types(expected.types)}) in {where}",
                _atom_pattern(atom),
                start,
            )


# --- checks on the `pddl` grammar's parse tree, before its transformer runs ---
#
# The `pddl` package rejects some inputs with messages that name neither the line
# nor the construct (missing requirements, undeclared types or constants, duplicate
# names, misplaced sections), silently merges others (an action defined twice) and
# accepts more than typed STRIPS. `syntax_error` explains what its grammar refused,
# from the parser's state where it stopped; `check_domain_tree` / `check_problem_tree`
# check what the grammar accepted, on its parse tree, which carries the lines.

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
}
_EFFECT_FEATURES = {
    "when": "a conditional effect (when ...)",
    "forall": "a universal effect (forall ...)",
    "oneof": "a non-deterministic effect (oneof ...)",
}
# The sections of each kind of file, in the grammar's order.
_ORDER = {
    "domain": (":requirements", ":types", ":constants", ":predicates", ":functions", ":action"),
    "problem": (":domain", ":requirements", ":objects", ":init", ":goal", ":metric"),
}
_REQUIRED = (":domain", ":init", ":goal")
_UNSUPPORTED_SECTIONS = {
    ":derived": "derived predicates (:derived ...)",
    ":durative-action": "durative actions (:durative-action ...)",
    ":constraints": "constraints (:constraints ...)",
}
_SECTION_WORDS = frozenset((*_ORDER["domain"], *_ORDER["problem"], *_UNSUPPORTED_SECTIONS))
_FUNCTION_RULES = frozenset({"atomic_function_skeleton", "f_head", "basic_function_term"})  # total-cost is a name
_WORD = re.compile(r"[()]|[^\s()]+")


def _is(item: object, *types: str) -> bool:
    return isinstance(item, Token) and item.type in types


def _line(node: Tree | Token) -> int | None:
    return node.line if isinstance(node, Token) else getattr(node.meta, "line", None)


def _is_keyword(token: Token) -> bool:
    from pddl.parser.symbols import ALL_SYMBOLS

    return str(token) in ALL_SYMBOLS


def _open_parens(stack: list) -> list[int]:
    """The indices of the '(' on the parser's value stack that are not closed yet."""
    opened: list[int] = []
    for i, item in enumerate(stack):
        if _is(item, "LPAR"):
            opened.append(i)
        elif _is(item, "RPAR") and opened:
            opened.pop()
    return opened


def _section_word(item: object) -> str | None:
    """`:init` for a section on the value stack, whole (a tree) or still open (its keyword)."""
    if isinstance(item, Tree) and len(item.children) > 1 and _is(item.children[0], "LPAR"):
        item = item.children[1]
    return str(item) if isinstance(item, Token) and item in _SECTION_WORDS else None


def _at(stack: list, i: int) -> object:
    """`stack[i]`, or None past its end."""
    return stack[i] if i < len(stack) else None


def _describe(stack: list, i: int) -> str:
    """`(:action move ...)`, `(:objects ...)`, `(and ...)`: the list opened at `stack[i]`."""
    head = _at(stack, i + 1)
    if not isinstance(head, Token) or _is(head, "LPAR", "RPAR"):
        return "(...)"
    name = _at(stack, i + 2) if head == ":action" else None
    return f"({head} {name} ...)" if _is(name, "NAME") else f"({head} ...)"


def _nested_and(where: str) -> str:
    return f"(and ...) inside (and ...) in {where}: the `pddl` grammar wants the literals of an effect in one (and ...)"


def _expected(exc: UnexpectedInput, terminals: dict[str, str]) -> str:
    """`, expected ')' or a name`: what the grammar would have read instead, when that is short."""
    names = getattr(exc, "expected", None) or getattr(exc, "allowed", None) or ()
    shown = sorted(terminals[n] for n in names if n in terminals)
    if not shown or len(shown) != len(names) or len(shown) > 3:
        return ""
    return ", expected " + " or ".join(shown)


def syntax_error(exc: UnexpectedInput, text: str, file: str, kind: str, terminals: dict[str, str]) -> InputError:
    """What the `pddl` grammar refused, explained from the parser's state where it stopped.

    `terminals` describes the grammar's terminals by name, to say what was expected.
    """
    stop = _Stop(exc, text, file, kind)
    return stop.unbalanced() or stop.misplaced_section() or stop.in_section(terminals)


class _Stop:
    """Where the grammar stopped: the parser's value stack, and the words of the text from there."""

    def __init__(self, exc: UnexpectedInput, text: str, file: str, kind: str) -> None:
        parser = getattr(exc, "interactive_parser", None)
        self.exc, self.text, self.file, self.kind = exc, text, file, kind
        self.stack = list(parser.parser_state.value_stack) if parser else []
        self.opened = _open_parens(self.stack)
        at_end = isinstance(exc, UnexpectedToken) and exc.token.type == "$END"
        self.words = [] if at_end else _WORD.findall(text, exc.pos_in_stream or 0)[:2]
        self.word = self.words[0] if self.words else ""
        self.line = exc.line if isinstance(exc.line, int) and exc.line > 0 else None
        # The head of a list just opened (after the '(' refused, or after the last '(' read), and its line.
        self.head, self.paren, self.around = None, self.line, self.opened
        if self.word == "(" and len(self.words) > 1:
            self.head = self.words[1]
        elif self.stack and _is(self.stack[-1], "LPAR"):
            self.head, self.paren, self.around = self.word, self.stack[-1].line, self.opened[:-1]

    def error(self, message: str, line: int | None) -> InputError:
        return InputError(message, file=self.file, line=line)

    def unsupported(self, what: str, line: int | None) -> UnsupportedFeatureError:
        return UnsupportedFeatureError(f"{what} not supported {_STRIPS_ONLY}", file=self.file, line=line)

    def unbalanced(self) -> InputError | None:
        """The file ends inside a list, a list is not closed before the next section, or `)` closes too much."""
        stack, opened = self.stack, self.opened
        if not self.words:
            if not opened:
                return self.error(f"no PDDL {self.kind} in the file (expected (define ({self.kind} NAME) ...))", None)
            what = _describe(stack, opened[-1])
            return self.error(f"{what} opened here is never closed (the file ends first)", stack[opened[-1]].line)
        if stack and not opened:
            closing = next(item for item in reversed(stack) if _is(item, "RPAR"))
            follows = f"but '{self.word}' follows at line {self.line} (one ')' too many?)"
            return self.error(f"the {self.kind} definition is closed on this line, {follows}", closing.line)
        if self.head in _SECTION_WORDS and len(self.around) > 1:
            innermost = self.around[-1]
            what = f"{_describe(stack, innermost)} opened here is not closed before ({self.head} ...)"
            return self.error(f"{what} at line {self.line}", stack[innermost].line)
        return None

    def misplaced_section(self) -> InputError | None:
        """A section that is unknown, unsupported, repeated, out of order or missing; a domain read as a problem."""
        kind, head, paren = self.kind, self.head, self.paren
        if head in ("domain", "problem") and head != kind and len(self.around) == 1:
            return self.error(f"this file is a PDDL {head}, not a {kind}", paren)
        order, seen = _ORDER[kind], [_section_word(item) for item in self.stack]
        if self.word == ")" and len(self.opened) == 1:
            missing = [s for s in order if s in _REQUIRED and s not in seen]
            return self.error(f"the {kind} has no ({missing[0]} ...) section", None) if missing else None
        if not (head and head.startswith(":") and len(self.around) == 1):
            return None
        if head in _UNSUPPORTED_SECTIONS:
            return self.unsupported(f"{_UNSUPPORTED_SECTIONS[head]} are", paren)
        if head not in order:
            return self.error(f"unknown section ({head} ...) in a PDDL {kind}", paren)
        if head in seen:
            return self.error(f"a second ({head} ...) section; a PDDL {kind} has at most one", paren)
        missing = [s for s in order[: order.index(head)] if s in _REQUIRED and s not in seen]
        if missing:  # perhaps it comes later
            later = re.compile(r"\(\s*" + re.escape(missing[0]) + r"[\s()]").search(self.text, self.exc.pos_in_stream)
            if later is None:
                return self.error(f"the {kind} has no ({missing[0]} ...) section", None)
            head, paren = missing[0], line_of(self.text, later.start())
        first = "(define (domain NAME)" if kind == "domain" else "(define (problem NAME) (:domain NAME)"
        return self.error(f"({head} ...) is out of place: a {kind} starts {first}, its other sections follow", paren)

    def in_section(self, terminals: dict[str, str]) -> InputError:
        """What went wrong inside a section: requirements, action keys, goal, costs, keywords, or the grammar's view."""
        stack, opened, word, line = self.stack, self.opened, self.word, self.line
        section = _describe(stack, opened[1]) if len(opened) > 1 else None
        if section == "(:requirements ...)" and word.startswith(":"):
            if word in _UNSUPPORTED_REQUIREMENTS:
                return self.unsupported(f"requirement {word} ({_UNSUPPORTED_REQUIREMENTS[word]}) is", line)
            return self.error(f"unknown requirement {word}", line)
        if word in (":parameters", ":precondition", ":effect") and section and section.startswith("(:action"):
            if "PARAMETERS" in (getattr(self.exc, "expected", None) or ()):
                return self.error(f"{section} needs :parameters before {word} (write :parameters () for none)", line)
            return self.error(
                f"{word} is out of place in {section}: the order is :parameters, :precondition, :effect", line
            )
        if section == "(:goal ...)" and len(opened) == 2:
            return self.error("(:goal ...) must hold exactly one formula, e.g. (and ...)", line)
        inner = _at(stack, opened[-1] + 1) if len(opened) > 1 else None
        if word.startswith("-") and (_is(inner, "INCREASE") or (_is(inner, "EQUAL_OP") and self.kind == "problem")):
            amount = word if word != "-" or len(self.words) < 2 else "-" + self.words[1]
            if _is(inner, "EQUAL_OP"):
                return self.error(
                    f"the value {amount} in (:init ...) is negative (it must be a non-negative number)", line
                )
            where = f"the effect of action '{_at(stack, opened[1] + 2)}'"
            return self.error(f"the action cost {amount} in {where} is negative (costs must be non-negative)", line)
        where = f" in {section}" if section else ""
        last = stack[-1] if stack else None
        if len(stack) > 1 and _is(stack[-2], "LPAR") and _is(last, "NAME") and _is_keyword(last):
            if last == "and" and any(_is(item, "EFFECT") for item in stack):
                return self.error(_nested_and(f"the effect of action '{_at(stack, opened[1] + 2)}'"), last.line)
            return self.error(f"syntax error{where}: ({last} ...) cannot stand here", last.line)
        return self.error(f"syntax error{where}: unexpected '{word}'{_expected(self.exc, terminals)}", line)


def _typed(items: list) -> list[tuple[Token, list[Token]]]:
    """The (name, types) pairs of a typed list of the tree; an untyped name has no types."""
    result: list[tuple[Token, list[Token]]] = []
    pending: list[Token] = []
    rest = iter(items)
    for item in rest:
        if not _is(item, "TYPE_SEP"):
            pending.append(item)
            continue
        type_def = next(rest)
        children = type_def.children if isinstance(type_def, Tree) else [type_def]
        result += [(name, [t for t in children if _is(t, "NAME", "OBJECT")]) for name in pending]
        pending = []
    return result + [(name, []) for name in pending]


@dataclass
class Lenient:
    """What a domain's tree check assumed rather than refused: requirements the domain uses without
    declaring them, and constants it uses without declaring them (name -> type), each with the first
    line that uses it."""

    requirements: dict[str, tuple[int | None, str]] = field(default_factory=dict)  # -> (line, the use)
    constants: dict[str, tuple[str, int | None, str]] = field(default_factory=dict)  # -> (type, line, where)

    def __bool__(self) -> bool:
        return bool(self.requirements or self.constants)

    def warnings(self) -> list[tuple[str, int | None]]:
        """(message, line) per assumption, in the order of the lines."""
        found = [
            (f"{use} needs the requirement {r}, which the domain does not declare; read as declared", line)
            for r, (line, use) in self.requirements.items()
        ]
        found += [
            (
                f"constant '{name}' in {where} is not declared in (:constants ...); read as a constant of type {t}",
                line,
            )
            for name, (t, line, where) in self.constants.items()
        ]
        return sorted(found, key=lambda w: (w[1] or 0, w[0]))


class _TreeChecks:
    """The checks shared by domains and problems, on one file's parse tree."""

    def __init__(self, tree: Tree, text: str, file: str, kind: str, inherited: frozenset[str] = frozenset()) -> None:
        self.text, self.file, self.kind = text, file, kind
        self.lenient = Lenient()
        self.signatures: dict[str, list[str]] = {}  # a domain's predicates: the first type of each argument
        self.sections = [c for c in tree.children if isinstance(c, Tree)]
        self.requirements = self.check_requirements() | inherited
        self.check_names()
        self.types: frozenset[str] = frozenset({OBJECT})
        self.constants: frozenset[str] | None = None  # None: in a problem, where names are objects

    def section(self, rule: str) -> Tree | None:
        return next((s for s in self.sections if s.data == rule), None)

    def error(self, message: str, node: Tree | Token) -> InputError:
        return InputError(message, file=self.file, line=_line(node))

    def unsupported(self, what: str, where: str, node: Tree, why: str = _STRIPS_ONLY) -> UnsupportedFeatureError:
        return UnsupportedFeatureError(f"{what} in {where} is not supported {why}", file=self.file, line=_line(node))

    def show(self, node: Tree) -> str:
        """The source of `node` on one line, e.g. `(not (free ?r))`."""
        source = " ".join(self.text[node.meta.start_pos : node.meta.end_pos].split())
        return re.sub(r"\(\s+", "(", re.sub(r"\s+\)", ")", source))

    def check_requirements(self) -> set[str]:
        """The requirements of the file; those the grammar knows and we do not support are rejected."""
        section = self.section("requirements")
        tokens = section.children[2:-1] if section else []
        names = {str(t) for t in tokens}
        for token in tokens:
            if token in _UNSUPPORTED_REQUIREMENTS and not (token == ":numeric-fluents" and ":action-costs" in names):
                what = f"requirement {token} ({_UNSUPPORTED_REQUIREMENTS[token]})"
                raise UnsupportedFeatureError(
                    f"{what} is not supported {_STRIPS_ONLY}", file=self.file, line=token.line
                )
        return names

    def check_names(self) -> None:
        """No name is a PDDL keyword (the `pddl` package refuses them), but for types named object and total-cost."""
        bad = [
            (token, section)
            for section in self.sections
            for sub in section.iter_subtrees()
            for token in sub.children
            if _is(token, "NAME")
            and _is_keyword(token)
            and not (token == "total-cost" and sub.data in _FUNCTION_RULES)
            and not (sub.data == "atomic_formula_term" and token is sub.children[1])  # see `atom`
            and not (token == OBJECT and section.data == "types")
        ]
        if bad:
            token, section = min(bad, key=lambda b: b[0].start_pos)
            name = "?" * (self.text[token.start_pos - 1] == "?") + token
            raise self.error(f"'{name}' is a PDDL keyword and cannot be a name in ({section.children[1]} ...)", token)

    def typed(self, node: Tree, noun: str, what: str) -> list[tuple[Token, list[Token]]]:
        """The entries of the typed list `node`: of declared types, each name once.

        Types without the requirement :typing are read as planners read them, as if it were declared.
        """
        entries = _typed(node.children)
        variables = node.data == "typed_list_variable"
        seen: dict[str, Token] = {}
        for name, types in entries:
            shown = f"?{name}" if variables else str(name)
            label = shown if variables else f"{noun} '{name}'"
            for t in types:
                if t not in self.types:
                    raise self.error(f"undeclared type '{t}' of {label} in {what}", t)
            if name in seen:
                first = seen[name].line
                raise self.error(f"{noun} '{shown}' is declared twice in {what} (first at line {first})", name)
            seen[name] = name
        return entries

    def condition(self, node: Tree, where: str) -> None:
        """A precondition or goal: literals and equalities in (and ...)."""
        kids = node.children
        if node.data == "atomic_formula_term":
            return self.atom(node, where)
        if len(kids) == 1:
            return self.condition(kids[0], where)  # gd -> its formula
        if len(kids) == 2:
            return None  # `()`
        head = str(kids[1])
        if head == "and":
            for sub in kids[2:-1]:
                self.condition(sub, where)
        elif head == "not":
            inner = kids[2].children[0]
            if not (isinstance(inner, Tree) and inner.data == "atomic_formula_term"):
                raise self.unsupported(
                    f"a negation of a compound formula (not ({kids[2].children[1]} ...))", where, node
                )
            if inner.children[1] != "=" and not self.requirements & {":negative-preconditions", ":adl"}:
                self.imply(":negative-preconditions", f"the negative literal {self.show(node)} in {where}", node)
            self.atom(inner, where)
        elif head in _CONDITION_FEATURES:
            raise self.unsupported(_CONDITION_FEATURES[head], where, node)
        else:
            raise self.unsupported(f"a numeric comparison ({head} ...)", where, node)
        return None

    def atom(self, node: Tree, where: str, effect: bool = False) -> None:
        """`(p a ?x)`, or `(= a ?x)` in a precondition: constants declared, equality allowed."""
        head = node.children[1]
        if _is(head, "NAME") and _is_keyword(head):  # where the grammar does not expect the keyword
            message = _nested_and(where) if effect and head == "and" else f"({head} ...) cannot stand in {where}"
            raise self.error(message, node)
        if head == "=":
            if effect:
                raise self.error(f"expected an atom in {where}, found {self.show(node)}", node)
            if self.constants is None:
                raise self.unsupported(f"the equality {self.show(node)}", where, node)
            if not self.requirements & {":equality", ":adl"}:
                self.imply(":equality", f"the equality {self.show(node)} in {where}", node)
        self.terms(node.children[2:-1], where, self.signatures.get(str(head), []))

    def imply(self, requirement: str, use: str, node: Tree) -> None:
        """A domain uses `requirement` without declaring it: assumed (`Lenient`); in a problem, an error."""
        if self.kind != "domain":
            raise self.error(f"{use} needs the requirement {requirement}", node)
        self.lenient.requirements.setdefault(requirement, (_line(node), use))

    def terms(self, terms: list, where: str, types: list[str] = ()) -> None:
        """Constants among `terms` are declared; in a domain, an undeclared one is assumed, of the type of its
        place in `types` (a predicate's argument types)."""
        for i, term in enumerate(terms):
            if isinstance(term, Tree) and self.constants is not None and term.children[0] not in self.constants:
                name = str(term.children[0])
                t = types[i] if i < len(types) else OBJECT
                self.lenient.constants.setdefault(name, (t, _line(term), where))


class _DomainChecks(_TreeChecks):
    """The checks of a domain's tree: declarations, then each action."""

    def check(self) -> None:
        self.check_types()
        constants = self.section("constants")
        entries = self.typed(constants.children[2], "constant", "(:constants ...)") if constants else []
        self.constants = frozenset(str(name) for name, _ in entries)
        self.check_declarations("predicates", "predicate")
        predicates = self.section("predicates")
        for item in (i for i in (predicates.children[2:-1] if predicates else []) if isinstance(i, Tree)):
            self.signatures[str(item.children[1])] = [
                str(types[0]) if types else OBJECT for _, types in _typed(item.children[2].children)
            ]
        self.check_declarations("functions", "function")
        actions: dict[str, Tree] = {}
        for section in self.sections:
            if section.data == "derived_predicates":
                raise UnsupportedFeatureError(
                    f"derived predicates (:derived ...) are not supported {_STRIPS_ONLY}",
                    file=self.file,
                    line=_line(section),
                )
            if section.data != "action_def":
                continue
            name = str(section.children[2])
            self.check_action(section, f"action '{name}'")
            if name in actions:
                raise self.error(f"action '{name}' is defined twice (first at line {_line(actions[name])})", section)
            actions[name] = section

    def check_types(self) -> None:
        section = self.section("types")
        if section is None:
            return
        entries = _typed(section.children[2].children)
        parents: dict[str, tuple[Token, str]] = {}
        for name, types in entries:
            parent = str(types[0]) if types else OBJECT
            if name == OBJECT and parent != OBJECT:
                raise self.error("the type 'object' cannot have a parent type", name)
            if name in parents:  # `pddl_compat` has dropped a second declaration under object
                first, first_parent = parents[name]
                note = f" as a subtype of {first_parent}, here of {parent}" if first_parent != parent else ""
                why = ": a type has one parent type" if note else ""
                raise self.error(
                    f"type '{name}' is declared twice in (:types ...) (first at line {first.line}{note}){why}", name
                )
            parents[str(name)] = (name, parent)
        for name, (token, _) in parents.items():
            chain, current = [name], parents[name][1]
            while current in parents and current not in chain:
                chain.append(current)
                current = parents[current][1]
            if current == name:
                raise self.error(f"cyclic type hierarchy: {' -> '.join([*chain, name])}", token)
        self.types = frozenset({OBJECT, *parents, *(p for _, p in parents.values())})

    def check_declarations(self, rule: str, noun: str) -> None:
        """(:predicates ...) or (:functions ...): each name once, its arguments typed; functions as costs only."""
        section = self.section(rule)
        if section is None:
            return
        items = section.children[2:-1] if rule == "predicates" else section.children[2].children
        seen: dict[str, Tree] = {}
        for item in (i for i in items if isinstance(i, Tree)):
            name = str(item.children[1])
            if name in seen:
                raise self.error(f"{noun} '{name}' is declared twice (first at line {_line(seen[name])})", item)
            seen[name] = item
            if noun == "function" and ":action-costs" not in self.requirements:
                if name == "total-cost":
                    raise self.error("the function (total-cost) needs the requirement :action-costs", item)
                raise UnsupportedFeatureError(
                    f"the function {self.show(item)} is not supported: functions are allowed only as action costs, "
                    "with the requirement :action-costs",
                    file=self.file,
                    line=_line(item),
                )
            self.typed(item.children[2], "argument", f"{noun} '{name}'")

    def check_action(self, action: Tree, where: str) -> None:
        self.typed(action.children[4].children[1], "parameter", f"the parameters of {where}")
        _, precondition, _, effect = action.children[5].children
        if precondition is not None:
            self.condition(precondition, f"the precondition of {where}")
        if effect is not None:
            self.effect(effect, f"the effect of {where}")

    def effect(self, node: Tree, where: str) -> None:
        """An effect: literals in (and ...), and the action cost."""
        kids = node.children
        if node.data == "num_effect":
            return self.cost(node, where)
        if node.data == "atomic_formula_term":
            return self.atom(node, where, effect=True)
        if len(kids) == 1:
            return self.effect(kids[0], where)
        if len(kids) == 2:
            return None  # `()`
        head = str(kids[1])
        if head == "and":
            for sub in kids[2:-1]:
                self.effect(sub, where)
        elif head == "not":
            self.effect(kids[2], where)
        else:
            raise self.unsupported(_EFFECT_FEATURES[head], where, node)
        return None

    def cost(self, node: Tree, where: str) -> None:
        """`(increase (total-cost) N)`, N a non-negative integer or a cost function."""
        op, target, amount = node.children[1:4]
        if op != "increase" or self.show(target) != "(total-cost)":
            raise self.unsupported(
                f"the numeric effect {self.show(node)}",
                where,
                node,
                "(numeric fluents are not; the only numeric effect allowed is (increase (total-cost) N))",
            )
        value = amount.children[0]
        if not isinstance(value, Tree):  # (+ ...), (- ...)
            raise self.unsupported(f"the computed action cost {self.show(amount)}", where, amount)
        if value.data == "f_head" and len(value.children) > 1:
            self.terms(value.children[2:-1], where)
        elif not re.fullmatch(r"\d+(\.0*)?", self.show(amount)):
            raise self.error(
                f"the action cost '{self.show(amount)}' in {where} is not a non-negative integer or a cost function",
                amount,
            )


# The grammar's order of the sections that have one; the others (a domain's actions) follow in theirs.
_GRAMMAR_ORDER = {
    "domain": ("requirements", "types", "constants", "predicates", "functions"),
    "problem": ("requirements", "objects", "init", "goal", "metric_spec"),
}
_HEAD = {"domain": 3, "problem": 4}  # `( define (domain NAME)` / `( define (problem NAME) (:domain NAME)`


def sections_in_order(tree: Tree, kind: str, file: str) -> list[tuple[str, int | None]]:
    """Put the sections of a parsed domain or problem in the grammar's order, in place (the package's
    transformer reads them in that order); returns (message, line) for each section that came out of
    that order. A section given twice, or a problem without (:init ...) or (:goal ...), is an error."""
    order = _GRAMMAR_ORDER[kind]
    head, body, tail = tree.children[: _HEAD[kind]], tree.children[_HEAD[kind] : -1], tree.children[-1:]
    found: dict[str, Tree] = {}
    moved: list[tuple[str, int | None]] = []
    latest: Tree | None = None  # the section of the highest rank so far, or an action
    for item in body:
        if not isinstance(item, Tree):
            continue
        rank = _rank(order, item)
        if item.data in found:
            raise InputError(
                f"a second {_shown(found[item.data])} section (the first at line {_line(found[item.data])}); "
                f"a PDDL {kind} has at most one",
                file=file,
                line=_line(item),
            )
        if item.data in order:
            found[item.data] = item
            if latest is not None and rank < _rank(order, latest):
                moved.append((f"{_shown(item)} comes after {_shown(latest)}; read in PDDL's order", _line(item)))
        if latest is None or rank > _rank(order, latest):
            latest = item
    if kind == "problem":
        for required in ("init", "goal"):
            if required not in found:
                raise InputError(f"the problem has no (:{required} ...) section", file=file)
    actions = [item for item in body if not (isinstance(item, Tree) and item.data in order)]
    tree.children = [*head, *(found[s] for s in order if s in found), *actions, *tail]
    return moved


def _rank(order: tuple[str, ...], section: Tree) -> int:
    return order.index(section.data) if section.data in order else len(order)


def _shown(section: Tree) -> str:
    """`(:types ...)`, `(:action NAME ...)`: how a message names a section."""
    word = section.children[1]
    if section.data == "action_def":
        return f"(:action {section.children[2]} ...)"
    return f"({word} ...)"


def check_domain_tree(tree: Tree, text: str, file: str) -> Lenient:
    """Check a domain's parse tree (the `pddl` grammar's, with positions) before the `pddl` transformer runs;
    returns what it assumed rather than refused (requirements and constants used, not declared)."""
    checks = _DomainChecks(tree, text, file, "domain")
    checks.check()
    return checks.lenient


def check_problem_tree(tree: Tree, text: str, domain: Domain, file: str) -> list[tuple[Token, list[Token]]]:
    """Check a problem's parse tree against `domain` before the `pddl` transformer runs; returns its
    objects, each with its types (none: untyped), of declared types and each named once."""
    checks = _TreeChecks(tree, text, file, "problem", domain.requirements)
    checks.types = domain.types.names
    objects = checks.section("objects")
    entries = [] if objects is None else checks.typed(objects.children[2], "object", "(:objects ...)")
    for fact in checks.section("init").children[2:-1]:
        literal = fact.children[0]
        if isinstance(literal, Tree) and len(literal.children) > 1:
            raise checks.error(
                f"the negative literal {checks.show(literal)} in (:init ...): the initial state lists only the facts "
                "that hold",
                literal,
            )
    checks.condition(checks.section("goal").children[2], "the goal")
    metric = checks.section("metric_spec")
    if metric is not None and checks.show(metric) != "(:metric minimize (total-cost))":
        raise UnsupportedFeatureError(
            f"the metric {checks.show(metric)} is not supported: the only metric is (:metric minimize (total-cost))",
            file=file,
            line=_line(metric),
        )
    return entries
