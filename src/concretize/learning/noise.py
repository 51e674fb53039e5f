"""What a person's demonstration gets wrong, found in M~ alone before any search (docs/search.md,
"Imperfect teachers").

People repeat a step, take a detour, go on after the goal is reached. For each trace:

* *repeated*: a positive-cost step equal to the one before it. STRIPS effects are
  idempotent, so in every model the second one changes nothing (or is skipped): C2
  fails whatever is added;
* *after-goal*: the goal already holds after a prefix, and the rest costs something.
  Every model that applies the trace's steps (C1) runs its M~ facts as M~ does, so the
  prefix is a cheaper plan in every model: C3 fails whatever is added;
* *detour*: at least two steps, each changing M~'s state, that bring it back to a state
  the trace was in. The trace without them is cheaper and reaches the goal in M~; a model
  rules it out only by a new fact that one of them adds and a later step requires (an add
  and a precondition edit), so no model with fewer than 2 edits explains it. A step that
  changes nothing in M~ on its own is not reported: that is how missing knowledge looks.

A finding is *proven* when no model within the bounds and the relaxation explains the
trace (a slack of at least the cost saved, or any excused step, lifts the proof; `--cut-detours`
lifts a detour's, `--as-reached` an after-goal one, `--reorder` every one on a trace with a reordering); when
more traces have proven findings than `--drop-traces` sets aside, `learn` stops before
searching (exit code 5).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from concretize.learning.modeltest import reorderings
from concretize.learning.settings import LearnSettings
from concretize.planning.execution import execute
from concretize.strips.plans import format_step
from concretize.traces.teacher import Trace


@dataclass(frozen=True)
class Finding:
    """Something in one trace that a person's demonstration gets wrong, found in M~ alone."""

    trace: str
    kind: str  # "repeated" | "after-goal" | "detour"
    steps: tuple[int, ...]  # the steps concerned, numbered from 1
    proven: bool  # no model within the bounds and the relaxation explains the trace
    why: str

    def line(self, explained: bool = False, searching: bool = False) -> str:
        """The finding in words; `explained`: every candidate learned passes its trace as it stands;
        `searching`: said before the search, which tells whether a model explains it."""
        steps = f"step {self.steps[0]}" if len(self.steps) == 1 else f"steps {self.steps[0]}-{self.steps[-1]}"
        if self.proven:
            verdict = "no model explains it"
        elif searching:
            verdict = "the search tells whether a model explains it"
        elif explained:
            verdict = "the candidates explain it as it stands (likely what M~ lacks, not a mistake)"
        else:
            verdict = "a model must work to explain it"
        return f"trace '{self.trace}', {steps} ({self.kind}): {self.why}; {verdict}"

    def to_json(self) -> dict:
        return {"trace": self.trace, "kind": self.kind, "steps": list(self.steps), "proven": self.proven,
                "why": self.why}  # fmt: skip

    @classmethod
    def from_json(cls, data: dict) -> Finding:
        return cls(data["trace"], data["kind"], tuple(data["steps"]), data["proven"], data["why"])


DETOUR_EDITS = 2  # what a model needs to explain a detour: an add on a detour step, a precondition after it


def find_noise(traces: list[Trace], settings: LearnSettings) -> list[Finding]:
    """The findings of every trace, in M~ alone (no search)."""
    return [f for t in traces for f in _trace_noise(t, settings)]


def unexplained(findings: list[Finding], settings: LearnSettings) -> list[str]:
    """The traces no model within the bounds explains, if more than --drop-traces of them (else [])."""
    names = sorted({f.trace for f in findings if f.proven})
    return names if len(names) > settings.drop_traces else []


def detour_cuts(findings: list[Finding]) -> dict[str, tuple[int, ...]]:
    """Trace -> the steps (numbered from 0) of its detour finding: what `--cut-detours` may cut."""
    return {f.trace: tuple(k - 1 for k in f.steps) for f in findings if f.kind == "detour"}


def _trace_noise(trace: Trace, settings: LearnSettings) -> list[Finding]:
    """A trace's findings. Every model runs the trace's M~ facts as M~ does when it applies every step
    (C1), so what holds of M~'s run below holds of every model's (docs/search.md)."""
    steps = trace.ground_plan
    states = execute(trace.task, steps).states
    names = [format_step(s) for s in trace.plan.steps]
    slack, excuse = settings.slack_for(trace.cost), settings.unjustified
    out = []
    for i in range(1, len(steps)):
        a = steps[i]
        if a.cost > 0 and trace.plan.steps[i] == trace.plan.steps[i - 1]:
            # STRIPS effects are idempotent: applied again at once, a step changes nothing in any model.
            why = f"{names[i]} repeats step {i} with nothing in between: it is never needed (C2)"
            out.append(Finding(trace.name, "repeated", (i + 1,), a.cost > slack and not excuse, why))
    for k in range(len(steps)):
        if trace.task.is_goal(states[k]):
            rest = [j for j in range(k, len(steps)) if steps[j].cost > 0]
            cost = sum(steps[j].cost for j in rest)
            if rest:
                why = f"the goal holds after step {k} already (the first {k} steps are a plan {cost} cheaper, C3)"
                proven = cost > slack and not excuse and not settings.as_reached
                out.append(Finding(trace.name, "after-goal", tuple(j + 1 for j in rest), proven, why))
            break
    detours = _detours(trace, steps, states, names, settings)
    if detours and settings.cut_detours:  # the trace may be tested cut: what is proven of it whole may not hold
        out = [replace(f, proven=False) for f in out]
    if settings.reorder and any(f.proven for f in out + detours) and reorderings(trace, 1):
        # tested in another order, it is another sequence of steps: what is proven of this one may not hold
        return [replace(f, proven=False) for f in out + detours]
    return out + detours


def _detours(trace: Trace, steps, states, names, settings: LearnSettings) -> list[Finding]:
    """The first return to an earlier M~ state through at least two steps that each change it (a step that
    changes nothing in M~ is the usual sign of what M~ lacks, not a detour), before the goal holds."""
    changing = [k for k in range(len(steps)) if states[k + 1] != states[k]]
    seen: dict[int, int] = {states[0]: 0}  # M~ state -> its last position among the changing steps' states
    for n, k in enumerate(changing, start=1):
        state = states[k + 1]
        if state in seen and n - seen[state] >= 2:
            loop = changing[seen[state] : n]
            first, last = loop[0], loop[-1]
            if trace.task.is_goal(state):
                return []  # a prefix reaches the goal: reported as after-goal
            span = range(first, last + 1)
            cost = sum(steps[j].cost for j in span)
            if cost > 0:
                proven = (
                    settings.max_changes < DETOUR_EDITS
                    and cost > settings.slack_for(trace.cost)
                    and not settings.unjustified
                    and not settings.cut_detours
                )
                back = f"the M~ state after step {first}" if first else "the start state"
                why = (
                    f"{names[first]} .. {names[last]} return to {back} (they cost {cost}); explaining them takes "
                    f"a new fact they make true and a later step needs ({DETOUR_EDITS}+ edits)"
                )
                return [Finding(trace.name, "detour", tuple(j + 1 for j in span), proven, why)]
        seen[state] = n
    return []
