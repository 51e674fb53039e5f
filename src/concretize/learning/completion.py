"""The safe end of the candidate space: each candidate's most constrained consistent completion.

A minimal candidate (paper III.E) is the most permissive explanation of the traces:
the fewest preconditions and deletes that make every trace valid, well-justified and
optimal. A plan chosen over such models bets on every permission the demonstrations
never tested. The completion keeps the candidate's new predicates and adds, on them,
every constraint the traces cannot refute (the idea of SAM-style learners, which keep
every precondition that held whenever an action was observed):

1. preconditions: `p(b)` for an operator that occurs in the traces, when the atom held
   before every occurrence of it, in every (trace, mu) run the candidate passes with a
   minimal start completion mu (its weight's runs, docs/spec.md §3);
2. deletes: `p(b)` in the delete list of any operator (one that never occurs too), when
   every step of every run stays applicable with it, for a predicate that some action
   adds (a fact only start states hold could never be made true again: deleting it
   would not be caution but a guess that the problem cannot be solved) and that the
   candidate never requires false (a negative precondition edit);
3. negative preconditions `(not p(b))`, when the domain declares
   `:negative-preconditions`, on an atom the operator itself adds: it was false before
   every occurrence (after the deletes of 2), as a key is not held before it is picked up
   and a one-time switch not used before it is used. (On any atom, coincidences of the
   traces become constraints: a ferry that never sailed while some flag held.)
4. contexts: a literal of M~'s own predicates, `q(b)` or `(not q(b))`, on an operator
   that occurs, when it held (or was false) before every occurrence, for a predicate `q`
   that an operator adding a new predicate changes. M* has no such edit,
   but a context stands for an invented predicate the candidate does not pin down (a copy
   of `q`, or its complement, required by the operator): child-snack's traces put a
   sandwich on a tray only once it existed, `(not (notexist ?s))`. Also the inequality
   `(not (= ?x ?y))` of two parameters whose types can meet that no occurrence bound to one
   object, where M~ says nothing: packing's traces never stacked an item on itself.
5. analogues (learning/analogy.py): an operator no run shows, with the same lists in M~
   as a shown one under a renaming of the parameters, takes the shown one's edits on the
   new predicates (argument types widened where they must; an operator that undoes a shown
   one needs and ends what it makes), kept only if C3 is proved
   again for every run (the adds could open a cheaper plan), within ANALOGY_SECONDS each, by
   the learner's C3 planner (`auto`: the builtin A*'s share, then SymK). Computed before 4.
6. link contexts: where every run's occurrences of an operator took a new atom from one
   producer that always had one more argument in common with it, a copy of that argument: a
   new predicate the producer adds and the consumer requires. Satellite without `power_on`
   and `calibrated`: one invented predicate read both as "the satellite has power" and as
   "calibrated", and a plan calibrated an instrument on another's power; every trace
   calibrated the instrument it had switched on. The copy starts false in every start state.
7. undemonstrated operators: an operator no run shows and no analogue covers, whose M~
   effects change what a shown operator with new-predicate effects changes (a literal of
   the same predicate and sign, argument types that can meet), is never done: the context
   `(not (= ?x ?x))` on its first parameter. Every precondition on the new predicates holds
   vacuously before each of its (no) occurrences, so the most constrained completion may
   require anything of it. IPC grid's traces never used `pickup-and-loose`, which takes a
   key from a place as `pickup` (which makes the new fact) does, and plans over the
   candidates swapped keys with it at P = 1 where M* forbids; logistics' `fly-airplane`
   moves airplanes, which no loading changes, and stays.

Why the completion still passes C1-C3 on those runs: every step stays applicable (the
preconditions of 1, 3 and 4 held where they are added, a delete of 2 is kept only if no
precondition loses its atom, and such deletes can be combined: a needed atom is lost
only if one of them removes it), so C1 holds and the trajectory of M~'s facts is the
candidate's. 2 adds no delete of a predicate the candidate requires false (a negative
precondition edit of the model space), so the candidate's negatively required atoms are
the same in both runs and the others' a subset in the completion's: a
plan strictly executable in the completion is strictly executable in the candidate
(contexts only remove plans) and reaches the same
state of M~'s facts: the completion's optimum is at least the candidate's, which is
the trace's cost (C3). C2 (no step can be left out under generous execution) is
checked by simulation; if the whole completion breaks it, the edits are added one by
one in order, each kept only if C2 still holds (the contexts last, in the same way).

An edit on a new predicate that the completion has and the candidate lacks is
*unobserved*: the traces neither needed nor refuted it; the literals of 4 are the
completion's *contexts*.

The completion also keeps the *invariants* that no state of its runs broke: at most one
atom of a new predicate at a time (a robot holds one block), or at most one per value
of one of its arguments (a gripper carries one ball). A run that breaks one reaches a
state no demonstration ever showed; robust planning treats it as failing in the
completion's worlds. A link context's copy has none: nothing deletes it (it says the
producer ran with that object, not that its atom still holds), so "one at a time" would only
count how often the traces ran the producer.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, replace
from itertools import product
from typing import TYPE_CHECKING

from concretize.learning.analogy import analogues
from concretize.learning.candidates import Candidate, Edit
from concretize.learning.invariants import AtMostOne, Link, links_in
from concretize.learning.modeltest import Exchanges, reached_trace, reordered_trace
from concretize.learning.stats import LearnStats
from concretize.strips.model import (
    EQUALS,
    Atom,
    Domain,
    Operator,
    Part,
    PredicateDef,
    Problem,
    TypedName,
    allows_negative,
)
from concretize.traces.teacher import Trace

if TYPE_CHECKING:
    from concretize.planning.backends import Planner

NEGATIVE = ":negative-preconditions"
EQUALITY = ":equality"
ANALOGY_SECONDS = 2.0  # per trace run: an analogue's edits are kept only if C3 is proved within it


@dataclass(frozen=True)
class Completion:
    """A candidate's safe completion: its domain, the edits the candidate lacks, the invariants it keeps."""

    domain: Domain
    unobserved: tuple[Edit, ...]
    invariants: tuple[AtMostOne, ...] = ()
    contexts: tuple[Edit, ...] = ()
    link_contexts: tuple[Edit, ...] = ()  # the adds and preconditions of the copies of 6, in pairs

    def diff(self) -> list[str]:
        """Readable added edits and contexts, e.g. `+ del(drop): (pred_1 ?b ?g)`."""
        edits = (*self.unobserved, *self.contexts, *self.link_contexts)
        return [f"+ {e.part.describe(e.operator, e.atom)}" for e in edits]


@dataclass
class _Step:
    operator: str
    binding: dict[str, str]
    m_pre: int
    m_neg: int
    m_add: int
    m_del: int
    cost: int
    m_before: int  # M~'s facts true before the step (the trace runs strictly in M~)


@dataclass
class _Run:
    """One (trace, mu) run the candidate passes: its steps with M~'s masks, the start state."""

    steps: list[_Step]
    m_init: int
    new_init: frozenset[Atom]
    goal: int
    goal_neg: int
    facts: dict[Atom, int]  # M~'s fact index of the trace's task
    problem: Problem  # the trace's projected problem
    cost: int  # the trace's cost (whatever steps a relaxation excused)
    static: frozenset[str]  # M~'s static predicates there (their atoms are not facts of the task)
    static_true: frozenset[Atom]


def complete_candidates(
    incomplete: Domain,
    candidates: list[Candidate],
    traces: list[Trace],
    stats: LearnStats,
    deadline: float | None = None,
    planner: str = "builtin",
) -> None:
    """Give every candidate its safe completion (`safe`, `unobserved`), timed as the phase `completions`.

    Past `deadline` (a `time.perf_counter()` value: the learner's time limit) the remaining
    candidates keep none (`safe` None, counted in `stats.without_completion`); robust planning
    then plans over them alone, as the paper does. `planner` (a name of the registry: the
    learner's C3 planner) proves the analogues' C3."""
    from concretize.planning.backends import make_planner

    start = time.perf_counter()
    prover = None
    try:
        with stats.timing("completions"):
            for k, c in enumerate(candidates):
                if deadline is not None and time.perf_counter() > deadline:
                    stats.without_completion = len(candidates) - k
                    break
                if c.new_predicates and prover is None:
                    prover = make_planner(planner)
                completion = safe_completion(incomplete, c, traces, prover)
                c.safe, c.unobserved, c.invariants = completion.domain, completion.unobserved, completion.invariants
                c.contexts, c.link_contexts = completion.contexts, completion.link_contexts
                c.links = demonstrated_links(c, traces)
    finally:
        if prover is not None:
            prover.close()
    stats.seconds += time.perf_counter() - start


def demonstrated_links(candidate: Candidate, traces: Iterable[Trace]) -> tuple[Link, ...]:
    """The causal links on the candidate's new predicates in the runs its weight counts (learning/invariants.py)."""
    new = {p.name for p in candidate.new_predicates}
    links: set[Link] = set()
    for trace in traces:
        if trace.name in candidate.failed_traces or trace.name in candidate.set_aside:
            continue
        for mu, left_out, exchanges in _passing(candidate, trace):
            init = trace.problem.init | frozenset(mu)
            order = reordered_trace(trace, exchanges).plan.steps
            steps = [s for i, s in enumerate(order, start=1) if i not in left_out]
            links.update(link for _, link in links_in(candidate.domain, new, init, steps))
    return tuple(sorted(links))


def _passing(candidate: Candidate, trace: Trace) -> list[tuple[tuple[Atom, ...], tuple[int, ...], Exchanges]]:
    """The (completion, steps excused (from 1), exchanges (positions from 0)) with which the candidate passes the
    trace."""
    mus = candidate.init_facts.get(trace.name, [()])
    excused = candidate.excused.get(trace.name, [()] * len(mus))
    reordered = candidate.reordered.get(trace.name, [()] * len(mus))
    return [(mu, e, tuple((k - 1, j - 1) for k, j in r)) for mu, e, r in zip(mus, excused, reordered, strict=True)]


def safe_completion(
    incomplete: Domain, candidate: Candidate, traces: Iterable[Trace], planner: Planner | None = None
) -> Completion:
    """The candidate's most constrained completion consistent with the traces it passes (module docstring);
    `planner` proves the analogues' C3 (None: the builtin A*)."""
    new = {p.name: p for p in candidate.new_predicates}
    if not new:
        return Completion(candidate.domain, ())
    runs = _runs(candidate, traces)
    domain = candidate.domain
    occurring = {s.operator for r in runs for s in r.steps}
    edits: list[tuple[str, Part, Atom]] = []
    # 1. Preconditions that held before every occurrence.
    states = _trajectories(domain, runs, new)
    for op in domain.operators:
        if op.name not in occurring:
            continue
        for atom in _atoms(domain, op, new):
            if atom in op.pre:
                continue
            if _always(states, op.name, atom, present=True):
                edits.append((op.name, Part.PRE, atom))
    domain = _with(domain, edits)
    # 2. Deletes that leave every step applicable, of predicates some action adds and the candidate never
    # requires false (a delete there could let a plan through that the candidate forbids, and break C3).
    added = {a.predicate for op in domain.operators for a in op.add if a.predicate in new}
    forbidden = {a.predicate for op in candidate.domain.operators for a in op.pre_neg if a.predicate in new}
    deletes = []
    for op in domain.operators:
        for atom in _atoms(domain, op, new):
            if atom.predicate not in added or atom.predicate in forbidden or atom in op.add or atom in op.delete:
                continue
            trial = _with(domain, [(op.name, Part.DEL, atom)])
            if all(_strict(trial, r, new) for r in runs):
                deletes.append((op.name, Part.DEL, atom))
    edits += deletes
    domain = _with(domain, deletes)
    # 3. Negative preconditions that held (the atom false) before every occurrence.
    if allows_negative(incomplete.requirements):  # `:adl` implies negative preconditions
        states = _trajectories(domain, runs, new)
        negatives = []
        for op in domain.operators:
            if op.name not in occurring:
                continue
            for atom in op.add:  # an action's own new effect that was never already true before it
                if atom.predicate not in new or atom in op.pre_neg or atom in op.pre:
                    continue
                if _always(states, op.name, atom, present=False):
                    negatives.append((op.name, Part.NEG, atom))
        edits += negatives
        domain = _with(domain, negatives)
    if not all(_justified(domain, r, new) for r in runs):
        domain, edits = _greedy(candidate.domain, edits, runs, new)
    # 5. Analogues: an operator no run shows takes the edits of a shown one with the same lists in M~.
    analogous = set()
    for analogy in analogues(incomplete, occurring):
        mapped, widened = analogy.edits(domain, new)
        trial = _with(replace(domain, predicates=tuple(widened.get(p.name, p) for p in domain.predicates)), mapped)
        if mapped and _optimal(trial, runs, planner):
            domain, edits = trial, [*edits, *mapped]
            new = {**new, **widened}
            analogous.add(analogy.operator)
    # 4. Contexts: literals of M~'s own predicates that held (or were false) before every occurrence.
    contexts = _contexts(domain, runs, new, occurring) + _distinct(domain, runs, occurring)
    contexts += _undemonstrated(domain, new, occurring | analogous)
    if contexts:
        domain, contexts = _with_contexts(domain, contexts, runs, new)
    # 6. Link contexts: a copy of the argument a consumer always shared with its one producer.
    linked: list[tuple[str, Part, Atom]] = []
    for pred, copy in _link_copies(domain, runs, new):
        trial = _with(domain.with_predicate(pred), copy)
        if all(_justified(trial, r, {**new, pred.name: pred}) for r in runs):
            domain, new, linked = trial, {**new, pred.name: pred}, [*linked, *copy]
    states = [state for run in _trajectories(domain, runs, new, final=True) for _, _, state in run]
    copies = {a.predicate for _, _, a in linked}
    kept = {name: pred for name, pred in new.items() if name not in copies}
    invariants = tuple(inv for inv in _candidate_invariants(kept) if not any(inv.broken(s) for s in states))
    return Completion(domain, _as_edits(edits), invariants, _as_edits(contexts), _as_edits(linked))


def _as_edits(edits) -> tuple[Edit, ...]:
    return tuple(Edit(op, part, atom) for op, part, atom in edits)


def _runs(candidate: Candidate, traces: Iterable[Trace]) -> list[_Run]:
    """The runs the candidate's weight counts: each passed trace with each of its minimal completions (and
    without the steps it excused), the traces set aside left out."""
    runs = []
    for trace in traces:
        if trace.name in candidate.failed_traces or trace.name in candidate.set_aside:
            continue
        passing = _passing(candidate, trace)
        if trace.name in candidate.as_reached:
            trace = reached_trace(trace)
        task = trace.task
        for mu, left_out, exchanges in passing:
            steps = []
            m = task.init
            for op_name, args in reordered_trace(trace, exchanges).plan.steps:
                a = task.action(op_name, args)
                op = candidate.domain.operator(op_name)
                steps.append(_Step(op_name, dict(zip(op.parameter_names, args, strict=True)), a.pre, a.pre_neg,
                                   a.add, a.delete, a.cost, m))  # fmt: skip
                m = (m & ~a.delete) | a.add
            kept = [s for i, s in enumerate(steps, start=1) if i not in left_out]
            runs.append(_Run(kept, task.init, frozenset(mu), task.goal, task.goal_neg, task.fact_index, trace.problem,
                             trace.cost, task.static_predicates, task.static_true))  # fmt: skip
    return runs


def _atoms(domain: Domain, op: Operator, new: dict, constants: bool = True) -> list[Atom]:
    """Every atom of a new predicate over the operator's parameters and the domain's constants, types fitting."""
    terms = [(p.name, p.types) for p in op.parameters] + [(c.name, c.types) for c in domain.constants if constants]
    result = []
    for name, pred in new.items():
        choices = [[t for t, types in terms if domain.types.fits(types, arg.types)] for arg in pred.parameters]
        result += [Atom(name, args) for args in product(*choices)]
    return result


def _optimal(domain: Domain, runs: list[_Run], planner: Planner | None = None) -> bool:
    """C3 in `domain` for every run: no plan cheaper than the trace (proved by `planner`, None: the builtin
    A*, within ANALOGY_SECONDS each; strict, so it also holds under --slack)."""
    from concretize.planning.backends import BuiltinPlanner, Instance
    from concretize.planning.outcome import Budget, Status

    planner = planner or BuiltinPlanner()
    for run in runs:
        problem = run.problem.with_init(run.problem.init | run.new_init)
        outcome = planner.solve(Instance(domain, problem), bound=run.cost, budget=Budget.within(ANALOGY_SECONDS))
        if outcome.status != Status.NONE:
            return False
    return True


def _contexts(domain: Domain, runs: list[_Run], new: dict, occurring: set[str]) -> list[tuple[str, Part, Atom]]:
    """Each literal of M~'s predicates over an occurring operator's parameters, types fitting, not in its
    precondition, that was true (PRE) or false (NEG) before every occurrence; only of the predicates that
    the candidate's producers (the operators that add a new predicate) change, where the traces'
    regularity can be the new fact's. (Not over constants: a trace that moves a tray only from the
    kitchen shows a habit, not a rule.)"""
    producers = [op for op in domain.operators if any(a.predicate in new for a in op.add)]
    changed = {a.predicate for op in producers for a in (*op.add, *op.delete)}
    old = {p.name: p for p in domain.predicates if p.name not in new and p.name in changed}
    found = []
    for op in domain.operators:
        if op.name not in occurring:
            continue
        shown = [(r, s) for r in runs for s in r.steps if s.operator == op.name]
        for atom in _atoms(domain, op, old, constants=False):
            if atom in op.pre or atom in op.pre_neg:
                continue
            truth = {_holds(r, s, atom) for r, s in shown}
            if truth == {True}:
                found.append((op.name, Part.PRE, atom))
            elif truth == {False}:
                found.append((op.name, Part.NEG, atom))
    return found


def _distinct(domain: Domain, runs: list[_Run], occurring: set[str]) -> list[tuple[str, Part, Atom]]:
    """The inequality `(not (= ?x ?y))` of each pair of an occurring operator's parameters whose types can
    meet, that M~ does not already relate and no occurrence bound to one object."""
    found = []
    for op in domain.operators:
        if op.name not in occurring:
            continue
        related = {frozenset((x, y)) for x, y, _ in op.equalities}
        bindings = [s.binding for r in runs for s in r.steps if s.operator == op.name]
        for i, x in enumerate(op.parameters):
            for y in op.parameters[i + 1 :]:
                meet = any(domain.types.fits((t,), y.types) or domain.types.fits((u,), x.types)
                           for t in x.types for u in y.types)  # fmt: skip
                if not meet or frozenset((x.name, y.name)) in related:
                    continue
                if all(b[x.name] != b[y.name] for b in bindings):
                    found.append((op.name, Part.NEG, Atom(EQUALS, (x.name, y.name))))
    return found


def _link_copies(domain: Domain, runs: list[_Run], new: dict):
    """(predicate, [its add at the producer, its precondition at the consumer]) for each precondition of a
    new predicate whose atom every run's occurrences took from steps of one operator, and each pair of
    (producer, consumer) parameters that every such link bound to one object, beyond the atom's own."""
    links: dict[tuple[str, Atom], list] = {}  # (consumer, its lifted precondition) -> [(producer, pairs, own)]
    for run in runs:
        made: dict[Atom, tuple[_Step, Atom] | None] = {a: None for a in run.new_init}
        for step in run.steps:
            pre, _, add, dele = _new_lists(domain.operator(step.operator), new)
            for a in pre:
                source = made.get(a.substitute(step.binding))
                if source is None:
                    links.setdefault((step.operator, a), []).append(None)
                    continue
                producer, b = source
                pairs = {(p, c) for p, v in producer.binding.items() for c, w in step.binding.items() if v == w}
                own = set(zip(b.args, a.args, strict=True))
                links.setdefault((step.operator, a), []).append((producer.operator, pairs, own))
            for a in dele:
                made.pop(a.substitute(step.binding), None)
            for b in add:
                made[b.substitute(step.binding)] = (step, b)
    names = {p.name for p in domain.predicates}
    found, copied = [], set()
    for (consumer, _), seen in sorted(links.items()):
        producers = {s[0] for s in seen if s is not None}
        if None in seen or len(producers) != 1:
            continue
        [producer] = producers
        shared = set.intersection(*(s[1] for s in seen)) - set.union(*(s[2] for s in seen))
        for p, c in sorted(shared - {(p, c) for q, p, r, c in copied if (q, r) == (producer, consumer)}):
            copied.add((producer, p, consumer, c))
            types = (*_parameter(domain, producer, p).types, *_parameter(domain, consumer, c).types)
            k = 1 + sum(n.startswith("link_") for n in names)
            while f"link_{k}" in names:
                k += 1
            names.add(name := f"link_{k}")
            pred = PredicateDef(name, (TypedName("?a1", (domain.types.covering_type(set(types)),)),))
            found.append((pred, [(producer, Part.ADD, Atom(name, (p,))), (consumer, Part.PRE, Atom(name, (c,)))]))
    return found


def _undemonstrated(domain: Domain, new: dict, shown: set[str]) -> list[tuple[str, Part, Atom]]:
    """Step 7: `(not (= ?x ?x))` on each operator not in `shown` (with parameters) one of whose M~ effects is
    alike one of a shown operator that adds or deletes a new predicate."""
    makers = [op for op in domain.operators
              if op.name in shown and any(a.predicate in new for a in (*op.add, *op.delete))]  # fmt: skip
    changes = [(op, sign, a) for op in makers for sign, atoms in ((True, op.add), (False, op.delete))
               for a in atoms if a.predicate not in new]  # fmt: skip
    found = []
    for op in domain.operators:
        if op.name in shown or not op.parameters:
            continue
        effects = [(sign, a) for sign, atoms in ((True, op.add), (False, op.delete)) for a in atoms]
        if any(sign == s and a.predicate == b.predicate and _types_meet(domain, op, a, other, b)
               for sign, a in effects for other, s, b in changes):  # fmt: skip
            found.append((op.name, Part.NEG, Atom(EQUALS, (op.parameters[0].name,) * 2)))
    return found


def _types_meet(domain: Domain, op: Operator, a: Atom, other: Operator, b: Atom) -> bool:
    """Whether each argument of `a` (in `op`) and the one of `b` (in `other`) at its place can be one object."""

    def types(o: Operator, term: str) -> tuple[str, ...]:
        found = [p.types for p in (*o.parameters, *domain.constants) if p.name == term]
        return found[0] if found else ()

    return all(any(domain.types.fits((t,), types(other, y)) or domain.types.fits((u,), types(op, x))
                   for t in types(op, x) for u in types(other, y))
               for x, y in zip(a.args, b.args, strict=True))  # fmt: skip


def _parameter(domain: Domain, operator: str, name: str) -> TypedName:
    return next(p for p in domain.operator(operator).parameters if p.name == name)


def _holds(run: _Run, step: _Step, atom: Atom) -> bool:
    """Whether the atom of M~ (lifted over the step's operator) held before the step."""
    ground = atom.substitute(step.binding)
    if atom.predicate in run.static:
        return ground in run.static_true
    i = run.facts.get(ground)
    return i is not None and bool(step.m_before >> i & 1)


def _with_contexts(domain: Domain, contexts, runs: list[_Run], new: dict):
    """The domain with the contexts that keep every run justified (all of them, else one by one in order)."""

    def justified(kept) -> bool:
        return all(_justified(domain, _constrained(r, kept), new) for r in runs)

    if not justified(contexts):
        kept: list = []
        for context in contexts:
            if justified([*kept, context]):
                kept.append(context)
        contexts = kept
    needed = {EQUALITY if atom.predicate == EQUALS else NEGATIVE for _, part, atom in contexts if part == Part.NEG}
    if not needed <= domain.requirements:
        domain = replace(domain, requirements=domain.requirements | needed)
    return _with(domain, contexts), contexts


def _constrained(run: _Run, contexts) -> _Run:
    """The run with the contexts added to its steps' masks of M~'s facts."""
    steps = []
    for s in run.steps:
        pre, neg = s.m_pre, s.m_neg
        for op, part, atom in contexts:
            if op != s.operator or atom.predicate in run.static:  # a static context is the same in every run
                continue
            if atom.predicate == EQUALS:  # an inequality no step of the runs binds alike: it holds at every step
                continue
            i = run.facts.get(atom.substitute(s.binding))
            if i is None:  # a fact the task never has: a positive context cannot be one (it held)
                continue
            if part == Part.PRE:
                pre |= 1 << i
            else:
                neg |= 1 << i
        steps.append(replace(s, m_pre=pre, m_neg=neg))
    return replace(run, steps=steps)


def _new_lists(op: Operator, new: dict) -> tuple[tuple[Atom, ...], ...]:
    """The operator's atoms of new predicates: (pre, neg, add, delete)."""
    return tuple(tuple(a for a in op.atoms(part) if a.predicate in new) for part in (Part.PRE, Part.NEG, Part.ADD,
                                                                                        Part.DEL))  # fmt: skip


def _ground(atoms: tuple[Atom, ...], binding: dict[str, str]) -> set[Atom]:
    return {a.substitute(binding) for a in atoms}


def _trajectories(
    domain: Domain, runs: list[_Run], new: dict, final: bool = False
) -> list[list[tuple[str, dict, frozenset[Atom]]]]:
    """Per run, per step: (operator, binding, the new atoms true before it), all steps applied;
    with `final`, also the state after the last step (operator '')."""
    result = []
    for run in runs:
        state = set(run.new_init)
        seen = []
        for step in run.steps:
            seen.append((step.operator, step.binding, frozenset(state)))
            _, _, add, dele = _new_lists(domain.operator(step.operator), new)
            state -= _ground(dele, step.binding)
            state |= _ground(add, step.binding)
        if final:
            seen.append(("", {}, frozenset(state)))
        result.append(seen)
    return result


def _candidate_invariants(new: dict) -> list[AtMostOne]:
    """The at-most-one invariants worth checking: over all atoms of a predicate with arguments, and per
    argument of a predicate with two or more."""
    result = []
    for name, pred in sorted(new.items()):
        if pred.arity >= 1:
            result.append(AtMostOne(name))
        if pred.arity >= 2:
            result += [AtMostOne(name, i) for i in range(pred.arity)]
    return result


def _always(states, operator: str, atom: Atom, present: bool) -> bool:
    """Whether the atom (lifted over the operator's parameters) was true (or false) before every occurrence."""
    return all(
        (atom.substitute(binding) in state) == present
        for run in states
        for name, binding, state in run
        if name == operator
    )


def _strict(domain: Domain, run: _Run, new: dict) -> bool:
    """Whether every step of the run is applicable in `domain` (M~'s part is: the trace runs strictly in M~)."""
    state = set(run.new_init)
    for step in run.steps:
        pre, neg, add, dele = _new_lists(domain.operator(step.operator), new)
        if not _ground(pre, step.binding) <= state or _ground(neg, step.binding) & state:
            return False
        state -= _ground(dele, step.binding)
        state |= _ground(add, step.binding)
    return True


def _justified(domain: Domain, run: _Run, new: dict) -> bool:
    """C2 under generous execution: leaving out any single positive-cost step makes the goal fail.

    (Zero-cost steps are exempt, as in the model test.) The run's steps are applicable in
    `domain`, so only the reduced runs are simulated.
    """
    lists = [_new_lists(domain.operator(s.operator), new) for s in run.steps]
    grounded = [tuple(_ground(part, s.binding) for part in parts) for s, parts in zip(run.steps, lists, strict=True)]
    for skip in range(len(run.steps)):
        m, state = run.m_init, set(run.new_init)
        if run.steps[skip].cost <= 0:
            continue
        for i, (step, (pre, neg, add, dele)) in enumerate(zip(run.steps, grounded, strict=True)):
            if i == skip:
                continue
            if m & step.m_pre == step.m_pre and not m & step.m_neg and pre <= state and not neg & state:
                m = (m & ~step.m_del) | step.m_add
                state = (state - dele) | add
        if m & run.goal == run.goal and not m & run.goal_neg:
            return False
    return True


def _greedy(candidate: Domain, edits, runs: list[_Run], new: dict):
    """The edits added one by one in order, each kept if every run stays strictly valid and justified."""
    domain, kept = candidate, []
    for edit in edits:
        trial = _with(domain, [edit])
        if all(_strict(trial, r, new) and _justified(trial, r, new) for r in runs):
            domain, kept = trial, [*kept, edit]
    return domain, kept


def _with(domain: Domain, edits) -> Domain:
    for op, part, atom in edits:
        domain = domain.with_atom(op, part, atom)
    return domain
