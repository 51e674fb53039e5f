"""Incompleteness by projection: M~ = M* without some predicates (paper III.D, docs/spec.md §1)."""

from __future__ import annotations

from collections.abc import Sequence

from concretize.errors import InputError
from concretize.strips.model import Domain, Problem


def parse_predicate_list(text: str) -> frozenset[str]:
    """`p,q` from the command line as a set of lower-case predicate names."""
    names = frozenset(n.strip().lower() for n in text.split(",") if n.strip())
    if not names:
        raise InputError("--predicates/--remove needs at least one predicate name")
    return names


def check_removable(
    domain: Domain,
    names: frozenset[str],
    problems: Sequence[tuple[str, Problem]] = (),
    domain_file: str | None = None,
) -> None:
    """Raise if a name is not a predicate of `domain` (read from `domain_file`) or occurs in a goal.

    `problems` are (file, problem) pairs; each error names the file it is about.
    """
    unknown = sorted(n for n in names if not domain.has_predicate(n))
    if unknown:
        known = ", ".join(p.name for p in domain.predicates)
        raise InputError(
            f"cannot remove {', '.join(repr(n) for n in unknown)}: not a predicate of domain '{domain.name}' "
            f"(its predicates: {known})",
            file=domain_file,
        )
    for file, problem in problems:
        for atom in (*problem.goal, *problem.goal_neg):
            if atom.predicate in names:
                raise InputError(
                    f"cannot remove '{atom.predicate}': it occurs in the goal of problem '{problem.name}' ({atom}); "
                    "unknown features never appear in goals (docs/spec.md §1)",
                    file=file,
                )


def project_domain(domain: Domain, names: frozenset[str]) -> Domain:
    """M~: the predicates removed from the declarations and from every list."""
    return domain.without_predicates(names)


def project_problem(problem: Problem, names: frozenset[str]) -> Problem:
    """The projected problem: the removed predicates dropped from the initial state."""
    return problem.without_predicates(names)
