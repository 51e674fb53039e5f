"""The paper's compilation to conformant probabilistic planning, in Probabilistic-FF's language.

`compile_worlds` turns the worlds of a candidate set on a projected problem into
one conformant probabilistic problem (paper III.H, docs/spec.md §7); `write_compiled`
writes it as `domain.pddl` and `problem.pddl`. `pff_reader.read_compiled` reads such a
pair back, and `pff_evaluation.success_probability` is our own evaluator of a plan on it.

The encoding:

* The initial belief is a Bayes net. A categorical choice among outcomes o_1..o_n
  is a chain of facts x_1..x_{n-1}, x_k with the single parent x_{k-1}:
  P(x_1) = p_1, P(x_k | not x_{k-1}) = p_k / (1 - p_1 - ... - p_{k-1}); outcome k
  is "x_k is the first true fact", outcome n "none is true", so P(o_k) = p_k
  exactly (the rows for a true parent are never consulted; they are 0.5).
  With `learned` completions the outcomes are the worlds (model + mu); with
  `powerset` they are the models, and each new atom a model's actions require is
  an independent fact of probability 0.5 (the uniform distribution on subsets).
* An initialising action `cz_init` must come first: it needs and deletes
  `(cz_fresh)`, adds `(cz_ready)` (which every other action needs) and, guarded by
  each outcome's condition, sets `(cz_model M)` and (learned) the world's mu.
* Each action of M~ has no other precondition (generous execution turns a failed
  precondition into a no-op, so preconditions become conditions) and one
  conditional effect per model: condition = M~'s precondition, `(cz_model M)` and
  the model's new preconditions; effect = M~'s effects plus the model's new ones.
  New predicates are renamed per model (`c2_pred_1` for candidate 2's `pred_1`).
* The goal carries the threshold: `(:goal 0.75 (and ...))`. Action costs are
  dropped (Probabilistic-FF has none); the robust planner's costs are the ones that
  count.

Theorem 5 is then a checkable statement: for every plan pi, the probability that
`cz_init` followed by pi reaches the goal in the compiled problem equals the mass of
the worlds in which pi reaches the goal under GE (tests/test_compile.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from concretize.errors import InputError, SettingError
from concretize.outputs import OutputDir, PathLike, prepare_dir
from concretize.planning.outcome import UNLIMITED, Budget
from concretize.robust.worlds import WorldSet
from concretize.strips.model import OBJECT, Atom, PredicateDef, TypedName

Literal = tuple[Atom, bool]  # (atom, positive); the predicate "=" is equality
INIT_ACTION = "cz_init"
FRESH, READY, MODEL, PICK = "cz_fresh", "cz_ready", "cz_model", "cz_pick"
MODEL_TYPE, OUTCOME_TYPE = "cz_model_id", "cz_outcome_id"
MAX_GUARD_LITERALS = 20_000_000  # conditions of cz_init's effects concretize writes (4096 outcomes: 8.4 million)
PFF_LIMITS = {"operators": 50, "predicates": 50, "arity": 5, "plan length": 100}


@dataclass(frozen=True)
class Effect:
    """A conditional effect: when every literal of `condition` holds, delete then add."""

    condition: tuple[Literal, ...]
    add: tuple[Atom, ...]
    delete: tuple[Atom, ...]


@dataclass(frozen=True)
class Action:
    """A compiled operator: a precondition and a list of (conditional) effects."""

    name: str
    parameters: tuple[TypedName, ...]
    precondition: tuple[Literal, ...]
    effects: tuple[Effect, ...]


@dataclass(frozen=True)
class Cpt:
    """An uncertain initial fact: rows (P(fact), condition on its parents)."""

    fact: Atom
    rows: tuple[tuple[float, tuple[Literal, ...]], ...]


@dataclass(frozen=True)
class Compiled:
    """A conformant probabilistic problem in the subset of PFF's language we write."""

    domain_name: str
    problem_name: str
    types: tuple[tuple[str, str], ...]  # (type, parent)
    constants: tuple[TypedName, ...]
    predicates: tuple[PredicateDef, ...]
    actions: tuple[Action, ...]
    objects: tuple[TypedName, ...]
    init: tuple[Atom, ...]
    cpts: tuple[Cpt, ...]
    goal: tuple[Literal, ...]
    threshold: float
    notes: tuple[str, ...] = field(default=(), compare=False)  # written as comments on top of the problem


Outcome = tuple[Fraction, int, tuple[Atom, ...]]  # one choice of the chain: probability, model, mu (renamed)


@dataclass
class _Naming:
    """The compiled problem's fresh names: each model's new predicates, renamed apart, and the model constants."""

    renames: list[dict[str, str]]  # per model: new predicate -> its name in the compiled problem
    predicates: list[PredicateDef]  # the renamed new predicates
    model_ids: list[str]

    def renamed(self, mi: int, atoms) -> tuple[Atom, ...]:
        return tuple(Atom(self.renames[mi].get(a.predicate, a.predicate), a.args) for a in atoms)


def compile_worlds(ws: WorldSet, threshold: float, budget: Budget = UNLIMITED) -> Compiled:
    """The compiled problem of the worlds `ws` with goal threshold `threshold`; `budget.check()` is called
    while the (quadratic) choice of the outcome is written (BudgetStop past it)."""
    if not 0 <= threshold <= 1:
        raise SettingError("threshold", f"must be between 0 and 1, got {threshold:g}")
    n = len(ws.worlds) if ws.completions != "powerset" else len(ws.models)
    if n * (n - 1) // 2 > MAX_GUARD_LITERALS:
        raise InputError(
            f"the compiled problem would choose among {n:,} outcomes, and its initial action would hold "
            f"{n * (n - 1) // 2:,} conditions (each outcome's guard names every earlier one), more than the "
            f"{MAX_GUARD_LITERALS:,} concretize writes; give --max-worlds and --samples below "
            f"{_most_outcomes():,}",
        )
    task = ws.task
    incomplete, problem = task.domain, task.problem
    taken = {p.name for p in incomplete.predicates} | {op.name for op in incomplete.operators}
    taken |= {o.name for o in (*incomplete.constants, *problem.objects)}
    naming = _name_models(ws, taken)
    outcomes = _outcomes(ws, naming)
    outcome_ids = [_fresh(f"cz_o{k + 1}", taken) for k in range(len(outcomes))]
    picks = [Atom(PICK, (o,)) for o in outcome_ids[:-1]]
    actions = [_init_action(outcomes, picks, naming.model_ids, budget), *_model_actions(ws, naming)]
    cpts = _chain_cpts(outcomes, picks, budget)
    if ws.completions == "powerset":
        for mi, m in enumerate(ws.models):
            atoms = naming.renamed(mi, (task.facts[b.bit_length() - 1] for b in m.relevant))
            cpts.extend(Cpt(a, ((0.5, ()),)) for a in atoms)
    own = (
        PredicateDef(FRESH),
        PredicateDef(READY),
        PredicateDef(MODEL, (TypedName("?m", (MODEL_TYPE,)),)),
        PredicateDef(PICK, (TypedName("?o", (OUTCOME_TYPE,)),)),
    )
    return Compiled(
        domain_name=f"{incomplete.name}-robust",
        problem_name=f"{problem.name}-robust",
        types=(*incomplete.types.parents, (MODEL_TYPE, OBJECT), (OUTCOME_TYPE, OBJECT)),
        constants=(
            *incomplete.constants,
            *(TypedName(m, (MODEL_TYPE,)) for m in naming.model_ids),
            *(TypedName(o, (OUTCOME_TYPE,)) for o in outcome_ids),
        ),
        predicates=(*incomplete.predicates, *naming.predicates, *own),
        actions=tuple(actions),
        objects=problem.objects,
        init=(*sorted(problem.init), Atom(FRESH)),
        cpts=tuple(cpts),
        goal=tuple((a, True) for a in problem.goal) + tuple((a, False) for a in problem.goal_neg),
        threshold=threshold,
        notes=_notes(ws, naming.model_ids, outcome_ids, outcomes),
    )


def _name_models(ws: WorldSet, taken: set[str]) -> _Naming:
    """Candidate i's new predicate p becomes `ci_p`; model i is the constant `cz_mi`."""
    incomplete = ws.task.domain
    renames: list[dict[str, str]] = []
    predicates: list[PredicateDef] = []
    for m in ws.models:
        ren = {}
        for p in m.domain.predicates:
            if not incomplete.has_predicate(p.name):
                ren[p.name] = _fresh(f"c{m.index + 1}_{p.name}", taken)
                predicates.append(PredicateDef(ren[p.name], p.parameters))
        renames.append(ren)
    return _Naming(renames, predicates, [_fresh(f"cz_m{m.index + 1}", taken) for m in ws.models])


def _outcomes(ws: WorldSet, naming: _Naming) -> list[Outcome]:
    """The categorical choice `cz_init` makes: the worlds (learned completions) or the models (powerset)."""
    if ws.completions == "learned":
        return [(w.probability, w.model, naming.renamed(w.model, ws.mu_atoms(w))) for w in ws.worlds]
    return [(m.weight, mi, ()) for mi, m in enumerate(ws.models)]


def _most_outcomes() -> int:
    """The most outcomes whose guards fit in MAX_GUARD_LITERALS."""
    return int((1 + (1 + 8 * MAX_GUARD_LITERALS) ** 0.5) / 2)


def _init_action(outcomes: list[Outcome], picks: list[Atom], model_ids: list[str], budget: Budget) -> Action:
    """`cz_init`: needs and deletes `cz_fresh`, adds `cz_ready` and, per outcome, its model and mu.

    Outcome k's guard is "picks 1..k-1 false, pick k true" (the last outcome: all false).
    """
    setup: list[Atom] = [Atom(READY)]
    effects = []
    for k, (_, mi, mu) in enumerate(outcomes):
        if not k % 256:
            budget.check()
        guard = tuple((x, False) for x in picks[:k]) + (((picks[k], True),) if k < len(picks) else ())
        if guard:
            effects.append(Effect(guard, (Atom(MODEL, (model_ids[mi],)), *mu), ()))
        else:  # a single outcome: certain
            setup.extend((Atom(MODEL, (model_ids[mi],)), *mu))
    effects.insert(0, Effect((), tuple(setup), (Atom(FRESH),)))
    return Action(INIT_ACTION, (), ((Atom(FRESH), True),), tuple(effects))


def _model_actions(ws: WorldSet, naming: _Naming) -> list[Action]:
    """Each action of M~, needing only `cz_ready`, with one conditional effect per model.

    Generous execution turns the model's precondition into the effect's condition.
    """
    actions = []
    for op in ws.task.domain.operators:
        effects = []
        for mi, m in enumerate(ws.models):
            mop = m.domain.operator(op.name)
            cond = [(Atom(MODEL, (naming.model_ids[mi],)), True)]
            cond += [(a, True) for a in naming.renamed(mi, mop.pre)]
            cond += [(a, False) for a in mop.pre_neg]
            cond += [(Atom("=", (x, y)), eq) for x, y, eq in mop.equalities]
            effects.append(Effect(tuple(cond), naming.renamed(mi, mop.add), naming.renamed(mi, mop.delete)))
        actions.append(Action(op.name, op.parameters, ((Atom(READY), True),), tuple(effects)))
    return actions


def _chain_cpts(outcomes: list[Outcome], picks: list[Atom], budget: Budget) -> list[Cpt]:
    """The chain x_1..x_{n-1} of the categorical choice: P(x_k | not x_{k-1}) = p_k / (1 - p_1 - ... - p_{k-1})."""
    cpts = []
    rest = Fraction(1)
    for k, pick in enumerate(picks):
        if not k % 256:
            budget.check()
        q = outcomes[k][0] / rest
        rest -= outcomes[k][0]
        row = (_open_unit(q), ((picks[k - 1], False),) if k else ())
        cpts.append(Cpt(pick, (row, (0.5, ((picks[k - 1], True),))) if k else (row,)))
    return cpts


def _notes(ws: WorldSet, model_ids: list[str], outcome_ids: list[str], outcomes: list[Outcome]) -> tuple[str, ...]:
    """The comments on top of the problem: what each model constant and each outcome stands for."""
    n_picks = len(outcome_ids) - 1
    return (
        f"Robust planning over {len(ws.models)} candidate model(s), {ws.completions} start-state completions"
        + ("" if ws.exact else f" ({ws.samples} sampled worlds of {ws.population})")
        + f"; run {INIT_ACTION} first, then the plan.",
        *(
            f"{model_ids[mi]} = {m.name} (weight {float(m.weight):.6g}), new predicates renamed c{m.index + 1}_*"
            for mi, m in enumerate(ws.models)
        ),
        *(
            f"{outcome_ids[k]} = {ws.models[mi].name}"
            + (f" + {{{' '.join(map(str, mu))}}}" if ws.completions == "learned" else " + random new atoms")
            + f" (p = {float(p):.6g}): "
            + (f"(cz_pick {outcome_ids[k]}) is the first true cz_pick" if k < n_picks else "no cz_pick is true")
            for k, (p, mi, mu) in enumerate(outcomes)
        ),
    )


def _fresh(name: str, taken: set[str]) -> str:
    while name in taken:
        name += "_"
    taken.add(name)
    return name


def _open_unit(q: Fraction) -> float:
    """A probability as PFF takes it in a cpt: strictly between 0 and 1."""
    return min(max(float(q), 1e-12), 1 - 1e-12)


def limit_warnings(c: Compiled) -> list[str]:
    """Where the compiled problem exceeds Probabilistic-FF's built-in limits (docs/spec.md §7)."""
    warnings = []
    for what, count in (("operators", len(c.actions)), ("predicates", len(c.predicates))):
        if count > PFF_LIMITS[what]:
            warnings.append(f"{count} {what} exceed Probabilistic-FF's limit of {PFF_LIMITS[what]}")
    arity = max((p.arity for p in c.predicates), default=0)
    if arity > PFF_LIMITS["arity"]:
        warnings.append(f"a predicate of arity {arity} exceeds Probabilistic-FF's limit of {PFF_LIMITS['arity']}")
    return warnings


# ---------------------------------------------------------------- writing


def atom_text(a: Atom) -> str:
    """An atom as PDDL writes it."""
    return f"({' '.join((a.predicate, *a.args))})"


def _literal_text(lit: Literal) -> str:
    return atom_text(lit[0]) if lit[1] else f"(not {atom_text(lit[0])})"


def _conj(lits) -> str:
    return f"(and {' '.join(map(_literal_text, lits))})" if lits else "(and)"


def _typed(names: tuple[TypedName, ...]) -> str:
    return " ".join(f"{n.name} - {n.type_str}" for n in names)


def _prob(p: float) -> str:
    """A number as PFF reads it, `[01].[0-9]+`, exact to the float (`repr` round-trips)."""
    text = repr(float(p))
    if "e" in text:
        text = f"{p:.20f}".rstrip("0")
    return text


def domain_text(c: Compiled, header: str = "") -> str:
    """The compiled domain in Probabilistic-FF's input language."""
    lines = [header] if header else []
    lines.append(f"(define (domain {c.domain_name})")
    lines.append("  (:requirements :strips :typing :equality :negation :conditional-effects)")
    types: dict[str, list[str]] = {}
    for t, parent in c.types:
        types.setdefault(parent, []).append(t)
    lines.append("  (:types " + " ".join(f"{' '.join(ts)} - {p}" for p, ts in types.items()) + ")")
    if c.constants:
        lines.append(f"  (:constants {_typed(c.constants)})")
    lines.append("  (:predicates")
    lines.extend(
        f"    ({' '.join([p.name, *(f'{a.name} - {a.type_str}' for a in p.parameters)])})" for p in c.predicates
    )
    lines.append("  )")
    for a in c.actions:
        lines.append(f"  (:action {a.name}")
        lines.append(f"    :parameters ({' '.join(f'{p.name} - {p.type_str}' for p in a.parameters)})")
        lines.append(f"    :precondition {_conj(a.precondition)}")
        lines.append("    :effect (and")
        for e in a.effects:
            body = " ".join([*map(atom_text, e.add), *(f"(not {atom_text(d)})" for d in e.delete)])
            if e.condition:
                lines.append(f"      (when {_conj(e.condition)}\n            (and {body}))")
            elif body:
                lines.append(f"      {body}")
        lines.append("    ))")
    lines.append(")")
    return "\n".join(lines) + "\n"


def problem_text(c: Compiled, header: str = "") -> str:
    """The compiled problem (initial Bayes net, thresholded goal) in Probabilistic-FF's language."""
    lines = [header] if header else []
    lines.extend(f"; {note}" for note in c.notes)
    lines.append(f"(define (problem {c.problem_name})")
    lines.append(f"  (:domain {c.domain_name})")
    if c.objects:
        lines.append(f"  (:objects {_typed(c.objects)})")
    lines.append("  (:init")
    lines.extend(f"    {atom_text(a)}" for a in c.init)
    for cpt in c.cpts:
        for p, cond in cpt.rows:
            tail = f" {_conj(cond)}" if cond else ""
            lines.append(f"    (cpt {atom_text(cpt.fact)} {_prob(p)}{tail})")
    lines.append("  )")
    lines.append(f"  (:goal {_prob(c.threshold)} {_conj(c.goal)})")
    lines.append(")")
    return "\n".join(lines) + "\n"


def write_compiled(
    directory: PathLike | OutputDir, c: Compiled, header: str = "", force: bool = False
) -> tuple[Path, Path]:
    """Write DIR/domain.pddl and DIR/problem.pddl, whole; `header` is a comment put on top of both."""
    out = prepare_dir(directory, "compile", force=force)
    d = out.write({"domain.pddl": domain_text(c, header), "problem.pddl": problem_text(c, header)})
    return d / "domain.pddl", d / "problem.pddl"
