"""The records of a results file: one schema per kind of record, which the runner writes and the reader checks.

A pair's record (`PAIR_RECORD`, written by `runner.run_pair`, or as an error by `runner.lost_record`) and a
teaching curve's (`TEACHING_RECORD`, method `teach`, written by `teaching.teaching_curve`) are lists of
`Field`s: each field's name, the kind of value it holds (`Spec`), the statuses whose records must hold it,
and what it means. The reader's tables (`REQUIRED`, `TEACHING_REQUIRED`, `OPTIONAL`) are made from them,
and `unknown_fields` names what a writer put in a record that its schema does not declare (tests run it on
every kind of record the runner writes). A field of kind `ANY` is written for the reader of the file (times,
the host, phases) and checked for nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from concretize.evaluation.domains import NAMES

STATUSES = ("ok", "timeout", "error")


class Spec:
    """What one field of a record must hold: `problem(value)` says why it does not, or None."""

    def __init__(self, check, what: str) -> None:
        self.check, self.what = check, what

    def problem(self, value) -> str | None:
        return None if self.check(value) else self.what


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return (_is_int(v) and abs(v) < 2**1000) or (isinstance(v, float) and math.isfinite(v))


ANY = Spec(lambda v: True, "anything")
STR = Spec(lambda v: isinstance(v, str), "a string")
BOOL = Spec(lambda v: isinstance(v, bool), "true or false")
COUNT = Spec(lambda v: _is_int(v) and v >= 0, "a whole number at least 0")
NUMBER = Spec(_is_number, "a finite number")
SECONDS = Spec(lambda v: _is_number(v) and v >= 0, "a finite number at least 0")
OBJECT = Spec(lambda v: isinstance(v, dict), "a JSON object")


def maybe(spec: Spec) -> Spec:
    return Spec(lambda v: v is None or spec.check(v), f"{spec.what} or null")


def list_of(spec: Spec, non_empty: bool = False) -> Spec:
    what = f"a {'non-empty ' if non_empty else ''}list of {spec.what.removeprefix('a ')}s"
    return Spec(lambda v: isinstance(v, list) and (v or not non_empty) and all(spec.check(x) for x in v), what)


def json_object(required: dict[str, Spec], optional: dict[str, Spec] | None = None) -> Spec:
    """A JSON object holding `required` (and maybe `optional`) fields of these kinds."""
    optional = optional or {}

    def check(v) -> bool:
        return (
            isinstance(v, dict)
            and all(k in v and spec.check(v[k]) for k, spec in required.items())
            and all(spec.check(v[k]) for k, spec in optional.items() if k in v)
        )

    listed = ", ".join(required) or "only fields of known kinds"
    return Spec(check, f"a JSON object with {listed}")


# The domains a record may name (the registry's; the report names and orders them).
KNOWN_DOMAINS = NAMES
DOMAIN = Spec(lambda v: v in KNOWN_DOMAINS, f"one of {', '.join(KNOWN_DOMAINS)}")
PER_TEST = json_object(
    {},
    {
        "test": STR,
        **dict.fromkeys(("default_success", "robust_success", "robust_strict", "safe_success"), BOOL),
        **dict.fromkeys(("plan_complete", "safe_plan_complete"), BOOL),  # False: the plan time limit stopped it
        **dict.fromkeys(("robust_cost", "optimal_cost", "safe_cost"), maybe(NUMBER)),
        "probability": maybe(NUMBER),
        "safe_probability": maybe(NUMBER),
    },
)
PICK = json_object(
    {"problem": STR, "score": NUMBER, "verdict": STR, "candidates_before": COUNT, "candidates_after": maybe(COUNT)},
    {
        "predicted_for_m_star": maybe(Spec(lambda v: isinstance(v, list) and len(v) == 2 and all(
            COUNT.check(x) for x in v), "two whole numbers")),
        "m_star_candidate": BOOL,
        "pool_splitting": COUNT,
        "pool": COUNT,
    },
)
REMOVED = list_of(Spec(lambda v: isinstance(v, str) and v != "", "a predicate name"), non_empty=True)
STOPPED = json_object({"traces": COUNT, "candidates": COUNT, "m_star_candidate": BOOL})


@dataclass(frozen=True)
class Field:
    """One field of a kind of record: its kind, the statuses whose records must hold it, its meaning."""

    name: str
    spec: Spec
    required: tuple[str, ...] = ()
    doc: str = ""


DONE = ("ok", "timeout")
# The keys that name a record's pair and say how it ended: every record holds them (results.record_problem).
KEYS = (
    Field("config", STR, STATUSES, "the configuration's name"),
    Field("method", STR, STATUSES, "a registered search (bf, ss, os, ...), os-paper or teach"),
    Field("status", STR, STATUSES, "ok, timeout (a budget stopped learning) or error"),
)
RUN = (  # what every record says about the run, beside its figures
    Field("error", STR, ("error",), "why the pair failed (it runs again on the next run)"),
    Field("version", STR, doc="the software that ran: concretize's version and commit"),
    Field("suite", STR, doc="the suite it ran in"),
    Field("conditions", OBJECT, doc="what the suite ran it under (Suite.conditions)"),
    Field("python", ANY, doc="the Python version"),
    Field("seconds", ANY, doc="the pair's wall time"),
)
ROW = (  # the configuration, as Table 1 groups it
    Field("domain", DOMAIN, DONE, "the benchmark domain"),
    Field("n_removed", COUNT, DONE, "how many predicates are removed (Table 1's groups)"),
    Field("removed", REMOVED, DONE, "the removed predicates"),
    Field("traces", COUNT, DONE, "the teacher traces learned from"),
)
PAIR_RECORD: tuple[Field, ...] = (
    *KEYS,
    *RUN,
    *ROW,
    Field("trace_costs", ANY, doc="the cost of each teacher trace"),
    Field("stop_reason", ANY, doc="what stopped learning, if anything did"),
    Field("models_searched", COUNT, DONE, "models tested"),
    Field("models_generated", ANY, doc="models generated"),
    Field("c3_calls", ANY, doc="optimality tests run"),
    Field("candidates", COUNT, DONE, "candidate models found"),
    Field("learn_seconds", SECONDS, DONE, "learning's time"),
    Field("true_model_found", BOOL, DONE, "M* is a candidate"),
    Field("sub_model_found", BOOL, doc="a sub-model of M* (some of its edits, no others) is a candidate"),
    Field("peak_memory_mib", ANY, doc="learning's peak resident memory"),
    Field("phases", ANY, doc="learning's time per phase"),
    Field("fail_earlier_trace", ANY, doc="OS: candidates that fail an earlier trace"),
    Field("os_restarts", maybe(COUNT), doc="OS: restarts from M~ after a dead end"),
    Field("model_space", maybe(COUNT), doc="BF: the canonical models within the bounds"),
    Field("settings", OBJECT, doc="the learning settings (LearnSettings.to_json)"),
    Field("host", ANY, doc="the machine"),
    Field("candidates_by_traces", list_of(maybe(COUNT)), doc="Fig. 2: candidates with the first k traces"),
    Field("tests", COUNT, doc="held-out test problems planned for"),
    Field("default_success", COUNT, doc="default plans that reach the goal in M*"),
    Field("per_test", list_of(PER_TEST), doc="per test problem: the plans and how they fared in M*"),
    Field("plan_success", COUNT, doc="the paper's robust plans (caution 0) that reach the goal in M*"),
    Field("avg_cost_increase", maybe(NUMBER), doc="their mean cost above the optimum of M*"),
    Field("partial_plans", ANY, doc="robust plans a budget stopped"),
    Field("safe_success", COUNT, doc="safe robust plans (the default caution) that reach the goal in M*"),
    Field("safe_avg_cost_increase", maybe(NUMBER), doc="their mean cost above the optimum of M*"),
    Field("safe_partial_plans", maybe(COUNT), doc="safe robust plans a budget stopped (the best plan found by then)"),
    Field("certain_failures", COUNT, doc="robust plans reported at probability 1 that fail in M*"),
    Field("unnamed_certain_failures", COUNT, doc="... of those, naming no bet"),
    Field("safe_certain_failures", COUNT, doc="the same for the safe plans"),
    Field("safe_unnamed_certain_failures", COUNT, doc="... naming no bet"),
)
TEACHING_RECORD: tuple[Field, ...] = (
    *KEYS,
    *RUN,
    *ROW,
    Field("pool", ANY, doc="the generated problems the suggestions are ranked among"),
    Field("suite_time_limit", ANY, doc="the time limit of the whole curve"),
    Field("planner", ANY, doc="the planner of teacher plans and C3"),
    Field("reason", STR, doc="timeout: where the time limit ran out"),
    Field("curve_own", list_of(maybe(COUNT), non_empty=True), ("ok",), "candidates with the first k own traces"),
    Field("curve_suggested", list_of(maybe(COUNT), non_empty=True), ("ok",), "... with the first k suggested ones"),
    Field("final_candidates", COUNT, ("ok",), "candidates with every own trace"),
    Field("traces_to_final_own", COUNT, ("ok",), "own traces until those candidates"),
    Field("traces_to_final_suggested", maybe(COUNT), ("ok",), "suggested traces until then (null: never)"),
    Field("picks", list_of(PICK), ("ok",), "each suggestion: the problem, its score and what it did"),
    Field("stopped", STOPPED, doc="why suggesting stopped early (one candidate left, or nothing useful)"),
    Field("suggest_seconds", ANY, doc="the time spent ranking"),
)


def required(schema: tuple[Field, ...], status: str) -> dict[str, Spec]:
    """The fields a record of `status` must hold (beside the keys), with their kinds."""
    return {f.name: f.spec for f in schema if status in f.required and f not in KEYS}


# The reader's tables: per status, the fields a record must hold; the others, of these kinds when present
# (in either kind of record).
REQUIRED = {status: required(PAIR_RECORD, status) for status in STATUSES}
TEACHING_REQUIRED = {status: required(TEACHING_RECORD, status) for status in STATUSES}
OPTIONAL = {f.name: f.spec for f in (*PAIR_RECORD, *TEACHING_RECORD) if f not in KEYS and f.spec is not ANY}


def unknown_fields(record: dict, teaching: bool = False) -> list[str]:
    """The fields of `record` that its schema does not declare (a writer and its schema out of step)."""
    names = {f.name for f in (TEACHING_RECORD if teaching else PAIR_RECORD)}
    return sorted(set(record) - names)
