"""The `concretize` command line."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from pathlib import Path

from concretize import __version__
from concretize.errors import ConcretizeError, InputError

EXIT_OK = 0
EXIT_INTERRUPTED = 130

# Modules that add subcommands: each defines `register(subparsers)`, which adds its
# parsers with `set_defaults(func=...)`; imports inside the handlers keep start-up fast.
COMMAND_MODULES: list[str] = [
    "concretize.cli.learn",
    "concretize.cli.plan",
    "concretize.cli.show",
    "concretize.cli.bench",
    "concretize.cli.suggest",
]


def planner_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--planner",
        choices=["builtin", "fd"],
        default="builtin",
        help="optimal planner: the in-process A* (default) or Fast Downward",
    )


def cmd_demo(args: argparse.Namespace) -> int:
    if args.visual:
        from concretize.evaluation.visual import run_visual_demo

        return run_visual_demo(args.out, planner_name=args.planner)
    from concretize.cli.demo import run_demo

    return run_demo(planner_name=args.planner)


def cmd_remove(args: argparse.Namespace) -> int:
    from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_problem, problem_to_pddl
    from concretize.traces.projection import check_removable, parse_predicate_list, project_domain, project_problem

    names = parse_predicate_list(args.predicates)
    seen: dict[str, str] = {}
    for file in args.problems:
        base = Path(file).name
        if base == "domain.pddl":
            raise InputError(
                "a problem file may not be called domain.pddl (the name of the projected domain)", file=file
            )
        if base in seen:
            raise InputError(f"{seen[base]} has the same file name; both would be written to {base}", file=file)
        seen[base] = file
    domain = parse_domain(args.domain)
    problems = [(str(p), parse_problem(p, domain)) for p in args.problems]
    check_removable(domain, names, problems, domain_file=args.domain)
    # Every input is checked: only now is anything written.
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    incomplete = project_domain(domain, names)
    (out / "domain.pddl").write_text(domain_to_pddl(incomplete))
    print(f"wrote {out / 'domain.pddl'} (without {', '.join(sorted(names))})")
    for file, problem in problems:
        target = out / Path(file).name
        target.write_text(problem_to_pddl(project_problem(problem, names), incomplete))
        print(f"wrote {target}")
    return EXIT_OK


def cmd_traces(args: argparse.Namespace) -> int:
    from concretize.planning.backends import make_planner
    from concretize.strips.pddl_io import parse_domain, parse_problem
    from concretize.traces.projection import check_removable, parse_predicate_list
    from concretize.traces.teacher import teacher_traces, write_trace_dir

    names = parse_predicate_list(args.remove)
    domain = parse_domain(args.domain)
    stems = [Path(p).stem for p in args.problems]
    if len(set(stems)) != len(stems):
        raise InputError("two problem files have the same name; trace names must be unique")
    if "domain" in stems:
        file = args.problems[stems.index("domain")]
        raise InputError("a problem file may not be called domain.pddl (the name of the projected domain)", file=file)
    problems = [(p, parse_problem(p, domain)) for p in args.problems]
    check_removable(domain, names, problems, domain_file=args.domain)
    named = [(Path(p).stem, problem) for p, problem in problems]
    incomplete, traces = teacher_traces(domain, names, named, make_planner(args.planner))
    write_trace_dir(args.out, incomplete, traces)
    for t in traces:
        print(f"{t.name}: {len(t.plan)} steps, cost {t.cost}")
    print(f"wrote {len(traces)} trace(s) and domain.pddl (M~ without {', '.join(sorted(names))}) to {args.out}")
    return EXIT_OK


def cmd_solve(args: argparse.Namespace) -> int:
    from concretize.planning.backends import Instance, make_planner
    from concretize.strips.pddl_io import parse_domain, parse_problem
    from concretize.strips.plans import plan_to_text

    domain = parse_domain(args.domain)
    problem = parse_problem(args.problem, domain)
    planner = make_planner(args.planner)
    result = planner.solve(Instance(domain, problem), bound=args.bound)
    if result is None:
        what = f"no plan cheaper than {args.bound}" if args.bound is not None else "the problem is unsolvable"
        print(what)
        return 1
    unit = not (domain.has_action_costs and problem.metric)
    text = plan_to_text(result.plan, result.cost, unit)
    if args.out:
        Path(args.out).write_text(text)
        print(f"wrote {args.out} ({len(result.steps)} steps, cost {result.cost})")
    else:
        sys.stdout.write(text)
    return EXIT_OK


def cmd_check(args: argparse.Namespace) -> int:
    from concretize.strips.pddl_io import parse_domain, parse_problem
    from concretize.strips.plans import read_plan
    from concretize.traces.judge import evaluate_plan

    domain = parse_domain(args.domain)
    print(
        f"{args.domain}: domain '{domain.name}', {len(domain.operators)} actions, {len(domain.predicates)} predicates"
    )
    if args.problem:
        problem = parse_problem(args.problem, domain)
        print(f"{args.problem}: problem '{problem.name}', {len(problem.objects)} objects")
        if args.plan:
            plan = read_plan(args.plan, domain, problem)
            ev = evaluate_plan(domain, problem, plan)
            strict = (
                "valid"
                if ev.success_strict
                else (f"step {ev.failed_step} {ev.failed_action} fails, unmet {' '.join(ev.unmet)}")
            )
            ge = "valid" if ev.success_ge else "goal not reached"
            print(f"{args.plan}: {len(plan)} steps, cost {ev.cost}; GE: {ge}; strict: {strict}")
            return EXIT_OK if ev.success_ge else 1
    elif args.plan:
        raise InputError("--plan needs --problem")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="concretize",
        description="Domain concretization: recover predicates missing from a STRIPS domain "
        "from optimal demonstrations, and plan robustly under what remains unknown.",
    )
    parser.add_argument("--version", action="version", version=f"concretize {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser(
        "demo",
        help="run the paper's packing example end to end",
        description="Run the paper's packing example (Fig. 1): the plan that is optimal "
        "in the incomplete model, and what happens when it runs in the true model.",
    )
    planner_option(p)
    p.add_argument("--visual", action="store_true", help="draw the robot packing scenario (Fig. 3) instead")
    p.add_argument("--out", default=".", metavar="DIR", help="with --visual: directory for the pictures (default: .)")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser(
        "remove",
        help="write M~: a domain (and problems) without some predicates",
        description="Project a domain and problems onto fewer predicates (SPEC 1).",
    )
    p.add_argument("--predicates", required=True, metavar="P,Q", help="comma-separated predicates to remove")
    p.add_argument("domain", metavar="DOMAIN", help="the complete domain M*")
    p.add_argument("problems", metavar="PROBLEM", nargs="*", help="problems to project")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.set_defaults(func=cmd_remove)

    p = sub.add_parser(
        "traces",
        help="write teacher traces: optimal plans in M*, projected onto M~",
        description="Solve each problem optimally in the complete domain and write a trace "
        "directory: domain.pddl (M~), NAME.pddl (projected problem), NAME.plan.",
    )
    p.add_argument("--domain", required=True, metavar="DOMAIN", help="the complete domain M*")
    p.add_argument("--remove", required=True, metavar="P,Q", help="comma-separated predicates to remove")
    p.add_argument("problems", metavar="PROBLEM", nargs="+", help="problems of the complete domain")
    p.add_argument("--out", required=True, metavar="DIR", help="trace directory to write")
    planner_option(p)
    p.set_defaults(func=cmd_traces)

    p = sub.add_parser(
        "solve",
        help="find an optimal plan",
        description="Find an optimal plan (or, with --bound B, a plan cheaper than B).",
    )
    p.add_argument("domain", metavar="DOMAIN")
    p.add_argument("problem", metavar="PROBLEM")
    p.add_argument("--bound", type=int, default=None, metavar="B", help="only plans cheaper than B")
    p.add_argument("--out", metavar="PLAN", help="write the plan here instead of to stdout")
    planner_option(p)
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser(
        "check",
        help="validate a domain, a problem and a plan",
        description="Parse and validate PDDL files; with a plan, execute it (GE and strict).",
    )
    p.add_argument("domain", metavar="DOMAIN")
    p.add_argument("problem", metavar="PROBLEM", nargs="?")
    p.add_argument("--plan", metavar="PLAN")
    p.set_defaults(func=cmd_check)

    for module in COMMAND_MODULES:
        importlib.import_module(module).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `concretize` script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ConcretizeError as exc:
        print(f"concretize: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("concretize: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_OK
