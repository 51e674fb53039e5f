"""Valid PDDL domains that the `pddl` package (0.5.1) refuses, rewritten into text it reads.

Each rewrite is stated in the terms of the PDDL language alone (never the package's
grammar rules), keeps every line where it was (text is inserted within a line, never
across lines), and is undone when `pddl_io` converts the package's objects:

- `object` as a type (`?r - object`, `c - object`, `(either box object)`): the package
  knows no type `object` unless it is declared, and refuses to declare it (a keyword).
  Outside (:types ...) it becomes a placeholder type of the same length, declared
  last in (:types ...) (so a root type), and read back as `object`.
- a type declared twice in (:types ...), once under `object` (IPC storage:
  `area - object` and `area - surface`): the package refuses the repetition; the
  declaration under `object` says nothing more and is blanked out.
- types used without the requirement :typing (IPC miconic declares only :strips):
  :typing is added, and `pddl_io` records it as implied when the domain has types.
- :action-costs without :numeric-fluents: the package wants :numeric-fluents for a
  cost function; it is added, and dropped again on conversion.
- an action without :precondition or :effect (both optional in PDDL): the package
  cannot build it; an empty `()` one is added.
- requirements and constants a domain uses without declaring them, as Fast Downward's
  translator reads them (`validation.Lenient`, found on a first parse): the requirements
  are declared, the constants added to (:constants ...) (a new one after (:types ...)),
  and they stay in the model, as if the file had declared them.

The text given is already lower-cased with comments blanked out (`pddl_io`). Each
rewrite is one linear pass; none moves a line, so the parser's lines are the file's.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from itertools import count

from concretize.strips.model import OBJECT

_END = r"(?![a-z0-9_\-])"  # the end of a name: PDDL names are letters, digits, '-' and '_'
_NAME_CHARS = frozenset("abcdefghijklmnopqrstuvwxyz0123456789-_")
_EITHER = re.compile(r"\(\s*either" + _END + r"[^()]*\)")
_OBJECT_WORD = re.compile(r"(?<![a-z0-9_\-])object" + _END)
_OBJECT_END = re.compile(r"object" + _END)
_DOMAIN_DEF = re.compile(r"\(\s*define\s*\(\s*domain\s+[^\s()]+\s*\)")
_REQUIREMENTS = re.compile(r"\(\s*:requirements" + _END)
_TYPES = re.compile(r"\(\s*:types" + _END)
_ACTION = re.compile(r":action" + _END)  # not :action-costs
_ACTION_WORDS = re.compile(r"[()]|:(?:action|parameters|precondition|effect)" + _END)
_WORD = re.compile(r"[^\s()]+")


@dataclass(frozen=True)
class ReadableDomain:
    """A domain's text as the `pddl` package can read it, and how to read its objects back.

    `text` goes to the parser; `shown` has the same offsets with `object` in place of
    the placeholder, for messages and line look-ups; `added` are the requirements the
    rewrite declared that the file does not.
    """

    text: str
    shown: str
    placeholder: str | None
    added: frozenset[str]


def readable_domain(
    text: str, implied: tuple[str, ...] = (), constants: dict[str, str] | None = None
) -> ReadableDomain:
    """Rewrite a lower-cased, comment-free domain into text the `pddl` package reads (see the module);
    `implied` requirements and `constants` (name -> type) are declared as if the file did."""
    unchanged = ReadableDomain(text, text, None, frozenset())  # for what the parser will refuse anyway
    define = _DOMAIN_DEF.search(text)
    if define is None:  # not a domain: the parser says what it is
        return unchanged
    types = _TYPES.search(text, define.end())
    types_end = text.find(")", types.end()) if types else -1
    if types and (types_end < 0 or "(" in text[types.end() : types_end]):
        return unchanged
    edits: list[tuple[int, int, str]] = []  # (start, end, replacement), the text between replaced
    if types:
        edits += _redundant_type_declarations(text, types.end(), types_end)
    placeholder = _placeholder(text) if "object" in text else None
    after_types = types_end if types else define.end()
    object_types = _object_types(text, after_types, placeholder) if placeholder else []
    edits += object_types
    if not object_types:
        placeholder = None
    requirements = _REQUIREMENTS.search(text, define.end())
    requirements_end = text.find(")", requirements.end()) if requirements else -1
    if requirements and (requirements_end < 0 or "(" in text[requirements.end() : requirements_end]):
        return unchanged
    declared = set(_WORD.findall(text, requirements.end(), requirements_end)) if requirements else set()
    if requirements and not declared:
        return unchanged  # (:requirements) needs one
    added = [":typing"] if ":typing" not in declared else []
    if ":action-costs" in declared and ":numeric-fluents" not in declared:
        added.append(":numeric-fluents")
    declare = [*added, *(r for r in implied if r not in declared)]
    if requirements:
        if declare:
            edits.append((requirements.end(), requirements.end(), " " + " ".join(declare)))
        declaration_at = requirements_end + 1
    else:
        edits.append((define.end(), define.end(), f" (:requirements {' '.join(declare)})"))
        declaration_at = define.end()
    if placeholder:
        if types:
            edits.append((types_end, types_end, f" {placeholder}"))
        else:
            edits.append((declaration_at, declaration_at, f" (:types {placeholder})"))
    if constants:
        edits.append(_constants_edit(text, constants, types_end + 1 if types else declaration_at))
    edits += _empty_action_parts(text, define.end())
    rewritten = _apply(text, edits)
    shown = rewritten.replace(placeholder, OBJECT) if placeholder else rewritten
    return ReadableDomain(rewritten, shown, placeholder, frozenset(added))


_CONSTANTS = re.compile(r"\(\s*:constants" + _END)


def _constants_edit(text: str, constants: dict[str, str], after_types: int) -> tuple[int, int, str]:
    """`constants` (name -> type; `object` untyped) into (:constants ...), or a new section after (:types ...)."""
    entries = " ".join(name if t == OBJECT else f"{name} - {t}" for name, t in constants.items())
    section = _CONSTANTS.search(text)
    if section:
        close = text.find(")", section.end())
        return (close, close, f" {entries}")
    return (after_types, after_types, f" (:constants {entries})")


def _placeholder(text: str) -> str:
    """A type name as long as `object` that `text` does not contain."""
    return next(name for name in (f"obj{i:03d}" for i in count()) if name not in text)


def _object_types(text: str, start: int, placeholder: str) -> list[tuple[int, int, str]]:
    """Every `object` in a type position after `start` (the end of (:types ...)), as the placeholder."""
    starts = {m.start() for m in _OBJECT_END.finditer(text, start) if _after_dash(text, m.start())}
    if "either" in text:
        for either in _EITHER.finditer(text, start):
            starts.update(m.start() for m in _OBJECT_WORD.finditer(text, either.start(), either.end()))
    return [(at, at + len(OBJECT), placeholder) for at in sorted(starts)]


def _after_dash(text: str, at: int) -> bool:
    """Whether `text[at:]` follows a type separator `-` (a `-` that does not end a name)."""
    i = at - 1
    while i >= 0 and text[i].isspace():
        i -= 1
    return i >= 0 and text[i] == "-" and (i == 0 or text[i - 1] not in _NAME_CHARS)


def _redundant_type_declarations(text: str, start: int, end: int) -> list[tuple[int, int, str]]:
    """Blank out the declarations of a type under `object` when it is declared under one other type too.

    Only those: a type declared twice under the same type, or under two other types, is
    left for `validation` to report.
    """
    groups: list[tuple[list[re.Match], list[re.Match]]] = []  # (names, [separator, parent])
    names: list[re.Match] = []
    words = iter(list(_WORD.finditer(text, start, end)))
    for word in words:
        if word.group() != "-":
            names.append(word)
            continue
        parent = next(words, None)
        groups.append((names, [word, parent] if parent else [word]))
        names = []
    groups.append((names, []))  # the names without a type, of type object
    parents: dict[str, list[str]] = {}
    for names, tail in groups:
        for name in names:
            parents.setdefault(name.group(), []).append(tail[1].group() if len(tail) > 1 else OBJECT)
    edits: list[tuple[int, int, str]] = []
    for names, tail in groups:
        if (tail[1].group() if len(tail) > 1 else OBJECT) != OBJECT:
            continue
        dropped = [m for m in names if len([p for p in parents[m.group()] if p != OBJECT]) == 1]
        edits += [(m.start(), m.end(), " " * len(m.group())) for m in dropped]
        if dropped and len(dropped) == len(names):  # the group is empty now: its `- object` goes too
            edits += [(m.start(), m.end(), " " * len(m.group())) for m in tail]
    return edits


def _empty_action_parts(text: str, start: int) -> list[tuple[int, int, str]]:
    """`:precondition ()` and `:effect ()` where an action (that has :parameters) has none."""
    actions = len(_ACTION.findall(text, start))
    if text.count(":precondition", start) == actions == text.count(":effect", start):
        return []  # each action has both (or one has two, which the parser reports)
    edits: list[tuple[int, int, str]] = []
    depth, action_depth, seen = 0, None, {}
    for m in _ACTION_WORDS.finditer(text, start):
        word = m.group()
        if word == "(":
            depth += 1
        elif word == ")":
            depth -= 1
            if action_depth is not None and depth < action_depth:  # the action's own ')'
                edits += _missing_parts(seen, m.start())
                action_depth = None
        elif word == ":action":
            action_depth, seen = depth, {}
        elif depth == action_depth:
            seen.setdefault(word, m.start())
    return edits


def _missing_parts(seen: dict[str, int], close: int) -> list[tuple[int, int, str]]:
    if ":parameters" not in seen:
        return []  # the parser reports it
    edits = []
    if ":precondition" not in seen:
        at = seen.get(":effect", close)
        edits.append((at, at, ":precondition () " if at != close else " :precondition ()"))
    if ":effect" not in seen:
        edits.append((close, close, " :effect ()"))
    return edits


def _apply(text: str, edits: list[tuple[int, int, str]]) -> str:
    """`text` with each (start, end, replacement) made; the edits do not overlap."""
    parts, at = [], 0
    for start, end, replacement in sorted(edits, key=lambda e: (e[0], e[1])):
        parts += [text[at:start], replacement]
        at = end
    return "".join([*parts, text[at:]])
