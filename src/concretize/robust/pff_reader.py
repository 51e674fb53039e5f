"""Reading a compiled problem back: `read_compiled` on the `domain.pddl` and `problem.pddl` that
`compile_pff.write_compiled` writes, in Probabilistic-FF's language (conditional effects, `cpt`s).

A reader of just that output, not of PDDL at large: `pddl_io` reads STRIPS and has no `when` or
`cpt`; the s-expressions here are read as nested lists, lower-cased, comments dropped.
"""

from __future__ import annotations

import re
from pathlib import Path

from concretize.errors import InputError
from concretize.robust.compile_pff import Action, Compiled, Cpt, Effect, Literal
from concretize.strips.model import Atom, PredicateDef, TypedName


def _sexpr(text: str, file: str):
    tokens = re.findall(r"\(|\)|[^\s()]+", re.sub(r";[^\n]*", "", text.lower()))
    stack: list[list] = [[]]
    for tok in tokens:
        if tok == "(":
            stack.append([])
        elif tok == ")":
            if len(stack) == 1:
                raise InputError("unbalanced ')'", file=file)
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok)
    if len(stack) != 1 or len(stack[0]) != 1:
        raise InputError("expected one balanced (define ...) form", file=file)
    return stack[0][0]


def _typed_list(items: list) -> tuple[TypedName, ...]:
    out: list[TypedName] = []
    pending: list[str] = []
    i = 0
    while i < len(items):
        if items[i] == "-":
            t = items[i + 1]
            types = tuple(t[1:]) if isinstance(t, list) else (t,)
            out.extend(TypedName(n, types) for n in pending)
            pending = []
            i += 2
        else:
            pending.append(items[i])
            i += 1
    out.extend(TypedName(n) for n in pending)
    return tuple(out)


def _literals(form) -> tuple[Literal, ...]:
    if form and form[0] == "and":
        return tuple(lit for part in form[1:] for lit in _literals(part))
    if form and form[0] == "not":
        return ((Atom(form[1][0], tuple(form[1][1:])), False),)
    return ((Atom(form[0], tuple(form[1:])), True),)


def _effects(form) -> tuple[Effect, ...]:
    parts = form[1:] if form and form[0] == "and" else [form]
    plain = [lit for p in parts if p[0] != "when" for lit in _literals(p)]
    effects = (
        [Effect((), tuple(a for a, pos in plain if pos), tuple(a for a, pos in plain if not pos))] if plain else []
    )
    for p in parts:
        if p[0] == "when":
            lits = _literals(p[2])
            effects.append(
                Effect(_literals(p[1]), tuple(a for a, pos in lits if pos), tuple(a for a, pos in lits if not pos))
            )
    return tuple(effects)


def read_compiled(directory: str | Path) -> Compiled:
    """Read DIR/domain.pddl and DIR/problem.pddl as written by `write_compiled`."""
    d = Path(directory)
    try:
        dom = _sexpr((d / "domain.pddl").read_text(), str(d / "domain.pddl"))
        prob = _sexpr((d / "problem.pddl").read_text(), str(d / "problem.pddl"))
    except OSError as exc:
        raise InputError(f"cannot read the compiled problem: {exc.strerror}", file=str(d)) from None
    sections = {s[0]: s for s in dom[2:]}
    types: list[tuple[str, str]] = []
    for t in _typed_list(sections.get(":types", [":types"])[1:]):
        types.extend((t.name, p) for p in t.types)
    actions = []
    for s in dom[2:]:
        if s[0] == ":action":
            keys = dict(zip(s[2::2], s[3::2], strict=True))
            actions.append(
                Action(
                    s[1], _typed_list(keys[":parameters"]), _literals(keys[":precondition"]), _effects(keys[":effect"])
                )
            )
    psec = {s[0]: s for s in prob[2:]}
    init, cpts = [], {}
    for item in psec[":init"][1:]:
        if item[0] == "cpt":
            fact = Atom(item[1][0], tuple(item[1][1:]))
            row = (float(item[2]), _literals(item[3]) if len(item) > 3 else ())
            cpts[fact] = (*cpts.get(fact, ()), row)
        else:
            init.append(Atom(item[0], tuple(item[1:])))
    return Compiled(
        domain_name=dom[1][1],
        problem_name=prob[1][1],
        types=tuple(types),
        constants=_typed_list(sections.get(":constants", [":constants"])[1:]),
        predicates=tuple(PredicateDef(p[0], _typed_list(p[1:])) for p in sections[":predicates"][1:]),
        actions=tuple(actions),
        objects=_typed_list(psec.get(":objects", [":objects"])[1:]),
        init=tuple(init),
        cpts=tuple(Cpt(f, rows) for f, rows in cpts.items()),
        goal=_literals(psec[":goal"][2]),
        threshold=float(psec[":goal"][1]),
    )
