"""The paper's packing story (Fig. 1) on the embedded example: what `concretize demo` prints."""

from __future__ import annotations

from collections.abc import Callable

from concretize.data import data_path, demonstrations
from concretize.planning.backends import Instance, Planner, make_planner
from concretize.planning.plan_evaluation import evaluate_plan
from concretize.strips.pddl_io import parse_domain, parse_problem
from concretize.strips.plans import Plan
from concretize.traces.projection import project_domain, project_problem

REMOVED = frozenset({"not_fragile"})
TEACHING = ("paper", "train2")


def _plan_lines(plan: Plan) -> list[str]:
    return [f"  {i:2d}. {line}" for i, line in enumerate(plan.lines(), start=1)]


def run_demo(out: Callable[[str], None] = print, planner_name: str = "builtin") -> int:
    """Print the default-plan failure on the packing domain; returns the exit code."""
    planner: Planner = make_planner(planner_name)
    complete = parse_domain(data_path("packing", "domain.pddl"))
    problem = parse_problem(data_path("packing", "demo.pddl"), complete)
    incomplete = project_domain(complete, REMOVED)
    projected = project_problem(problem, REMOVED)

    out("Packing domain (paper, Fig. 1). The robot's model M~ lacks the predicate")
    out("not_fragile: it does not know that fragile items must not be stacked on.")
    out(
        f"Problem: pack {', '.join(o.name for o in problem.objects if o.types == ('item',))};"
        " fragile: "
        + ", ".join(
            o.name
            for o in problem.objects
            if o.types == ("item",)
            and not any(a.predicate == "not_fragile" and a.args == (o.name,) for a in problem.init)
        )
    )
    out("")
    default = planner.solve(Instance(incomplete, projected)).answer()
    if default is None:
        out("The incomplete model has no plan for the demo problem.")
        return 1
    out(f"Default plan: optimal in M~ (cost {default.cost}):")
    for line in _plan_lines(default.plan):
        out(line)
    judged = evaluate_plan(complete, problem, default.plan, planner)
    out("")
    out("Executed in the true model M*:")
    out(f"  generous execution: {'goal reached' if judged.success_ge else 'goal NOT reached'}")
    if judged.success_strict:
        out("  strict execution: every step applicable")
    else:
        out(f"  strict execution: step {judged.failed_step} {judged.failed_action} is not applicable,")
        out(f"  unmet precondition: {' '.join(judged.unmet)}")
    truth = planner.solve(Instance(complete, problem)).answer()
    if truth is not None:
        out("")
        out(f"What the teacher would do (optimal in M*, cost {truth.cost}):")
        for line in _plan_lines(truth.plan):
            out(line)
    out("")
    result = learn_from_traces(complete, planner, out)
    out("")
    compare_plans(complete, problem, result, default.plan, out)
    return 0


def learn_from_traces(complete, planner: Planner, out: Callable[[str], None]):
    """Learn candidate models from the embedded teaching problems; returns the result."""
    from concretize.api import learn
    from concretize.traces.teacher import demonstrated_traces

    demos = demonstrations("packing", TEACHING, complete)
    incomplete, traces = demonstrated_traces(complete, REMOVED, demos, planner)
    out(f"Learning from {len(traces)} teacher traces (optimal in M*), with one unknown start fact per trace:")
    for t in traces:
        out(f"  {t.name}: {' '.join(t.plan.lines())}")
    result = learn(incomplete, traces, method="ss", init_facts=1, planner=planner.name)
    s = result.stats
    out(
        f"Sample-based search: {s.models_searched} models searched, {s.c3_calls} optimality searches, "
        f"{s.seconds:.2f} s; {len(result.candidates)} candidate models:"
    )
    for i, c in enumerate(result.candidates, start=1):
        edits = "; ".join(line[2:] for line in c.model.diff() if not line.startswith("+ predicate"))
        mark = "   <- the true not_fragile, up to renaming" if _is_not_fragile(c) else ""
        out(f"  {i}. weight {c.weight:.2f}  {c.model.predicate_defs[0]}  {edits}{mark}")
    return result


def compare_plans(complete, problem, result, default: Plan, out: Callable[[str], None]) -> None:
    """The robust plan over the learned candidates beside the default plan: probability, cost, outcome in M*."""
    from concretize.api import robust_plan
    from concretize.robust.planner import evaluate_steps

    robust = robust_plan(result, project_problem(problem, REMOVED), planner=None)
    ws = robust.worlds
    p_default, _ = evaluate_steps(ws, list(default.steps))
    out(f"Robust planning (paper III.H): {len(ws.worlds)} worlds, each candidate with each completion mu of the")
    out(f"demo's start state (|mu| <= {ws.families[0].max_size} new facts), equally likely:")
    judged = [evaluate_plan(complete, problem, p) for p in (default, robust.plan)]
    rows = [("", "default plan (optimal in M~)", "robust plan")]
    for i in range(max(len(default), len(robust.plan))):
        rows.append((f"{i + 1:2d}.", *(p.lines()[i] if i < len(p) else "" for p in (default, robust.plan))))
    rows += [
        ("cost", str(judged[0].cost), str(robust.cost)),
        ("P(success), worlds", f"{float(p_default):.2f}", f"{robust.probability:.2f}"),
        ("in M* (GE)", *("goal reached" if j.success_ge else "goal NOT reached" for j in judged)),
    ]
    width = max(len(r[1]) for r in rows) + 3
    for label, a, b in rows:
        out(f"  {label:<20}{a:<{width}}{b}".rstrip())
    out("Under generous execution a stack that a world forbids is skipped and a later place catches the")
    out("item: the robust plan hedges across the worlds, at a higher cost.")


def _is_not_fragile(candidate) -> bool:
    """Whether a candidate is `(not_fragile ?i2)` in stack's precondition, renamed."""
    return candidate.model.diff()[1:] == [f"+ pre(stack): ({candidate.model.names[0]} ?i2)"] and [
        a.types for a in candidate.model.predicate_defs[0].parameters
    ] == [("item",)]
