"""`concretize compare`: each candidate against a known true model M* (learning/compare.py)."""

from __future__ import annotations

import argparse
import json

from concretize.errors import EXIT_NEGATIVE, EXIT_OK


def comparison_lines(number: int, candidate, comparison) -> list[str]:
    """One candidate's comparison: verdict, alignment, edit counts, precision and recall, the differing edits."""
    lines = [f"candidate {number} ({candidate.file}, weight {candidate.weight:.3f}): {comparison.verdict}"]
    for name, a in comparison.alignment.items():
        lines.append(f"    {a.describe(name) if a is not None else f'{name}: shares no edit with a missing predicate'}")
    c = comparison
    lines.append(f"    edits: {len(c.matched)} matched, {len(c.missing)} missing, {len(c.extra)} extra")
    scores = "; ".join(
        f"{part} precision {s.matched}/{s.candidate} recall {s.matched}/{s.true}"
        if s.candidate or s.true
        else f"{part} -"
        for part, s in c.scores.items()
    )
    lines.append(f"    {scores}")
    lines += [f"    missing: {e}" for e in c.missing]
    lines += [f"    extra: {e}" for e in c.extra]
    return lines


def cmd_compare(args: argparse.Namespace) -> int:
    from concretize.api import compare

    done = compare(args.true_domain, args.candidates)
    cs, comparisons, counts = done.candidates, done.comparisons, done.counts
    if args.json:
        report = {
            "true_domain": args.true_domain,
            "candidates_dir": args.candidates,
            "missing_predicates": done.missing,
            "counts": counts,
            "candidates": [
                {"file": c.file, "weight": c.weight, **comp.to_json()}
                for c, comp in zip(cs.candidates, comparisons, strict=True)
            ],
        }
        print(json.dumps(report, indent=2))
    else:
        print(f"M* has {len(done.missing)} predicate(s) M~ lacks: {', '.join(done.missing) or 'none'}")
        for number, (c, comp) in enumerate(zip(cs.candidates, comparisons, strict=True), start=1):
            for line in comparison_lines(number, c, comp):
                print(line)
        summary = ", ".join(f"{n} {v}" for v, n in counts.items())
        print(f"{len(comparisons)} candidate(s): {summary}")
    return EXIT_OK if counts["equal"] else EXIT_NEGATIVE


def register(sub) -> None:
    p = sub.add_parser(
        "compare",
        help="compare candidate models with the true model",
        description="Compare each candidate of a candidate directory with the true model M* it was learned "
        "towards: which missing predicate each invented one is (renaming and argument order), the edits "
        "matched, missing and extra, precision and recall of preconditions, adds and deletes, and a verdict "
        "(equal, sub-model, super-model, other). Exit code 0 if some candidate equals M*, 1 if none does.",
    )
    p.add_argument("--true-domain", required=True, metavar="M*.pddl", help="the complete domain M*")
    p.add_argument("--candidates", required=True, metavar="DIR", help="a candidate directory written by learn")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    p.set_defaults(func=cmd_compare)
