"""The Python API, mirroring the command line."""

from __future__ import annotations

from pathlib import Path

from concretize.candidates import CandidateSet, from_result, write_candidates
from concretize.learning import LearnResult, LearnSettings, Progress
from concretize.learning import learn as _learn
from concretize.model import Domain
from concretize.pddl_io import parse_domain
from concretize.traces import Trace, load_trace_dir


def learn(
    domain: Domain | str | Path | None,
    traces: list[Trace] | str | Path,
    method: str = "ss",
    *,
    max_arity: int = 2,
    max_predicates: int = 2,
    max_changes: int = 6,
    init_facts: int = 0,
    time_limit: float | None = None,
    max_models: int | None = None,
    planner: str = "builtin",
    recheck: bool = False,
    out: str | Path | None = None,
    progress: Progress | None = None,
) -> LearnResult:
    """Search the candidate models of an incomplete domain that explain the traces.

    `domain` is M~ (a `Domain` or a PDDL path; None takes the trace directory's
    domain.pddl); `traces` is a trace directory or a list of `Trace`. With `out`,
    the weighted candidate set is written there as by `concretize learn --out`.
    """
    if domain is not None and not isinstance(domain, Domain):
        domain = parse_domain(domain)
    if not isinstance(traces, list):
        domain, traces = load_trace_dir(traces, domain)
    if domain is None:
        raise TypeError("learn() needs a domain when traces are given as a list")
    settings = LearnSettings(
        method=method,
        max_arity=max_arity,
        max_predicates=max_predicates,
        max_changes=max_changes,
        init_facts=init_facts,
        time_limit=time_limit,
        max_models=max_models,
        planner=planner,
        recheck=recheck,
    )
    result = _learn(domain, traces, settings, progress)
    if out is not None:
        write_candidates(out, candidate_set(result, traces))
    return result


def candidate_set(result: LearnResult, traces: list[Trace]) -> CandidateSet:
    """The candidate set of a learning result, as `concretize plan` reads it."""
    return from_result(result, [t.name for t in traces])
