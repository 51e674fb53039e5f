"""The bets of a robust plan: what it relies on that no demonstration showed.

A plan's success probability is over the worlds, and the worlds are only what the
traces could not tell apart. Three kinds of reliance stay outside what the traces
tested, and the report names each:

* `unobserved`: the plan reaches the goal in a candidate's world, but not once one of
  the candidate's unobserved edits (learning/completion.py: a precondition that held
  whenever the action was shown, a delete no trace refutes) is added; named with the
  first step that the edit makes inapplicable;
* `unseen-context`: likewise for one of the completion's contexts: the step runs where a
  literal of M~'s predicates differs from every demonstration of its action (a sandwich
  put on a tray before it was made);
* `undemonstrated`: a step uses an action that no trace showed: whether it needs or
  destroys a fact M~ lacks was never tested;
* `unseen-state`: the plan reaches a state that breaks an invariant every trace state
  kept (learning/invariants.py: e.g. two blocks held at once where every trace held one),
  run in the safe completion, the model the invariants were found in;
* `unseen-link`: a step needs a new-predicate atom that an earlier step (or the start)
  made, with the two steps' arguments bound in a way no trace showed (a satellite's
  instrument calibrated on the power another instrument was switched on with);
* `m-tilde`: M~ itself explains every trace (a candidate with no edit), so the
  demonstrations never needed knowledge M~ lacks and the plan trusts M~ there.
"""

from __future__ import annotations

from dataclasses import dataclass

from concretize.learning.candidates import CandidateSet
from concretize.learning.invariants import links_in
from concretize.planning.outcome import UNLIMITED, Budget, BudgetStop, Outcome, Status
from concretize.robust.worlds import WorldSet, simulate_in, states_in
from concretize.strips.plans import Plan, format_step

UNOBSERVED = "unobserved"
CONTEXT = "unseen-context"
UNDEMONSTRATED = "undemonstrated"
UNSEEN = "unseen-state"
UNSEEN_LINK = "unseen-link"
M_TILDE = "m-tilde"


@dataclass(frozen=True)
class Bet:
    """One thing the plan relies on that the demonstrations never showed."""

    kind: str  # UNOBSERVED, CONTEXT, UNDEMONSTRATED, UNSEEN, UNSEEN_LINK or M_TILDE
    step: int | None  # 1-based step of the plan, None for M_TILDE
    action: str  # the step, e.g. `(drop b1 g1)`
    edit: str  # the unobserved edit or context (UNOBSERVED, CONTEXT), what was unseen (UNSEEN, UNSEEN_LINK), else ''
    models: tuple[str, ...]  # the candidates (files) whose worlds it concerns

    def describe(self) -> str:
        if self.kind == M_TILDE:
            return "M~ itself explains every trace: no demonstration needed knowledge M~ lacks, the plan trusts M~"
        if self.kind == UNDEMONSTRATED:
            return f"step {self.step} {self.action}: no trace shows this action (its use of facts M~ lacks is untested)"
        if self.kind == UNSEEN_LINK:
            return f"step {self.step} {self.action}: {self.edit}, bound as no trace shows"
        if self.kind == UNSEEN:
            return f"step {self.step} {self.action}: reaches a state no trace shows ({self.edit} in every trace)"
        where = ", ".join(self.models[:3]) + (f" and {len(self.models) - 3} more" if len(self.models) > 3 else "")
        if self.kind == CONTEXT:
            return f"step {self.step} {self.action}: unlike every trace, fails if {self.edit} (context in {where})"
        return f"step {self.step} {self.action}: fails if {self.edit} (unobserved in {where})"

    def to_json(self) -> dict:
        return {"kind": self.kind, "step": self.step, "action": self.action, "edit": self.edit,
                "models": list(self.models)}  # fmt: skip


def find_bets(cs: CandidateSet, ws: WorldSet, plan: Plan) -> list[Bet]:
    """Every bet of `plan` over the worlds `ws` of the candidate set `cs` (module docstring)."""
    bets: list[Bet] = []
    if any(not c.new_predicates and not c.edits for c in cs.candidates):
        bets.append(Bet(M_TILDE, None, "", "", tuple(c.file for c in cs.candidates if not c.edits)))
    steps = list(plan.steps)
    if cs.demonstrated is not None and any(c.new_predicates for c in cs.candidates):
        shown = set(cs.demonstrated)
        first: dict[str, int] = {}
        for k, (op, _) in enumerate(steps):
            if op not in shown:
                first.setdefault(op, k)
        bets += [Bet(UNDEMONSTRATED, k + 1, format_step(steps[k]), "", ()) for k in sorted(first.values())]
    bets += _unobserved(cs, ws, steps)
    bets += _unseen(cs, ws, steps)
    bets += _unseen_links(cs, ws, steps)
    return bets


def _unseen_links(cs: CandidateSet, ws: WorldSet, steps) -> list[Bet]:
    """Each step that, in a candidate's world where the plan succeeds, needs an atom through a link no
    demonstrated link covers (learning/invariants.py)."""
    problem = ws.task.problem
    found: dict[tuple[int, str, str], list[str]] = {}
    for index, c in enumerate(cs.candidates):
        if not c.links:
            continue
        new = {p.name for p in c.new_predicates}
        for mu in sorted({tuple(ws.mu_atoms(w)) for w in ws.worlds if ws.models[w.model].index == index}):
            if not simulate_in(c.domain, problem, mu, steps).success:
                continue
            for k, link in links_in(c.domain, new, problem.init | frozenset(mu), steps):
                if any(shown.covers(link) for shown in c.links):
                    continue
                source = f"from {link.producer}" if link.producer else "from the start state"
                models = found.setdefault((k, format_step(steps[k]), f"needs ({link.predicate} ...) {source}"), [])
                if c.file not in models:
                    models.append(c.file)
    return [Bet(UNSEEN_LINK, k + 1, action, what, tuple(m)) for (k, action, what), m in sorted(found.items())]


def _unseen(cs: CandidateSet, ws: WorldSet, steps) -> list[Bet]:
    """The first step of the plan that breaks a candidate's invariant in one of its worlds (one bet per invariant)."""
    problem = ws.task.problem
    found: dict[tuple[int, str, str], list[str]] = {}
    for index, c in enumerate(cs.candidates):
        if not c.invariants or c.safe is None:
            continue
        for mu in sorted({tuple(ws.mu_atoms(w)) for w in ws.worlds if ws.models[w.model].index == index}):
            for k, state in enumerate(states_in(c.safe, problem, mu, steps)):  # the invariants' own model
                broken = next((inv for inv in c.invariants if inv.broken(state)), None)
                if broken is not None:
                    if k:  # a start state against it is the completion's business, not the plan's
                        models = found.setdefault((k, format_step(steps[k - 1]), broken.describe()), [])
                        if c.file not in models:
                            models.append(c.file)
                    break
    return [Bet(UNSEEN, k, action, what, tuple(models)) for (k, action, what), models in sorted(found.items())]


def _unobserved(cs: CandidateSet, ws: WorldSet, steps) -> list[Bet]:
    """The unobserved edits and contexts whose presence would make the plan fail where it succeeds in a
    candidate's world."""
    if not steps:
        return []
    problem = ws.task.problem
    mus: dict[int, set[tuple]] = {}
    for w in ws.worlds:
        mus.setdefault(ws.models[w.model].index, set()).add(tuple(ws.mu_atoms(w)))
    found: dict[tuple[int, str, str], list[str]] = {}
    for index, c in enumerate(cs.candidates):
        if not c.untested or index not in mus:
            continue
        for mu in sorted(mus[index]):
            base = simulate_in(c.domain, problem, mu, steps)
            if not base.success:
                continue
            skipped = {k for k, _ in base.skipped}
            for edit in c.untested:
                run = simulate_in(c.domain.with_atom(edit.operator, edit.part, edit.atom), problem, mu, steps)
                if run.success:
                    continue
                new = [k for k, _ in run.skipped if k not in skipped]
                step = new[0] if new else len(steps) - 1
                kind = UNOBSERVED if edit in c.unobserved else CONTEXT
                models = found.setdefault((step, format_step(steps[step]), str(edit), kind), [])
                if c.file not in models:
                    models.append(c.file)
    return [Bet(kind, k + 1, action, edit, tuple(m)) for (k, action, edit, kind), m in sorted(found.items())]


@dataclass(frozen=True)
class Settling:
    """How far a demonstration on one teaching problem would settle a plan's unobserved-edit bets."""

    problem: str
    settled: tuple[str, ...]  # the bets ("step k: edit") whose edit changes the problem's optimal cost
    total: int  # the unobserved-edit bets considered

    def to_json(self) -> dict:
        return {"problem": self.problem, "settled": list(self.settled), "total": self.total}


def settling(cs: CandidateSet, bets: list[Bet], problems, planner, budget: Budget = UNLIMITED) -> list[Settling]:
    """Rank teaching problems (name, projected problem) by the unobserved-edit bets a demonstration settles.

    A bet on edit e of candidate c is settled by problem Q when Q's optimal cost differs between c and
    c + e: then every plan of c's optimal cost fails in c + e (a demonstration from a world like c
    refutes c + e) and a demonstration from a world like c + e costs more than c allows (C3 refutes c).
    Where the costs are equal, some optimal plan may serve both and the demonstration need not decide.
    Best first; ties keep the order given. Past `budget` the problems judged so far are ranked (fewer than given).
    """
    from concretize.planning.backends import Instance

    considered = [(b, c) for b in bets if b.kind in (UNOBSERVED, CONTEXT) for c in cs.candidates if c.file in b.models]
    ranked = []
    try:
        for name, problem in problems:
            settled = []
            for bet, c in considered:
                edit = next(e for e in c.untested if str(e) == bet.edit)
                stricter = c.domain.with_atom(edit.operator, edit.part, edit.atom)
                own, strict = (_answer(planner.solve(Instance(d, problem), budget=budget))
                               for d in (c.domain, stricter))  # fmt: skip
                if (own and own.cost) != (strict and strict.cost):
                    settled.append(f"step {bet.step}: {bet.edit} ({c.file})")
            ranked.append(Settling(name, tuple(settled), len(considered)))
    except BudgetStop:
        pass
    return sorted(ranked, key=lambda s: -len(s.settled))


def _answer(outcome: Outcome):
    """The planner's answer; BudgetStop when a budget stopped it."""
    if outcome.status in (Status.TIME, Status.MEMORY):
        raise BudgetStop(outcome.detail or outcome.status.value)
    return outcome.answer()
