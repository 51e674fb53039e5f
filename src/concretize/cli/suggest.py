"""`concretize suggest`: which demonstration to ask for next."""

from __future__ import annotations

import argparse
import json
import time

from concretize.cli.options import finite_float, memory_option, planner_option
from concretize.evaluation.domains import PAPER_NAMES

LEGEND = (
    "score: expected weight of the candidates a demonstration keeps, ties between the teacher's optimal plans\n"
    "against us; best: ties in our favour; left: expected number kept; worst: most kept by any teacher world;\n"
    "cost: expected cost of the demonstration"
)


def cmd_suggest(args: argparse.Namespace) -> int:
    from concretize.api import suggest
    from concretize.cli.progress import Ticker
    from concretize.errors import EXIT_OK, EXIT_PARTIAL, InputError
    from concretize.learning.candidates import read_candidates
    from concretize.planning.outcome import Budget

    started = time.perf_counter()
    if args.top is not None and args.top < 1:
        raise InputError(f"--top must be at least 1, got {args.top}")
    if not args.generate and (args.out or args.count is not None or args.seed is not None):
        raise InputError("--count, --seed and --out go with --generate (they draw and write the generated problems)")
    if args.caution is not None and not args.settle:
        raise InputError("--caution goes with --settle (the robust plan whose bets are to be settled)")
    if args.force and not args.out:
        raise InputError("--force goes with --out (it replaces an earlier `suggest --out` directory)")
    out = _generated_output(args) if args.out else None  # checked and locked before the ranking
    cs = read_candidates(args.candidates)
    if args.settle:
        return _settle(cs, args)
    cut = False  # the time limit stopped the draw of a generated pool
    if args.generate:
        from concretize.evaluation.generators import complete_domain
        from concretize.evaluation.teaching import generated_pool
        from concretize.strips.pddl_io import problem_to_pddl

        count = 50 if args.count is None else args.count
        budget = Budget(None if args.time_limit is None else started + args.time_limit, args.memory_limit,
                        args.time_limit)  # fmt: skip
        pool = generated_pool(args.generate, cs.incomplete, count, 0 if args.seed is None else args.seed,
                              budget=budget)  # fmt: skip
        reason = budget.stop_reason() if len(pool) < count else None
        cut = reason is not None
        if cut:
            print(f"partial: the {reason} was reached while drawing the pool: "
                  f"{len(pool)} of {count} problems drawn; ranking those")  # fmt: skip
        elif len(pool) < count:
            print(f"note: the {args.generate} generator has only {len(pool)} distinct problems; ranking those")
        left = None if budget.deadline is None else max(0.01, budget.deadline - time.perf_counter())
        with Ticker(lambda: f"suggest: ranking {len(pool)} problems"):
            result = suggest(
                cs,
                [projected for _, _, projected in pool],
                max_worlds=args.max_worlds,
                time_limit=left,
                planner=args.planner,
                memory_limit=args.memory_limit,
            )
        if out is not None:
            complete = complete_domain(args.generate)
            out.write({f"{name}.pddl": problem_to_pddl(problem, complete) for name, problem, _ in pool})
            print(f"wrote {len(pool)} problem(s) to {args.out}")
    else:
        with Ticker(lambda: f"suggest: ranking {len(args.problems)} problems"):
            result = suggest(cs, args.problems, max_worlds=args.max_worlds, time_limit=args.time_limit,
                             planner=args.planner, memory_limit=args.memory_limit)  # fmt: skip
    code = EXIT_OK if result.complete and not cut else EXIT_PARTIAL
    shown = result.ranked if args.top is None else result.ranked[: args.top]
    if args.json:
        print(json.dumps(result.to_json(args.top), indent=2))
        return code
    worlds = sorted({r.worlds for r in result.ranked}) or [0]
    span = str(worlds[0]) if len(worlds) == 1 else f"{worlds[0]}-{worlds[-1]}"
    if not result.complete:
        print(
            f"partial: the {result.stop_reason} was reached; {len(result.unscored)} problem(s) not "
            f"scored and left out of the ranking: {' '.join(result.unscored)}"
        )
    print(
        f"ranked {len(result.ranked)} problem(s) against {len(result.candidates)} candidate(s) "
        f"({span} teacher worlds each) in {result.seconds:.2f} s"
    )
    width = max([len("problem"), *(len(r.name) for r in shown)])
    header = "  ".join(f"{h:>5}" for h in ("score", "best", "left", "worst", "cost"))
    print(f"{'rank':>4}  {'problem':<{width}}  {header}  verdict")
    for i, r in enumerate(shown, start=1):
        cost = "-" if r.teacher_cost is None else f"{float(r.teacher_cost):.1f}"
        verdict = r.why() if r.verdict == "useless" else r.verdict
        if not r.exact:
            verdict += " (approximate: sampled worlds or unsearched ties)"
        print(
            f"{i:>4}  {r.name:<{width}}  {float(r.score):>5.2f}  {float(r.best):>5.2f}  "
            f"{float(r.expected_survivors):>5.2f}  {r.worst_case:>5}  {cost:>5}  {verdict}"
        )
    print(LEGEND)
    top = result.top
    if top is not None and top.verdict != "useless":
        print(f"\n{top.name}: {top.why()}")
        for b in top.branches:
            print(f"  p = {float(b.probability):.2f}: keeps {' '.join(b.survivors)}")
    elif top is not None:
        print(f"\nno {'scored ' if not result.complete else ''}problem of the pool can tell the candidates apart")
    return code


def _generated_output(args: argparse.Namespace):
    """`--out DIR`: a new directory, or (with --force) one an earlier `suggest --out` wrote."""
    from concretize.errors import OutputError
    from concretize.outputs import prepare_dir, read_marker

    out = prepare_dir(args.out, "suggest", [args.candidates], args.force)
    owner = read_marker(out.path).get("written_by", "concretize suggest")
    if owner != "concretize suggest":
        out.release()
        raise OutputError(f"holds a result of `{owner}`; suggest --out writes a new directory", file=args.out)
    return out


def _settle(cs, args: argparse.Namespace) -> int:
    """`suggest --settle P`: the teaching problems ranked by how many of P's robust plan's bets they settle."""
    from concretize.api import read_projected_problem, robust_plan
    from concretize.errors import EXIT_OK, EXIT_PARTIAL, InputError
    from concretize.planning.backends import make_planner
    from concretize.planning.outcome import Budget
    from concretize.robust.bets import UNOBSERVED, settling

    if not args.problems:
        raise InputError("--settle ranks the problems given with --problems")
    budget = Budget.within(args.time_limit, args.memory_limit)
    result = robust_plan(cs, args.settle, caution=args.caution, planner=None, time_limit=args.time_limit,
                         memory_limit=args.memory_limit)  # fmt: skip
    bets = [b for b in result.bets if b.kind == UNOBSERVED]
    pool = [(p, read_projected_problem(p, cs)) for p in args.problems]
    planner = make_planner(args.planner)
    try:
        ranked = settling(cs, bets, pool, planner, budget)
    finally:
        planner.close()
    stop = result.stop_reason if not result.complete else None
    if stop is None and len(ranked) < len(pool):
        stop = budget.stop_reason() or "budget"
    code = EXIT_OK if stop is None else EXIT_PARTIAL
    if args.json:
        print(json.dumps({"plan": result.plan.lines(), "bets": [b.to_json() for b in bets],
                          "ranked": [r.to_json() for r in ranked], "complete": stop is None,
                          "stop_reason": stop}, indent=2))  # fmt: skip
        return code
    if stop is not None:
        judged = {r.problem for r in ranked}
        left = " ".join(p for p, _ in pool if p not in judged)
        what = f"{len(pool) - len(ranked)} problem(s) not judged: {left}" if result.complete else (
            "the robust plan is not proven optimal")  # fmt: skip
        print(f"partial: the {stop} was reached; {what}")
    print(f"the robust plan for {args.settle} ({len(result.plan)} steps) relies on {len(bets)} unobserved edit(s)")
    for b in bets:
        print(f"  - {b.describe()}")
    if not bets:
        print("nothing to settle: the plan relies on no unobserved edit")
        return code
    width = max([0, *(len(r.problem) for r in ranked)])
    for k, r in enumerate(ranked if args.top is None else ranked[: args.top], start=1):
        print(f"{k:>4}  {r.problem:<{width}}  settles {len(r.settled)} of {r.total}")
        for what in r.settled:
            print(f"        {what}")
    return code


def register(sub) -> None:
    p = sub.add_parser(
        "suggest",
        help="rank teaching problems by how much a demonstration would shrink the candidate set",
        description="For each problem, take every candidate world (model and start-state completion, with its "
        "weight) as the teacher, find its optimal plans and which candidates the model test keeps on them; rank the "
        "problems by the expected weight kept (lower is better). Ties between a teacher's optimal plans count "
        "against us (the worst one).",
    )
    p.add_argument("--candidates", required=True, metavar="DIR", help="a candidate directory written by learn")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--problems", nargs="+", metavar="P.pddl", help="projected problems (read against M~)")
    source.add_argument(
        "--generate",
        metavar="BENCHMARK",
        help=f"draw the problems from a benchmark's seeded generator ({', '.join(PAPER_NAMES)}), projected onto M~",
    )
    p.add_argument("--count", type=int, default=None, metavar="N", help="with --generate: how many problems (50)")
    p.add_argument("--seed", type=int, default=None, help="with --generate: the generator's seed (0)")
    p.add_argument(
        "--out",
        metavar="DIR",
        help="with --generate: write the problems (complete, for the teacher) to this new directory, whole",
    )
    p.add_argument("--force", action="store_true", help="replace the --out directory of an earlier suggest")
    p.add_argument("--top", type=int, default=None, metavar="K", help="show only the K best problems")
    p.add_argument(
        "--settle",
        metavar="P.pddl",
        help="instead: rank the --problems by how many of the unobserved edits that P's robust plan bets on a "
        "demonstration would settle (the edit changes the problem's optimal cost)",
    )
    p.add_argument(
        "--caution",
        type=finite_float,
        default=None,
        metavar="C",
        help="with --settle: the robust plan's caution (default 0.5; 0: the paper's plan over the minimal candidates)",
    )
    p.add_argument("--json", action="store_true", help="print the ranking as JSON")
    p.add_argument(
        "--max-worlds",
        type=int,
        default=None,
        metavar="N",
        help="teacher worlds enumerated exactly up to N per problem (512), else sampled",
    )
    p.add_argument(
        "--time-limit",
        type=finite_float,
        default=None,
        metavar="T",
        help="stop after T seconds: the problems scored so far are ranked, the others named (exit code 3)",
    )
    memory_option(p, "stop past MIB mebibytes of peak memory: the problems scored so far are ranked, the others "
                  "named (exit code 3)")  # fmt: skip
    planner_option(p, "planner of the model test's optimality searches and of --settle's optimal costs", "auto")
    p.set_defaults(func=cmd_suggest)
