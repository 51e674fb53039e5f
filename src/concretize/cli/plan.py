"""`concretize plan`: the robust plan over candidate models; the world and search options `run` and `compile` share."""

from __future__ import annotations

import argparse

from concretize.cli.options import finite_float, memory_option, planner_option
from concretize.cli.signals import interrupted_exit_code
from concretize.errors import EXIT_OK, EXIT_PARTIAL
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


def check_plan_options(args: argparse.Namespace, search: bool = True) -> None:
    """Every world (and, with `search`, robust search) option checked before any work, named as given."""
    from dataclasses import replace

    from concretize.errors import SettingError

    settings = robust_settings(args)
    try:
        (settings if search else replace(settings, time_limit=None)).check()
    except SettingError as exc:
        raise exc.as_option(args.plan_time_limit_option if exc.setting == "time_limit" else None) from None


def plan_outputs(args: argparse.Namespace, inputs: list) -> tuple:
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


def plan_on(cs, args: argparse.Namespace, outputs: tuple, also: tuple = ()) -> int:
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
        which = {
            "default": "the default plan",
            "candidates": "the best of the candidates' own optimal plans",
        }.get(result.fallback, "the robust plan over the minimal candidates")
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
        fails = f"fails in {len(failing)} of {len(ws.worlds)} worlds"
        lines.append(f"the robust plan {fails}, of probability {mass:.4f} together")
        lines.append(f"  e.g. {ws.describe(w)}: {r.why()}")
    return lines


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def cmd_plan(args: argparse.Namespace) -> int:
    from concretize.learning.candidates import read_candidates

    outputs = plan_outputs(args, [args.candidates, args.problem])
    return plan_on(read_candidates(args.candidates), args, outputs)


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
