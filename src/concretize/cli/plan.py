"""`concretize plan`, `run`, `evaluate` and `compile`: robust planning over candidate models."""

from __future__ import annotations

import argparse
import json

from concretize.cli.options import finite_float, force_option, memory_option, planner_option, time_option
from concretize.cli.signals import interrupted_exit_code
from concretize.errors import EXIT_NEGATIVE, EXIT_OK, EXIT_PARTIAL
from concretize.robust import COMPLETIONS

MAX_BETS_SHOWN = 8


def add_plan_options(p: argparse.ArgumentParser, time_limit_flag: str = "--time-limit") -> None:
    """The world and search options shared by `plan` and `run`."""
    add_world_options(p)
    p.add_argument(
        time_limit_flag,
        dest="plan_time_limit",
        type=finite_float,
        default=None,
        metavar="T",
        help="stop the robust search after T seconds: best plan found and proven upper bound (exit 3)",
    )
    p.add_argument(
        "--caution",
        type=finite_float,
        default=None,
        metavar="C",
        help="share of each candidate's weight moved to its safe completion, the candidate with every constraint "
        "the traces never tested (0..1; default 0.5; 0 is the paper's worlds: the minimal candidates alone)",
    )
    p.set_defaults(plan_time_limit_option=time_limit_flag)
    p.add_argument("--out", required=True, metavar="PLAN", help="write the robust plan here (IPC format)")
    p.add_argument("--report", metavar="FILE", help="write the JSON report here (default: PLAN.json)")


def add_world_options(p: argparse.ArgumentParser) -> None:
    """How the worlds are made from the candidate set (docs/spec.md §5)."""
    p.add_argument("--problem", required=True, metavar="P.pddl", help="the projected problem (read against M~)")
    p.add_argument(
        "--init-completions",
        choices=COMPLETIONS,
        default=COMPLETIONS[0],
        help="start-state completions mu per model: |mu| <= the learning run's --init-facts (default), "
        "or every subset of the new atoms (the paper's compilation); all equally likely",
    )
    p.add_argument(
        "--max-worlds",
        type=int,
        default=None,
        metavar="N",
        help="enumerate the worlds exactly up to N (default 4096), else sample them",
    )
    p.add_argument("--samples", type=int, default=None, metavar="N", help="worlds drawn beyond --max-worlds (2000)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the sampling (default 0)")


def robust_settings(args: argparse.Namespace):
    """The `RobustSettings` of the world and search options (an option not given takes its default there)."""
    from concretize.robust.settings import RobustSettings

    planner = {"planner": args.planner} if hasattr(args, "planner") else {}  # compile makes no default plan
    return RobustSettings.given(
        init_completions=args.init_completions,
        max_worlds=args.max_worlds,
        samples=args.samples,
        seed=args.seed,
        caution=getattr(args, "caution", None),
        time_limit=getattr(args, "plan_time_limit", None),
        memory_limit=getattr(args, "memory_limit", None),
        **planner,
    )


def _worlds(cs, args: argparse.Namespace, deadline: float | None = None):
    """The worlds of the candidate set on `--problem`, as the world options say (drawn until `deadline`)."""
    from concretize.api import read_projected_problem
    from concretize.errors import SettingError
    from concretize.robust.worlds import build_worlds

    s = robust_settings(args)
    # The paper's worlds, the candidates alone: the compilation has no twin worlds (docs/search.md).
    try:
        return build_worlds(cs, read_projected_problem(args.problem, cs), s.init_completions, s.max_worlds, s.samples,
                            s.seed, deadline=deadline)  # fmt: skip
    except SettingError as exc:
        raise (exc.as_option() if exc.setting in ("max_worlds", "samples") else exc) from None


def check_plan_options(args: argparse.Namespace, search: bool = True) -> None:
    """Every world (and, with `search`, robust search) option checked before any work, named as given."""
    from dataclasses import replace

    from concretize.errors import SettingError

    settings = robust_settings(args)
    try:
        (settings if search else replace(settings, time_limit=None)).check()
    except SettingError as exc:
        raise exc.as_option(args.plan_time_limit_option if exc.setting == "time_limit" else None) from None


def _plan_outputs(args: argparse.Namespace, inputs: list) -> tuple:
    """The plan file and its report, checked and locked before the work (the options first)."""
    from concretize.outputs import prepare_file
    from concretize.robust.planner import report_file

    check_plan_options(args)
    plan = prepare_file(args.out, inputs)
    if plan.special and not args.report:
        from concretize.errors import OutputError

        raise OutputError(
            f"is a device or a pipe, beside which no report can be written ({report_file(args.out)}); "
            "give --report FILE for the JSON report",
            file=args.out,
        )
    return plan, prepare_file(args.report or report_file(args.out), inputs)


def _plan_on(cs, args: argparse.Namespace, outputs: tuple, also: tuple = ()) -> int:
    """The robust planning pipeline on the candidate set `cs`: write the plan and report (with the deferred
    outputs `also`, as one unit), print a summary."""
    from concretize.api import robust_plan
    from concretize.cli.progress import ProgressLine
    from concretize.errors import SettingError
    from concretize.outputs import commit

    plan_out, report_out = outputs
    progress = ProgressLine()
    try:
        settings = robust_settings(args)
        result = robust_plan(cs, args.problem, settings, out=plan_out, report=report_out, progress=progress)
    except SettingError as exc:
        if exc.setting == "time_limit":
            raise exc.as_option(args.plan_time_limit_option) from None
        if exc.setting in ("caution", "max_worlds", "samples"):
            raise exc.as_option() from None
        raise
    finally:
        progress.done()
    commit(plan_out, report_out, *also, deferred=True)
    if not cs.complete:
        print("note: the learning was stopped by a budget; the candidates are not proven minimal")
    for line in summary_lines(result):
        print(line)
    print(f"wrote {plan_out.shown} and {report_out.shown}")
    if result.interrupted:
        return interrupted_exit_code()
    return EXIT_OK if result.complete else EXIT_PARTIAL


def summary_lines(result) -> list[str]:
    """What `plan` and `run` print: the worlds, the robust and the default plan, failing worlds."""
    ws = result.worlds
    bound = f"|mu| <= {ws.families[0].max_size}" if ws.completions == "learned" else "any subset of the new atoms"
    kind = f"{len(ws.worlds)}" if ws.exact else f"{len(ws.worlds)} distinct in {ws.samples} draws of {ws.population}"
    safe = ws.safe_models
    models = _count(len(ws.models) - safe, "candidate model")
    if safe:
        models += f"; {_count(safe, 'safe completion')}, caution {float(ws.caution):g}"
    lines = [f"worlds: {kind} ({models}; {ws.completions} start-state completions, {bound})"]
    if result.complete:
        status = "optimal"
    elif result.interrupted:
        status = f"search {result.stop_reason}, not proven optimal"
    else:
        status = f"search stopped by the {result.stop_reason}, not proven optimal"
    lines.append(
        f"robust plan: {len(result.plan)} steps, cost {result.cost}, "
        f"success probability {result.probability:.4f} over the worlds ({status})"
    )
    if result.fallback:
        which = "the default plan" if result.fallback == "default" else "the robust plan over the minimal candidates"
        lines.append(f"  the search stopped before it found a plan better than {which}: that is the plan")
    if not result.complete:
        lines.append(f"  no plan has a success probability above {result.upper_bound:.4f} (the proven bound)")
    if result.estimate is not None:
        e = result.estimate
        lines.append(
            f"  estimated on {e.samples} fresh draws: {e.probability:.4f} (95% interval {e.low:.4f} to {e.high:.4f})"
        )
    for i, line in enumerate(result.plan.lines(), start=1):
        lines.append(f"  {i:2d}. {line}")
    if result.default is not None:
        d = result.default
        lines.append(
            f"default plan (optimal in M~): {len(d.plan)} steps, cost {d.cost}, success probability {d.probability:.4f}"
        )
    if result.bets:
        lines.append(f"bets: the plan relies on {len(result.bets)} thing(s) no demonstration showed")
        lines += [f"  - {b.describe()}" for b in result.bets[:MAX_BETS_SHOWN]]
        if len(result.bets) > MAX_BETS_SHOWN:
            lines.append(f"  ... and {len(result.bets) - MAX_BETS_SHOWN} more in the report")
    else:
        lines.append("bets: none (the plan relies on nothing the demonstrations left untested)")
    failing = [(w, r) for w, r in zip(ws.worlds, result.runs, strict=True) if not r.success]
    if failing:
        w, r = max(failing, key=lambda wr: wr[0].probability)
        mass = float(sum(w.probability for w, _ in failing))
        lines.append(f"the robust plan fails in {len(failing)} of {len(ws.worlds)} worlds (probability {mass:.4f})")
        lines.append(f"  e.g. {ws.describe(w)}: {r.why()}")
    return lines


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def cmd_plan(args: argparse.Namespace) -> int:
    from concretize.learning.candidates import read_candidates

    outputs = _plan_outputs(args, [args.candidates, args.problem])
    return _plan_on(read_candidates(args.candidates), args, outputs)


def cmd_run(args: argparse.Namespace) -> int:
    from concretize.cli.learn import learn_from_args
    from concretize.outputs import commit, prepare_dir

    inputs = [args.traces, args.domain, args.problem]
    outputs = _plan_outputs(args, inputs)
    for o in outputs:
        o.defer()  # the plan, its report and the candidates are written together, as one unit
    also = ()
    if args.candidates_out:
        also = (prepare_dir(args.candidates_out, "learn", inputs, args.force).defer(),)
    result = learn_from_args(args, out=also[0] if also else None)
    s = result.stats
    if s.interrupted:
        commit(*also, deferred=True)
        print(f"learning interrupted after {s.models_searched} models; no plan made")
        if also:
            print(f"wrote the partial candidate set to {args.candidates_out}")
        return interrupted_exit_code()
    done = "complete" if result.complete else f"stopped: {s.stop_reason}, candidates not proven minimal"
    print(
        f"learned {len(result.candidates)} candidate model(s) from {len(result.traces)} trace(s): "
        f"{s.models_searched} models searched, {s.seconds:.2f} s ({done})"
    )
    if not result.complete and not result.candidates:  # a budget stopped learning before any candidate
        commit(*also, deferred=True)
        print(f"partial: learning stopped ({s.stop_reason}) before it found a candidate; no plan made"
              + (f"; wrote the partial candidate set to {args.candidates_out}" if also else ""))  # fmt: skip
        return EXIT_PARTIAL
    code = _plan_on(result, args, outputs, also)
    return code if result.complete else EXIT_PARTIAL


def cmd_evaluate(args: argparse.Namespace) -> int:
    from concretize.planning.backends import make_planner
    from concretize.planning.outcome import Budget
    from concretize.planning.plan_evaluation import evaluate_plan
    from concretize.strips.pddl_io import parse_domain, parse_problem
    from concretize.strips.plans import read_plan

    domain = parse_domain(args.true_domain)
    problem = parse_problem(args.problem, domain)
    plan = read_plan(args.plan, domain, problem)
    budget = Budget.within(args.time_limit, args.memory_limit)
    ev = evaluate_plan(domain, problem, plan, make_planner(args.planner), budget)
    code = (EXIT_OK if ev.success_ge else EXIT_NEGATIVE) if ev.optimum_stopped is None else EXIT_PARTIAL
    if args.json:
        print(json.dumps(ev.to_json()))
    else:
        print(f"{args.plan}: {len(plan)} steps, cost {ev.cost}")
        print(f"  generous execution: {'goal reached' if ev.success_ge else 'goal NOT reached'}")
        if ev.success_strict:
            print("  strict execution: every step applicable, goal reached")
        elif not len(plan):
            print("  strict execution: no steps, goal NOT reached")
        elif ev.failed_step is None:
            print("  strict execution: every step applicable, goal NOT reached")
        else:
            print(f"  strict execution: step {ev.failed_step} {ev.failed_action} fails, unmet {' '.join(ev.unmet)}")
        if ev.optimum_stopped is not None:
            print(f"  optimal cost unknown: its search stopped at the {ev.optimum_stopped}")
        elif ev.optimal_cost is None:
            print("  the problem has no plan in this model")
        elif ev.cost_increase is None:
            print(f"  optimal cost {ev.optimal_cost}: no cost increase, the plan does not reach the goal")
        else:
            print(f"  optimal cost {ev.optimal_cost}: cost increase {ev.cost_increase:+d}")
    return code


def cmd_compile(args: argparse.Namespace) -> int:
    from concretize.learning.candidates import read_candidates
    from concretize.outputs import prepare_dir
    from concretize.planning.outcome import Budget, BudgetStop
    from concretize.robust.compile_pff import PFF_LIMITS, compile_worlds, limit_warnings, write_compiled
    from concretize.robust.pff_evaluation import success_probability
    from concretize.robust.pff_reader import read_compiled
    from concretize.robust.planner import evaluate_steps
    from concretize.strips.plans import read_plan

    check_plan_options(args, search=False)
    out = prepare_dir(args.out, "compile", [args.candidates, args.problem, args.plan], args.force)
    budget = Budget.within(args.time_limit, args.memory_limit)
    cs = read_candidates(args.candidates)
    try:
        ws = _worlds(cs, args, budget.deadline)
        budget.check()  # a sample cut short by the deadline is not the worlds asked for
        problem = ws.task.problem
        plan = read_plan(args.plan, cs.incomplete, problem) if args.plan else None  # checked before any write
        compiled = compile_worlds(ws, args.threshold, budget)
    except BudgetStop as stop:
        print(f"partial: compile stopped at its {stop.reason}; nothing written to {args.out}")
        return EXIT_PARTIAL
    header = f"; Written by `concretize compile` from {args.candidates} and {args.problem} (Probabilistic-FF input)."
    domain_file, problem_file = write_compiled(out, compiled, header)
    sizes = f"{len(compiled.actions)} actions, {len(compiled.cpts)} uncertain initial facts"
    print(f"wrote {domain_file} and {problem_file}: {sizes}")
    for warning in limit_warnings(compiled):
        print(f"warning: {warning}")
    if plan is not None:
        p_compiled = success_probability(read_compiled(args.out), list(plan.steps))
        p_worlds, _ = evaluate_steps(ws, list(plan.steps))
        print(f"{args.plan}: P(goal) = {p_compiled:.6f} in the compiled problem (after {compiled.actions[0].name}),")
        print(f"  {float(p_worlds):.6f} over the worlds (Theorem 5); threshold {args.threshold:g}")
        if len(plan) + 1 > PFF_LIMITS["plan length"]:
            print(f"warning: {len(plan) + 1} steps exceed Probabilistic-FF's plan length limit")
    return EXIT_OK


def register(sub) -> None:
    p = sub.add_parser(
        "plan",
        help="the robust plan over the candidate models",
        description="Plan for the highest probability of reaching the goal under generous execution over the "
        "candidate worlds (model x start-state completion), cheapest among those (paper III.H, docs/spec.md §5). "
        "Writes the plan (IPC format) and a JSON report. Exit codes: 0 optimal plan found, 2 bad input "
        "(empty candidate set, unknown objects, unsolvable problem), 3 time limit (best plan found written).",
    )
    p.add_argument("--candidates", required=True, metavar="DIR", help="candidate directory written by learn")
    add_plan_options(p)
    memory_option(p, "stop the robust search past MIB mebibytes of peak memory: best plan found (exit 3)")
    planner_option(p, "planner of the default plan (optimal in M~)")
    p.set_defaults(func=cmd_plan)

    from concretize.cli.learn import add_learn_options

    p = sub.add_parser(
        "run",
        help="learn candidate models from traces, then plan robustly",
        description="`concretize learn` followed by `concretize plan`: the trace directory carries M~ as "
        "domain.pddl, the problem is projected. --time-limit bounds the learning, --plan-time-limit the planning. "
        "Exit codes as for plan; 3 also when a budget stopped the learning.",
    )
    p.add_argument("--domain", metavar="INCOMPLETE.pddl", help="M~ (default: the trace directory's domain.pddl)")
    p.add_argument("--traces", required=True, metavar="DIR", help="trace directory")
    p.add_argument("--candidates-out", metavar="DIR", help="also write the learned candidate set here")
    force_option(p, "--candidates-out")
    add_learn_options(p)
    add_plan_options(p, time_limit_flag="--plan-time-limit")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser(
        "evaluate",
        help="judge a plan in the true model M*",
        description="Execute a plan in the complete model from the complete problem's initial state: success under "
        "generous and strict semantics (first failing step and its unmet precondition), cost against the optimal "
        "cost in M*. Exit codes: 0 the plan reaches the goal under GE, 1 it does not, 2 bad input, 3 a limit "
        "stopped the search for the optimal cost.",
    )
    p.add_argument("--true-domain", required=True, metavar="M*.pddl", help="the complete domain")
    p.add_argument("--problem", required=True, metavar="P.pddl", help="the complete (unprojected) problem")
    p.add_argument("--plan", required=True, metavar="PLAN", help="the plan to judge (IPC format)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    time_option(p, "stop the search for the optimal cost after T seconds: it is unknown (exit 3)")
    memory_option(p, "stop the search for the optimal cost past MIB mebibytes of peak memory (exit 3)")
    planner_option(p, "planner of the optimal cost in M*", "auto")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser(
        "compile",
        help="write the compiled conformant probabilistic problem (Probabilistic-FF input)",
        description="The paper's compilation (III.H, docs/spec.md §7) of the candidate worlds into one conformant "
        "probabilistic problem in Probabilistic-FF's language: DIR/domain.pddl and DIR/problem.pddl. With --plan, "
        "evaluate a plan on the written problem (Theorem 5: the same probability as over the worlds).",
    )
    p.add_argument("--candidates", required=True, metavar="DIR", help="candidate directory written by learn")
    add_world_options(p)
    p.add_argument("--threshold", required=True, type=finite_float, metavar="RHO", help="goal probability threshold")
    p.add_argument("--out", required=True, metavar="DIR", help="directory to write domain.pddl and problem.pddl")
    force_option(p)
    p.add_argument("--plan", metavar="PLAN", help="a plan (without the initialising action) to evaluate")
    time_option(p, "stop after T seconds of building the worlds and compiling them (exit 3, nothing written)")
    memory_option(p, "stop past MIB mebibytes of peak memory (exit 3, nothing written)")
    p.set_defaults(func=cmd_compile)
