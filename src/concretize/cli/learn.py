"""`concretize learn`: search the candidate models explaining a trace directory."""

from __future__ import annotations

import argparse
from fractions import Fraction
from pathlib import Path

from concretize.cli.options import finite_float, force_option, planner_option
from concretize.cli.signals import interrupted_exit_code
from concretize.errors import EXIT_NEGATIVE, EXIT_OK, EXIT_PARTIAL, EXIT_UNEXPLAINED
from concretize.learning import DEFAULTS
from concretize.learning.methods import METHODS


def _method_help() -> str:
    """The registered methods in words, the default marked: "brute force, sample-based search (default) or ..."."""
    words = [f"{text}{' (default)' if name == DEFAULTS['method'] else ''}" for name, (_, text) in METHODS.items()]
    return " or ".join([", ".join(words[:-1]), words[-1]] if len(words) > 1 else words)


def add_learn_options(p: argparse.ArgumentParser) -> None:
    """The search options shared by `learn` and `run`."""
    p.add_argument(
        "--method",
        choices=METHODS,
        default=DEFAULTS["method"],
        help=_method_help(),
    )
    p.add_argument(
        "--max-arity",
        type=int,
        default=DEFAULTS["max_arity"],
        metavar="K",
        help=f"arity bound of new predicates (default {DEFAULTS['max_arity']})",
    )
    p.add_argument(
        "--max-predicates",
        type=int,
        default=DEFAULTS["max_predicates"],
        metavar="S",
        help=f"at most S new predicates (sigma grows from 1 to S; default {DEFAULTS['max_predicates']})",
    )
    p.add_argument(
        "--max-changes",
        type=int,
        default=DEFAULTS["max_changes"],
        metavar="C",
        help=f"at most C edits per model (default {DEFAULTS['max_changes']})",
    )
    p.add_argument(
        "--init-facts",
        type=int,
        default=DEFAULTS["init_facts"],
        metavar="N",
        help=f"unknown start facts per trace, |mu| <= N (default {DEFAULTS['init_facts']}, as in the paper's IPC runs)",
    )
    p.add_argument(
        "--time-limit", type=finite_float, default=None, metavar="T", help="stop after T seconds (partial result)"
    )
    p.add_argument(
        "--max-models", type=int, default=None, metavar="N", help="stop after N models searched (partial result)"
    )
    p.add_argument(
        "--memory-limit",
        type=int,
        default=None,
        metavar="MIB",
        help="stop when the peak resident memory exceeds MIB mebibytes (partial result)",
    )
    p.add_argument(
        "--negative-edits",
        action="store_true",
        help="a new predicate may also go into an operator's negative precondition (M~ must declare "
        ":negative-preconditions; a larger search)",
    )
    p.add_argument("--recheck", action="store_true", help="OS: test every trace seen so far, not only the current one")
    p.add_argument(
        "--pure-os",
        action="store_true",
        help="OS as in the paper: end empty when the previous candidates cannot be extended, no restart from M~",
    )
    noisy = p.add_argument_group("imperfect teachers (docs/search.md; 0 is the paper's exact test)")
    noisy.add_argument(
        "--slack",
        type=slack_value,
        default=(0, 0.0),
        metavar="K|P%",
        help="C2 and C3 accept a trace within K of the model's optimum, or within P%% of the trace's cost",
    )
    noisy.add_argument(
        "--unjustified",
        type=int,
        default=0,
        metavar="N",
        help="up to N steps per trace may be excused: left out before the test (at most 4)",
    )
    noisy.add_argument(
        "--drop-traces", type=int, default=0, metavar="N", help="up to N traces may be set aside (bf, ss)"
    )
    noisy.add_argument(
        "--as-reached",
        type=int,
        default=0,
        metavar="N",
        help="up to N traces may be judged as demonstrations of the state they end in, not of their goal (bf, ss)",
    )
    noisy.add_argument(
        "--reorder",
        type=int,
        default=0,
        metavar="N",
        help="up to N exchanges of two steps at most 3 apart that M~ cannot tell from the trace (bf, ss; at most 3)",
    )
    noisy.add_argument(
        "--cut-detours",
        action="store_true",
        help="the detours the noise lines name may be cut out of their traces: the fewest cut steps, at least one",
    )
    planner_option(p, "planner of the optimality test C3", default="auto")


def slack_value(text: str) -> tuple[int, float]:
    """`--slack`: a cost K (an integer at least 0) or a share P% of the trace's cost (0 to 100)."""
    try:
        if text.endswith("%"):
            percent = Fraction(text[:-1])
            if not 0 <= percent <= 100:
                raise ValueError
            return 0, float(percent / 100)
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a cost K >= 0 or a percentage P% (0 to 100), got '{text}'") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0, got {value}")
    return value, 0.0


def settings_from(args: argparse.Namespace):
    """The search settings (`LearnSettings`) of `learn` and `run`."""
    from concretize.learning.settings import LearnSettings

    return LearnSettings(
        method=args.method,
        max_arity=args.max_arity,
        max_predicates=args.max_predicates,
        max_changes=args.max_changes,
        init_facts=args.init_facts,
        time_limit=args.time_limit,
        max_models=args.max_models,
        memory_limit=args.memory_limit,
        planner=args.planner,
        recheck=args.recheck,
        pure_os=args.pure_os,
        slack=args.slack[0],
        slack_ratio=args.slack[1],
        unjustified=args.unjustified,
        drop_traces=args.drop_traces,
        cut_detours=args.cut_detours,
        as_reached=args.as_reached,
        reorder=args.reorder,
        negative_edits=args.negative_edits,
    )


def summary_lines(result) -> list[str]:
    """The end-of-run summary table of a learned candidate set."""
    s = result.stats
    n = s.models_searched
    per = 1000 * s.seconds / n if n else 0.0
    rows = [
        ("method", s.method),
        ("traces", s.traces),
        ("models searched", f"{n:,}"),
    ]
    if s.method == "bf":  # BF judges most models by the failures of the models they extend (docs/search.md)
        rows.append(("of them tested", f"{s.tests:,} (the others refuted by a failing model they extend)"))
    rows += [
        ("models generated", f"{s.models_generated:,}"),
        ("C3 searches", f"{s.c3_calls:,} (+{s.c3_cache_hits:,} refuted by a cached cheaper plan)"),
        ("candidates", len(result.candidates)),
        ("time", f"{s.seconds:.2f} s ({per:.2f} ms per model searched)"),
        ("complete", "yes" if s.complete else f"no: {s.stop_reason} (candidates not proven minimal)"),
    ]
    if s.method == "bf" and s.model_space is not None:
        rows.append(("model space", f"{s.model_space:,} models within --max-changes and --max-predicates"))
    if s.method == "os":
        rows.append(("fail an earlier trace", s.fail_earlier_trace))
        rows.append(("restarts from M~", s.os_restarts))
    unobserved = sum(bool(c.unobserved) for c in result.candidates)
    contexts = sum(bool(c.contexts) for c in result.candidates)
    if result.candidates:
        rows.append(("unobserved edits", f"{unobserved} of {len(result.candidates)} candidates have some"))
        rows.append(("contexts", f"{contexts} of {len(result.candidates)} candidates have some"))
    if s.without_completion:
        rows.append(("safe completions", f"none for {s.without_completion} candidate(s): the time limit came first"))
    width = max(len(k) for k, _ in rows)
    return [f"  {k:<{width}}  {v}" for k, v in rows]


UNOBSERVED_SHOWN = 4


def unobserved_lines(c) -> list[str]:
    """A candidate's unobserved edits and contexts: constraints its safe completion adds that no trace tested."""
    lines = []
    for label, edits in (("unobserved", c.unobserved), ("contexts", c.contexts), ("link contexts", c.link_contexts)):
        if edits:
            shown = ", ".join(str(e) for e in edits[:UNOBSERVED_SHOWN])
            more = f" and {len(edits) - UNOBSERVED_SHOWN} more" if len(edits) > UNOBSERVED_SHOWN else ""
            lines.append(f"{label} ({len(edits)}, in {c.safe_file}): {shown}{more}")
    return lines


def explains_lines(result) -> list[str]:
    """A plain note when M~ itself is a candidate: the traces never needed the missing knowledge."""
    if not any(not c.edits for c in result.candidates):
        return []
    return [
        "note: M~ itself explains every trace (a candidate with 0 edits): no demonstration needed knowledge M~ "
        "lacks, so nothing was learned; plans over it trust M~ (demonstrate a problem where M~'s plan fails)"
    ]


def learn_from_args(args: argparse.Namespace, out: str | None = None):
    """The learning pipeline on the trace directory (and --domain), with the progress line; writes to `out`."""
    from concretize.api import learn
    from concretize.cli.progress import ProgressLine
    from concretize.outputs import read_marker

    partial = read_marker(args.traces).get("partial")
    if isinstance(partial, dict):
        print(f"note: {args.traces} is a partial trace directory (`traces` stopped at its "
              f"{partial.get('stop_reason')}); problem(s) not made: {' '.join(map(str, partial.get('not_made', [])))}")
    progress = ProgressLine()
    try:
        return learn(args.domain, args.traces, settings_from(args), out=out, force=args.force, progress=progress)
    finally:
        progress.done()


SHOWN = 10  # candidates printed in full by default (`--show`)


def show_count(text: str) -> int | None:
    """An argparse type for `--show`: a number of candidates, or `all` (None)."""
    if text == "all":
        return None
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number or 'all', got '{text}'") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0, got {value}")
    return value


def shown_candidates(result, show: int | None) -> list[tuple[int, object]]:
    """(number, candidate) of the candidates to print in full: the `show` of highest weight, in file order."""
    numbered = list(enumerate(result.candidates, start=1))
    if show is None or show >= len(numbered):
        return numbered
    top = sorted(numbered, key=lambda nc: -nc[1].weight)[:show]
    return sorted(top, key=lambda nc: nc[0])


def candidate_lines(number: int, c) -> list[str]:
    """One candidate in full: its weight, edit count, diff against M~, the traces it fails."""
    lines = [f"candidate {number} (weight {c.weight:.3f}, {c.cost} edits, {c.file}):"]
    lines += [f"    {line}" for line in c.diff] or ["    (no edit: M~ itself)"]
    if c.failed_traces:
        lines.append(f"    fails earlier trace(s): {', '.join(c.failed_traces)}")
    if c.set_aside:
        lines.append(f"    sets aside trace(s): {', '.join(c.set_aside)}")
    if c.as_reached:
        lines.append(f"    judges trace(s) {', '.join(c.as_reached)} by the state they reached (not their goal)")
    for trace, alternatives in c.excused.items():
        shown = " or ".join(", ".join(map(str, e)) or "none" for e in alternatives)
        lines.append(f"    excuses trace '{trace}' step(s) {shown}")
    for trace, alternatives in c.reordered.items():
        shown = " or ".join(", ".join(f"{k}<->{j}" for k, j in r) or "none" for r in alternatives)
        lines.append(f"    reorders trace '{trace}': exchanges step(s) {shown}")
    lines += [f"    {line}" for line in unobserved_lines(c)]
    return lines


def result_lines(result, show: int | None, out: Path) -> list[str]:
    """What `learn` prints: the candidates shown in full, where the rest are, the summary, the manifest."""
    from concretize.learning.candidates import MANIFEST

    shown = shown_candidates(result, show)
    lines = [line for number, c in shown for line in candidate_lines(number, c)]
    rest = len(result.candidates) - len(shown)
    if rest:
        weights = [c.weight for _, c in shown]
        lines.append(
            f"... {rest} more candidate(s), each of weight <= {min(weights):.3f}: "
            f"{out}/candidate_*.pddl and {out / MANIFEST} (--show all prints every one)"
            if weights
            else f"... {len(result.candidates)} candidate(s): {out}/candidate_*.pddl and {out / MANIFEST} "
            "(--show all prints every one)"
        )
    lines += summary_lines(result)
    lines += explains_lines(result)
    explained = explained_as_given(result)
    lines += [f"noise: {f.line(f.trace in explained)}" for f in result.noise]
    if not result.candidates and any(f.kind == "detour" for f in result.noise) and not result.settings.cut_detours:
        lines.append("noise: --cut-detours tests the traces without the detours named above (the fewest cut steps)")
    lines.append(f"wrote {out / MANIFEST}")
    return lines


def explained_as_given(result) -> set[str]:
    """The traces every candidate passes whole: none set aside, cut, excused, reordered or judged by the state it
    reached."""

    def whole(c, n: str) -> bool:
        untouched = n not in c.set_aside and n not in c.as_reached and n not in c.failed_traces
        return untouched and not any(c.excused.get(n, ())) and not any(c.reordered.get(n, ()))

    names = {f.trace for f in result.noise}
    return {n for n in names if result.candidates and all(whole(c, n) for c in result.candidates)}


def why_none(args: argparse.Namespace, result) -> list[str]:
    """Why a complete search found no candidate (learning/diagnosis.py), read from the trace directory again."""
    from concretize.api import read_traces
    from concretize.cli.progress import Ticker
    from concretize.learning.diagnosis import why_no_candidate
    from concretize.traces.dropped import read_record

    domain, traces = read_traces(args.domain, args.traces)
    with Ticker(lambda: "learn: no candidate; searching each trace alone for why"):
        return why_no_candidate(domain, traces, result.settings, result.stats, read_record(args.traces))


def unexplained_lines(result) -> list[str]:
    """Why nothing was searched: the traces no model explains, and the relaxations that would learn anyway."""
    names = result.stats.unexplained
    s = result.settings
    quoted = ", ".join(f"'{n}'" for n in names)
    options = [f"--drop-traces {len(names)} (set them aside)"]
    if not s.unjustified:
        options.append("--unjustified 1 (excuse a step, if one per trace is the trouble)")
    if any(f.kind == "after-goal" and f.trace in names for f in result.noise):
        options.append(f"--as-reached {len(names)} (judge them by the state they reached, not by their goal)")
    return [
        f"no model explains trace(s) {quoted}, whatever it adds (the noise lines above): nothing was searched",
        "to learn from them anyway: " + " or ".join(options),
    ]


def cmd_learn(args: argparse.Namespace) -> int:
    result = learn_from_args(args, out=args.out)
    for line in result_lines(result, args.show, Path(args.out)):
        print(line)
    if result.stats.unexplained:
        for line in unexplained_lines(result):
            print(f"why: {line}")
        return EXIT_UNEXPLAINED
    if result.complete and not result.candidates:
        for line in why_none(args, result):
            print(f"why: {line}")
    if result.stats.interrupted:
        return interrupted_exit_code()
    if not result.complete:
        return EXIT_PARTIAL
    return EXIT_OK if result.candidates else EXIT_NEGATIVE


def register(sub) -> None:
    p = sub.add_parser(
        "learn",
        help="search candidate models that explain teacher traces",
        description="Model-space search (paper III.E-G): add new predicates to the incomplete domain's "
        "operators, fewest changes first, until every trace is valid (C1), well-justified (C2) and optimal (C3). "
        "Exit codes: 0 candidates found, 1 none within the bounds, 3 a budget stopped the search "
        "(partial result written), 5 some trace is one no model explains (named; nothing searched), "
        "130 interrupted (143 by SIGTERM; partial result written).",
    )
    p.add_argument("--domain", metavar="INCOMPLETE.pddl", help="M~ (default: the trace directory's domain.pddl)")
    p.add_argument("--traces", required=True, metavar="DIR", help="trace directory")
    p.add_argument("--out", required=True, metavar="DIR", help="candidate directory to write")
    force_option(p)
    p.add_argument(
        "--show",
        type=show_count,
        default=SHOWN,
        metavar="N|all",
        help=f"print the N candidates of highest weight in full (default {SHOWN}), or all of them",
    )
    add_learn_options(p)
    p.set_defaults(func=cmd_learn)
