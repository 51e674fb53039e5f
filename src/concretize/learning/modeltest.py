"""The model test of the paper (III.E): C1 validity, C2 well-justification, C3 optimality.

Each trace is grounded once in M~ (`TraceContext`); a candidate model's edits are
a small patch of extra bits on that grounding (`ModelPatch`). For every trace the
start-state completions mu are tried smallest first (docs/spec.md §3); the first failure
under each mu is returned with what the sample-based search needs to repair it:

* `skip`: the first step of the trace that is not applicable, and one missing atom (or,
  when none is missing, one true atom that a negative precondition edit forbids) (this is
  how C1 fails, and how C2 fails when a skipped step is not needed);
* `cheaper`: a plan cheaper than the trace that is strictly executable in the model,
  with the point where it leaves the trace (C2: the trace without an unneeded step;
  C3: a plan from the bounded optimal search or from the cache of cheaper plans).

C3 first replays the cheaper plans found for the trace so far (any plan cheaper
than the trace refutes optimality, so the verdict cannot change); when none of them
still works, the trace's `OptimalityTest` (optimality.py) answers: by a proof that
needs no search where it can, else by the planner's bounded search.

Imperfect teachers (docs/search.md): with a slack K (or a ratio r: K = floor(r x cost)) the
bound of C2's and C3's cheaper plans is the trace's cost minus K; with `unjustified` N a trace is also tested without
each set of up to N of its steps (a *variant*, one more context on the same ground task,
kept only if M~ runs it strictly to the goal), and it passes if some variant passes,
fewest excused steps first, like the completions (with `cuts`, the one variant of a trace
with a detour finding is the trace without the detour; with `as_reached`, the trace judged by the
M~ state it ends in, its goal that state; with `reorder` N, the trace with up to N exchanges of
two steps M~ cannot tell apart, its C3 the trace's own: the order changes neither cost, start
nor goal); with `drop_traces` N a model passes if it fails at most N traces, and a failing
model's outcome merges N + 1 failing traces (a
passing model containing it passes one of them, so their repairs together hold its edit).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterator
from dataclasses import dataclass, field, replace
from enum import Enum
from itertools import combinations

from concretize.learning.modelspace import CandidateModel, ModelSpace
from concretize.learning.optimality import OptimalityTest
from concretize.learning.settings import REORDER_SPAN, LearnSettings
from concretize.learning.stats import C3Stats
from concretize.planning.astar import SearchLimit, astar
from concretize.planning.backends import BuiltinPlanner, Instance, Planner, make_planner
from concretize.planning.execution import execute, plan_cost
from concretize.planning.grounding import GroundAction
from concretize.planning.outcome import UNLIMITED, Budget, PlanResult
from concretize.planning.search_problem import SearchProblem
from concretize.strips.model import Atom, Part
from concretize.strips.plans import Plan
from concretize.traces.teacher import Trace

StepRef = tuple[int, tuple[str, ...]]  # (operator index, arguments)
PatchEdit = tuple[str, int, int, tuple[int, ...]]  # (predicate name, operator, list, binding)
Exchanges = tuple[tuple[int, int], ...]  # a reordering: positions (0-based) exchanged, in turn
Answer = tuple[StepRef, ...] | None  # C3's: a cheaper plan, or None

MAX_CACHED_PLANS = 64


class FailureKind(Enum):
    """How a model fails a trace: what the sample-based search repairs."""

    SKIP = "skip"  # a step of the trace is not applicable
    CHEAPER = "cheaper"  # a plan cheaper than the trace is strictly executable


class Criterion(Enum):
    """The paper's three tests of a model on a trace (III.E)."""

    C1 = "validity"  # the trace reaches the goal under generous execution
    C2 = "well-justification"  # no positive-cost step can be left out
    C3 = "optimality"  # no cheaper plan


@dataclass(frozen=True)
class Failure:
    """Why a model fails one trace under one completion mu."""

    kind: FailureKind
    test: Criterion  # which test of the paper failed
    trace: int
    mu: int  # completion as a bitset over the trace task's facts
    step: int = -1  # skip: index of the first inapplicable step
    missing: int = -1  # skip: fact index of one missing new-predicate atom
    blocking: int = -1  # skip, none missing: fact index of a true new-predicate atom the step requires false
    plan: tuple[StepRef, ...] = ()  # cheaper: the plan
    divergence: int = -1  # cheaper: first index where the plan differs from the trace


@dataclass
class TraceOutcome:
    """A model's verdict on one trace: the minimal passing completions, or the failures."""

    passing: list[int] = field(default_factory=list)  # completions (bitsets) of the smallest passing size
    failures: list[Failure] = field(default_factory=list)

    excused: list[tuple[int, ...]] = field(default_factory=list)  # aligned with passing: the variant's steps left out
    reached: list[bool] = field(default_factory=list)  # aligned with passing: the variant judged by its end state
    reordered: list[Exchanges] = field(default_factory=list)  # aligned with passing: the variant's exchanges
    below: list[Failure] = field(default_factory=list)  # passed: the failures of the variants with fewer excused
    set_aside: bool = False  # a failing trace that --drop-traces sets aside in a passing model

    @property
    def level(self) -> int:
        """How many steps the passing variants excuse (or 1: they are judged by the state they reached; or how
        many exchanges they make)."""
        return len(self.excused[0]) + self.reached[0] + len(self.reordered[0]) if self.excused else 0

    @property
    def passed(self) -> bool:
        return bool(self.passing)


def merged(outcomes: list[TraceOutcome]) -> TraceOutcome:
    """One failing outcome holding the failures of several traces (their repairs together)."""
    return TraceOutcome(failures=[f for o in outcomes for f in o.failures])


class TraceContext:
    """One trace grounded once in M~, with caches shared by every model tested on it."""

    def __init__(
        self,
        index: int,
        trace: Trace,
        space: ModelSpace,
        check: Callable[[], None] | None = None,
        c3_stats: C3Stats | None = None,
        slack: int = 0,
        variant_of: TraceContext | None = None,
        excused: tuple[int, ...] = (),
        reached: bool = False,
        reordered: Exchanges = (),
    ) -> None:
        self.index = index
        self.trace = trace
        self.space = space
        self.excused = excused  # the steps of the trace this variant leaves out (0-based)
        self.reached = reached  # this variant's goal is the M~ state the trace ends in (--as-reached)
        self.reordered = reordered  # the exchanges of this variant's steps (--reorder)
        self.level = len(excused) + reached + len(reordered)
        self.group = index if variant_of is None else variant_of.group  # the trace, of the tester's traces
        # Whose C3 this context's is: a reordering's is its trace's (the same cost, start and goal).
        self.optimality: TraceContext = variant_of if reordered and variant_of is not None else self
        # A private copy: the new-predicate atoms of this search get their fact indices
        # here, and must not leak into the trace's task (another search may reuse it).
        # A variant shares its trace's copy, so that a completion means the same in both
        # (a reached variant too: the same facts, lists and index, another goal).
        self.task = trace.task.private_copy() if variant_of is None else variant_of.task
        if reached:
            self.task = replace(self.task, goal=trace.task.goal, problem=trace.problem)
        op_index = {op.name: i for i, op in enumerate(space.domain.operators)}
        self.op_index = op_index
        self.steps: list[StepRef] = [(op_index[op], args) for op, args in trace.plan.steps]
        self.cost = trace.cost
        self.bound = trace.cost - slack  # a cheaper plan refutes C2 or C3 if it costs less than this
        own = self.optimality
        self.base = SearchProblem.from_task(self.task) if own is self else own.base
        self.actions_by_op: dict[int, list[int]] = {}
        for i, a in enumerate(self.task.actions):
            self.actions_by_op.setdefault(op_index[a.operator], []).append(i)
        self.cheaper_plans: list[tuple[StepRef, ...]] = [] if own is self else own.cheaper_plans
        self._atom_bits: dict[tuple[str, tuple[str, ...]], int] = {}
        self._op_bits: dict[tuple[str, int, tuple[int, ...]], list[int]] = {}
        self._actions: dict[StepRef, GroundAction] = {}
        self.new_facts: dict[str, int] = {}  # predicate name -> mask of its atoms seen so far
        self.new_bits = 0  # every new-predicate atom seen so far
        self.check = check  # called during long searches; may raise to stop (a budget)
        self.c3_stats = c3_stats if c3_stats is not None else C3Stats()
        if own is self:
            self.c3 = OptimalityTest(self.base, self.bound, self.c3_stats, check, known=self.cost)
        else:  # a reordering asks its trace's question: the same cache, proofs and bounds
            self.c3 = own.c3

    def start(self, mu: int) -> int:
        """The trace's start state completed by the new-predicate atoms `mu`."""
        return self.task.init | mu

    def fact(self, index: int) -> Atom:
        """The atom of fact `index`."""
        return self.task.facts[index]

    def atoms_of(self, state: int) -> list[Atom]:
        """The atoms of a state (or of a completion mu)."""
        return self.task.atoms_of(state)

    def atoms_of_predicates(self, names: list[str]) -> int:
        """The mask of every atom of the new predicates `names` that some model has produced so far."""
        mask = 0
        for name in names:
            mask |= self.new_facts.get(name, 0)
        return mask

    def ground_args(self, binding: tuple[int, ...], args: tuple[str, ...]) -> tuple[str, ...]:
        consts = self.space.constants
        return tuple(args[t] if t >= 0 else consts[-1 - t] for t in binding)

    def atom_bit(self, name: str, args: tuple[str, ...]) -> int:
        key = (name, args)
        bit = self._atom_bits.get(key)
        if bit is None:
            bit = 1 << self.task.fact_id(Atom(name, args))
            self._atom_bits[key] = bit
            self.new_facts[name] = self.new_facts.get(name, 0) | bit
            self.new_bits |= bit
        return bit

    def known_bit(self, name: str, args: tuple[str, ...]) -> int:
        """The bit of a new-predicate atom, or 0 if no model has produced it (then it is false)."""
        return self._atom_bits.get((name, args), 0)

    def op_bits(self, name: str, op: int, binding: tuple[int, ...]) -> list[int]:
        """The atom bit of an edit for every ground action of `op`, aligned with actions_by_op."""
        key = (name, op, binding)
        bits = self._op_bits.get(key)
        if bits is None:
            acts = self.task.actions
            bits = [
                self.atom_bit(name, self.ground_args(binding, acts[i].args)) for i in self.actions_by_op.get(op, ())
            ]
            self._op_bits[key] = bits
        return bits

    def action(self, ref: StepRef) -> GroundAction:
        a = self._actions.get(ref)
        if a is None:
            a = self.task.action(self.space.domain.operators[ref[0]].name, ref[1])
            self._actions[ref] = a
        return a

    def remember_cheaper(self, plan: tuple[StepRef, ...]) -> None:
        self.c3.split.saw_plan(sum(self.action(ref).cost for ref in plan))
        if plan in self.cheaper_plans:
            self.cheaper_plans.remove(plan)
        self.cheaper_plans.insert(0, plan)
        del self.cheaper_plans[MAX_CACHED_PLANS:]


class ModelPatch:
    """A model's edits as ground masks on one trace context."""

    def __init__(self, ctx: TraceContext, edits: list[PatchEdit]) -> None:
        self.ctx = ctx
        self.edits = edits
        self.by_op: dict[int, list[tuple[str, int, tuple[int, ...]]]] = {}
        for name, op, part, binding in edits:
            self.by_op.setdefault(op, []).append((name, part, binding))
        self._masks: dict[StepRef, tuple[int, int, int, int, int]] = {}

    def masks(self, ref: StepRef) -> tuple[int, int, int, int, int]:
        """(pre, pre_neg, add, delete, cost) of a ground action under the model."""
        m = self._masks.get(ref)
        if m is None:
            ctx = self.ctx
            a = ctx.action(ref)
            pre, add, dele = a.pre, a.add, a.delete
            neg = a.pre_neg
            for name, part, binding in self.by_op.get(ref[0], ()):
                bit = ctx.atom_bit(name, ctx.ground_args(binding, ref[1]))
                if part == Part.PRE:
                    pre |= bit
                elif part == Part.ADD:
                    add |= bit
                elif part == Part.DEL:
                    dele |= bit
                else:
                    neg |= bit
            m = (pre, neg, add, dele, a.cost)
            self._masks[ref] = m
        return m

    def new_mask(self, ref: StepRef, part: int) -> int:
        """The new-predicate atoms the model adds to one list of a ground action."""
        ctx = self.ctx
        m = 0
        for name, p, binding in self.by_op.get(ref[0], ()):
            if p == part:
                m |= ctx.atom_bit(name, ctx.ground_args(binding, ref[1]))
        return m

    def search_problem(self, mu: int) -> SearchProblem:
        base = self.ctx.base
        pre, add, dele, neg = list(base.pre), list(base.add), list(base.delete), list(base.neg)
        for name, op, part, binding in self.edits:
            target = (pre, add, dele, neg)[part]
            for i, bit in zip(self.ctx.actions_by_op.get(op, ()), self.ctx.op_bits(name, op, binding), strict=True):
                target[i] |= bit
        return SearchProblem(
            len(self.ctx.task.facts), base.init | mu, base.goal, base.goal_neg, pre, neg, add, dele, base.cost
        )

    def precondition_atoms(self) -> int:
        """Every new-predicate atom some ground action of the trace task requires, true or false (only these
        change an outcome in a completion)."""
        m = 0
        for name, op, part, binding in self.edits:
            if part in (Part.PRE, Part.NEG):
                for bit in self.ctx.op_bits(name, op, binding):
                    m |= bit
        return m

    def run(self, plan, init: int) -> tuple[list[int], list[int]]:
        """GE run of a plan of step refs: the states and the indices of skipped steps."""
        state = init
        states = [state]
        skipped = []
        for k, ref in enumerate(plan):
            pre, neg, add, dele, _ = self.masks(ref)
            if state & pre == pre and not state & neg:
                state = (state & ~dele) | add
            else:
                skipped.append(k)
            states.append(state)
        return states, skipped


def _lowest_bit_index(mask: int) -> int:
    return (mask & -mask).bit_length() - 1


class ModelTester:
    """Runs the model test for many models over a fixed set of traces."""

    def __init__(
        self,
        space: ModelSpace,
        traces: list[Trace],
        init_facts: int = 0,
        planner: Planner | None = None,
        check: Callable[[], None] | None = None,
        budget: Budget = UNLIMITED,
        slack: int = 0,
        unjustified: int = 0,
        drop_traces: int = 0,
        excuses: int | None = None,
        least: list[int] | None = None,
        cuts: dict[int, tuple[int, ...]] | None = None,
        as_reached: bool = False,
        slack_ratio: float = 0.0,
        reorder: int = 0,
    ) -> None:
        self.space = space
        self.c3_stats = C3Stats()
        slack_for = LearnSettings(slack=slack, slack_ratio=slack_ratio).slack_for  # per trace: the tested one's cost
        self.contexts = [
            TraceContext(i, t, space, check, self.c3_stats, slack_for(t.cost)) for i, t in enumerate(traces)
        ]
        # Each trace's contexts: itself, then its variants. `least[t]`: the steps trace t excuses at the
        # least (1 where noise.py proves that no model within the bounds explains it whole); with a total
        # of `excuses`, no trace excuses more than its least plus what the others' least leave.
        least = least or [0] * len(traces)
        spare = None if excuses is None else excuses - sum(least)
        self.groups = [[i] if not least[i] else [] for i in range(len(traces))]
        for ctx in self.contexts[: len(traces)]:
            low = least[ctx.index]
            if cuts is None:
                high = unjustified if spare is None else min(unjustified, low + spare)
                choices = variants(ctx.trace, high)
            else:  # --cut-detours: the one variant of a trace with a detour is the trace without it
                high = None if spare is None else low + spare
                choices = [c for c in [cuts.get(ctx.index)] if c is not None and (high is None or len(c) <= high)]
            if reorder:
                most = reorder if spare is None else min(reorder, low + spare)
                for exchanges in reorderings(ctx.trace, most):
                    if len(exchanges) >= low:
                        self.groups[ctx.index].append(len(self.contexts))
                        self.contexts.append(TraceContext(len(self.contexts), reordered_trace(ctx.trace, exchanges),
                                                          space, check, self.c3_stats, slack_for(ctx.cost), ctx,
                                                          reordered=exchanges))  # fmt: skip
            if as_reached and (spare is None or low + spare >= 1):
                self.groups[ctx.index].append(len(self.contexts))
                self.contexts.append(TraceContext(len(self.contexts), reached_trace(ctx.trace), space, check,
                                                  self.c3_stats, slack_for(ctx.cost), ctx, reached=True))  # fmt: skip
            for excused in choices:
                if len(excused) < low:
                    continue
                variant = excused_trace(ctx.trace, excused)
                self.groups[ctx.index].append(len(self.contexts))
                self.contexts.append(
                    TraceContext(
                        len(self.contexts), variant, space, check, self.c3_stats, slack_for(variant.cost), ctx, excused
                    )
                )
        self.drop_traces = drop_traces
        self.excuses = excuses  # the steps all traces together may excuse (None: as many as the variants have)
        self.init_facts = init_facts
        self.check = check
        self.planner = planner or make_planner("builtin")
        self.budget = budget  # what a compiled engine may use (the builtin A* has `check`)
        if self.planner.name != "builtin":
            for ctx in self.contexts:  # the split bound's searches of M~ by the same planner
                ctx.c3.split.m_tilde_search = lambda x, ctx=ctx: self._m_tilde(ctx, x)
                ctx.c3.split.m_tilde_counts = self.planner.reads_ground_tasks
        self.c3_calls = 0
        self.c3_cache_hits = 0
        self.tests = 0

    @staticmethod
    def patch_edits(model: CandidateModel) -> list[PatchEdit]:
        edits = []
        for name, (_, pedits) in zip(model.names, model.key, strict=True):
            for op, part, binding in pedits:
                edits.append((name, op, part, binding))
        return edits

    def test(self, model: CandidateModel, trace_order: list[int] | None = None) -> list[TraceOutcome]:
        """The outcomes on the traces in `trace_order` (default: all) if the model passes them all,
        else the failing outcomes found (at least one).

        C1 and C2 (simulation) run on every trace before C3 (a search) runs on any: the
        verdict is the same, a model failing C1 or C2 somewhere costs no search, and every
        trace failing C1 or C2 is reported, so that SS can repair the one with the fewest
        repairs (docs/search.md, "Which failure SS repairs"). Only when all pass C1 and C2
        does C3 run, trace by trace, up to the first failing one.
        """
        self.tests += 1
        edits = self.patch_edits(model)
        order = trace_order if trace_order is not None else range(len(self.groups))
        groups = [[ModelPatch(self.contexts[c], edits) for c in self.groups[t]] for t in order]
        screened = [self._screen(model, g) for g in groups]
        invalid = [o for o in screened if o is not None]
        drop = self.drop_traces
        if len(invalid) > drop:
            return invalid if not drop else [merged(invalid[: drop + 1])]
        outcomes, failing = [], list(invalid)
        for group, screen in zip(groups, screened, strict=True):
            outcome = screen if screen is not None else self._test_group(model, group)
            if not outcome.passed:
                if screen is None:
                    failing.append(outcome)
                if len(failing) > drop:
                    return [outcome] if not drop else [merged(failing)]
                outcome.set_aside = True
            outcomes.append(outcome)
        if self.excuses is not None and sum(o.level for o in outcomes if o.passed) > self.excuses:
            # A passing model containing this one excuses fewer steps of some trace: it passes one of the
            # variants this one fails below its level there, so these failures together hold its edit.
            return [TraceOutcome(failures=[f for o in outcomes for f in o.below])]
        return outcomes

    @staticmethod
    def passes(outcomes: list[TraceOutcome], order) -> bool:
        """Whether the outcomes of `test` on the traces `order` are a pass (set-aside traces included)."""
        return bool(outcomes) and len(outcomes) == len(order) and all(o.passed or o.set_aside for o in outcomes)

    def _screen(self, model: CandidateModel, group: list[ModelPatch]) -> TraceOutcome | None:
        """The failing outcome of a trace that fails C1 or C2 under every variant and completion, or None."""
        outcome = TraceOutcome()
        for patch in group:
            for size in range(self._max_size(model) + 1):
                made = False
                for mu in self.completions(patch, size):
                    made = True
                    failure = self._validity(patch, mu)
                    if failure is None:
                        return None
                    outcome.failures.append(failure)
                if not made:  # no completion of this size: none larger (a huge --init-facts loops no further)
                    break
        return outcome

    def _max_size(self, model: CandidateModel) -> int:
        return self.init_facts if model.n_predicates else 0

    def completions(self, patch: ModelPatch, size: int) -> Iterator[int]:
        """Completions of `size` atoms, restricted to atoms some action requires (others change nothing);
        made one by one, the budget checked as they come (there may be millions)."""
        if size == 0:
            yield 0
            return
        relevant = patch.precondition_atoms()
        bits = []
        while relevant:
            low = relevant & -relevant
            bits.append(low)
            relevant ^= low
        for k, c in enumerate(combinations(bits, size)):
            if self.check is not None and not k % 256:
                self.check()
            yield sum(c)

    def test_trace(self, model: CandidateModel, edits: list[PatchEdit], ctx: TraceContext) -> TraceOutcome:
        """The model's outcome on one trace: C1, C2, C3 under each completion, smallest first."""
        return self._test_patch(model, ModelPatch(ctx, edits))

    def test_group(self, model: CandidateModel, edits: list[PatchEdit], trace: int) -> TraceOutcome:
        """The model's outcome on one of the tester's traces, its variants included."""
        return self._test_group(model, [ModelPatch(self.contexts[c], edits) for c in self.groups[trace]])

    def _test_patch(self, model: CandidateModel, patch: ModelPatch) -> TraceOutcome:
        return self._test_group(model, [patch])

    def _test_group(self, model: CandidateModel, group: list[ModelPatch]) -> TraceOutcome:
        """C1, C2, C3 under each variant and completion: fewest excused steps first, then smallest completions;
        the passing pairs of the first (excused, size) that has any."""
        outcome = TraceOutcome()
        answers: dict[tuple[int, int], Answer] = {}  # C3's, by (its context, mu)
        levels: dict[int, list[ModelPatch]] = {}
        for patch in group:
            levels.setdefault(patch.ctx.level, []).append(patch)
        for level in levels.values():
            # Sizes up to --init-facts, until one has no completion (then no larger one has). The completions'
            # atoms are found only when a size needs them: finding them allocates their bits, whose order
            # decides which missing atom a failure names (SS's order, Table 1's models searched).
            for size in range(self._max_size(model) + 1):
                made = False
                for patch in level:
                    for mu in self.completions(patch, size):
                        made = True
                        failure = self._validity(patch, mu) or self._optimality(model, patch, mu, answers)
                        if failure is None:
                            outcome.passing.append(mu)
                            outcome.excused.append(patch.ctx.excused)
                            outcome.reached.append(patch.ctx.reached)
                            outcome.reordered.append(patch.ctx.reordered)
                        else:
                            outcome.failures.append(failure)
                if outcome.passing:
                    outcome.below, outcome.failures = outcome.failures, []
                    return outcome
                if not made:
                    break
        return outcome

    def _validity(self, patch: ModelPatch, mu: int) -> Failure | None:
        """The first failure of C1 (validity) or C2 (well-justification) under completion `mu`, or None."""
        ctx = patch.ctx
        init = ctx.start(mu)
        states, skipped = patch.run(ctx.steps, init)
        task = ctx.task
        final = states[-1]
        goal_ok = final & task.goal == task.goal and not final & task.goal_neg
        if skipped:
            i = skipped[0]
            pre, neg = patch.masks(ctx.steps[i])[:2]
            missing = pre & ~states[i]
            blocking = 0 if missing else neg & states[i] & ctx.new_bits
            return Failure(
                FailureKind.SKIP,
                Criterion.C1 if not goal_ok else Criterion.C2,
                ctx.index,
                mu,
                step=i,
                missing=_lowest_bit_index(missing) if missing else -1,
                blocking=_lowest_bit_index(blocking) if blocking else -1,
            )
        if not goal_ok:  # cannot happen when M~ runs the trace strictly; kept as a plain failure
            return Failure(FailureKind.SKIP, Criterion.C1, ctx.index, mu, step=len(ctx.steps), missing=-1)
        for unjust in self._unjustified(patch, ctx, states):
            # The trace without the step, minus what GE skips in it: a strictly
            # executable plan that is cheaper than the trace (than the bound, with a slack).
            reduced = ctx.steps[:unjust] + ctx.steps[unjust + 1 :]
            _, skip = patch.run(reduced, init)
            skipped_set = set(skip)
            plan = tuple(ref for k, ref in enumerate(reduced) if k not in skipped_set)
            if ctx.bound < ctx.cost and sum(patch.masks(ref)[4] for ref in plan) >= ctx.bound:
                continue
            ctx.remember_cheaper(plan)
            return Failure(
                FailureKind.CHEAPER, Criterion.C2, ctx.index, mu, plan=plan, divergence=_divergence(plan, ctx.steps)
            )
        return None

    def _optimality(
        self, model: CandidateModel, patch: ModelPatch, mu: int, answers: dict[tuple[int, int], Answer]
    ) -> Failure | None:
        """The failure of C3 (a cheaper plan exists) under completion `mu`, or None; `answers` holds the plans
        found for this model so far, by (context, mu): a reordering asks its trace's context, once."""
        ctx = patch.ctx
        own = ctx.optimality
        key = (own.index, mu)
        if key not in answers:
            asked = patch if own is ctx else ModelPatch(own, patch.edits)
            answers[key] = self._cheaper_plan(model, asked, own, mu)
        plan = answers[key]
        if plan is None:
            return None
        return Failure(
            FailureKind.CHEAPER, Criterion.C3, ctx.index, mu, plan=plan, divergence=_divergence(plan, ctx.steps)
        )

    def _unjustified(self, patch: ModelPatch, ctx: TraceContext, states: list[int]):
        """C2: the positive-cost steps whose removal still reaches the goal, last first (the later the step,
        the fewer repairs its cheaper plan has: they lie on the steps after it, docs/search.md)."""
        goal, goal_neg = ctx.task.goal, ctx.task.goal_neg
        masks = [patch.masks(ref) for ref in ctx.steps]
        for i in range(len(masks) - 1, -1, -1):
            if masks[i][4] <= 0:
                continue
            state = states[i]
            for pre, neg, add, dele, _ in masks[i + 1 :]:
                if state & pre == pre and not state & neg:
                    state = (state & ~dele) | add
            if state & goal == goal and not state & goal_neg:
                yield i

    def _cheaper_plan(
        self, model: CandidateModel, patch: ModelPatch, ctx: TraceContext, mu: int
    ) -> tuple[StepRef, ...] | None:
        """C3: a plan cheaper than the trace, strictly executable in the model, or None."""
        if ctx.bound <= 0:
            return None  # no plan costs less than nothing
        init = ctx.start(mu)
        goal, goal_neg = ctx.task.goal, ctx.task.goal_neg
        for k, plan in enumerate(ctx.cheaper_plans):
            states, skipped = patch.run(plan, init)
            final = states[-1]
            if final & goal == goal and not final & goal_neg:
                skipped_set = set(skipped)
                applied = tuple(ref for j, ref in enumerate(plan) if j not in skipped_set)
                if sum(patch.masks(r)[4] for r in applied) < ctx.bound:
                    self.c3_cache_hits += 1
                    if k:
                        ctx.remember_cheaper(plan)
                    return applied
        self.c3_calls += 1
        search = patch.search_problem(mu)
        instance = Instance(lambda: model.domain, lambda: _problem_with(ctx, mu), ctx.task, search)
        plan = ctx.c3.cheaper_plan(
            search, ctx.new_bits, lambda p: self._search(ctx, instance), counts=self.planner.reads_ground_tasks
        )
        if plan is None:
            return None
        ctx.remember_cheaper(plan)
        return plan

    def _search(self, ctx: TraceContext, instance: Instance) -> tuple[StepRef, ...] | None:
        """C3's bounded search: the builtin A* with the model's own LM-cut, for at most the expansions and
        CPU seconds the planner allows (auto: a few, AUTO_SECONDS; less once this trace's question was handed
        over in an earlier model), then the planner's refuter (auto: SymK racing two Fast Downward searches,
        for any plan cheaper than the trace); any other planner answers by its `solve` (on the patched ground
        task if it reads ground tasks, else on PDDL); a stopped engine raises `PlannerLimit`."""
        stats = self.c3_stats
        planner = self.planner
        if isinstance(planner, BuiltinPlanner):  # its A* here, with its share and its refuter (auto)
            heuristic = planner.bounded_heuristic
            key = ("c3", ctx.group, ctx.excused, ctx.reached, ctx.bound)  # the same question in every model
            try:
                search = instance.search
                limit, seconds = planner.expansions_for(search, key), planner.seconds_for(search, key)
                result = astar(search, ctx.bound, heuristic, limit, ctx.c3.progress, seconds)
            except SearchLimit as exc:
                planner.handed(key, True)
                stats.expanded += exc.expanded
                stats.handed_over += 1
                found = self._engine_search(planner, instance, ctx.bound, exc.expanded, key)
                return None if found is None else tuple((ctx.op_index[op], args) for op, args in found.steps)
            planner.handed(key, False)
            stats.expanded += result.expanded
            stats.max_expanded = max(stats.max_expanded, result.expanded)
            if result.initial_h is None:
                stats.root_pruned += 1
            if result.plan is None:
                return None
            acts = ctx.task.actions
            return tuple((ctx.op_index[acts[i].operator], acts[i].args) for i in result.plan)
        found = self._engine_search(planner, instance, ctx.bound)
        return None if found is None else tuple((ctx.op_index[op], args) for op, args in found.steps)

    def _engine_search(
        self, engine: Planner, instance: Instance, bound: int, before: int = 0, key: Hashable = None
    ) -> PlanResult | None:
        """A bounded search by a planner that reads PDDL, within the learner's budget, its expansions counted;
        with `key` (a hand-over of question `key`) `engine` is the portfolio, which hands it to its refuter."""
        outcome = engine.solve(instance, bound, self.budget) if key is None else engine.hand_over(
            instance, bound, self.budget, key
        )
        stats = self.c3_stats
        stats.engine_seconds += outcome.seconds
        stats.expanded += outcome.expanded
        stats.max_expanded = max(stats.max_expanded, before + outcome.expanded)
        return outcome.answer()

    def _m_tilde(self, ctx: TraceContext, x: int) -> tuple[int | None, int]:
        """The split bound's search of M~ for a plan cheaper than `x`, by C3's planner: (its cost or None,
        states expanded)."""
        planner = self.planner
        instance = Instance(self.space.domain, ctx.trace.problem, ctx.task, ctx.base)
        before, outcome = 0, None
        if isinstance(planner, BuiltinPlanner):
            key = ("m~", ctx.group, ctx.excused, ctx.reached, x)
            try:
                limit, seconds = planner.expansions_for(ctx.base, key), planner.seconds_for(ctx.base, key)
                result = astar(ctx.base, x, "lmcut", limit, ctx.c3.progress, seconds)
                planner.handed(key, False)
                return result.cost, result.expanded
            except SearchLimit as exc:
                planner.handed(key, True)
                before = exc.expanded
                self.c3_stats.handed_over += 1
                # any plan cheaper than x narrows M~'s interval as well as an optimal one: the refuter
                outcome = planner.hand_over(instance, x, self.budget, key)
        if outcome is None:
            outcome = planner.solve(instance, x, self.budget)
        self.c3_stats.engine_seconds += outcome.seconds
        found = outcome.answer()
        return (None if found is None else found.cost), before + outcome.expanded


def variants(trace: Trace, n: int) -> list[tuple[int, ...]]:
    """The sets of 1..n positive-cost steps whose removal leaves a plan that M~ runs strictly to the goal
    (every model runs a trace's M~ facts as M~ does when C1 holds, so no other variant can pass), fewest first."""
    steps = trace.ground_plan
    positive = [i for i, a in enumerate(steps) if a.cost > 0]
    out = []
    for k in range(1, n + 1):
        for excused in combinations(positive, k):
            rest = [a for i, a in enumerate(steps) if i not in excused]
            if execute(trace.task, rest).strictly_valid:
                out.append(excused)
    return out


def reorderings(trace: Trace, n: int) -> list[Exchanges]:
    """The orders of the trace's steps M~ cannot tell from it, reached by 1..n exchanges of two different steps
    at most REORDER_SPAN apart, each leaving every step applicable in M~ and the same end state (so the orders
    between are ones M~ cannot tell either); each order once, by its fewest exchanges, fewest first."""
    steps = trace.ground_plan
    final = execute(trace.task, steps).final
    seen = {tuple(range(len(steps)))}
    level: list[tuple[tuple[int, ...], Exchanges]] = [(tuple(range(len(steps))), ())]
    out: list[Exchanges] = []
    for _ in range(n):
        following = []
        for order, exchanges in level:
            for k in range(len(order) - 1):
                for j in range(k + 1, min(k + REORDER_SPAN, len(order) - 1) + 1):
                    if trace.plan.steps[order[k]] == trace.plan.steps[order[j]]:
                        continue
                    new = (*order[:k], order[j], *order[k + 1 : j], order[k], *order[j + 1 :])
                    if new in seen:
                        continue
                    seen.add(new)
                    run = execute(trace.task, [steps[i] for i in new])
                    if run.strictly_valid and run.final == final:
                        following.append((new, (*exchanges, (k, j))))
        out += [exchanges for _, exchanges in following]
        level = following
    return out


def reordered_trace(trace: Trace, exchanges: Exchanges) -> Trace:
    """The trace with the steps at positions k and j exchanged, for each (k, j) of `exchanges` in turn."""
    order = list(range(len(trace.plan.steps)))
    for k, j in exchanges:
        order[k], order[j] = order[j], order[k]
    plan = Plan(tuple(trace.plan.steps[i] for i in order), tuple(trace.plan.line_of(i) or 0 for i in order),
                trace.plan.file)  # fmt: skip
    return replace(trace, plan=plan)


def excused_trace(trace: Trace, excused: tuple[int, ...]) -> Trace:
    """The trace without the steps `excused`."""
    keep = [i for i in range(len(trace.plan.steps)) if i not in excused]
    plan = Plan(tuple(trace.plan.steps[i] for i in keep), tuple(trace.plan.line_of(i) or 0 for i in keep),
                trace.plan.file)  # fmt: skip
    steps = [a for i, a in enumerate(trace.ground_plan) if i not in excused]
    return replace(trace, plan=plan, cost=plan_cost(steps))


def reached_trace(trace: Trace) -> Trace:
    """The trace as a demonstration of the M~ state it ends in: its goal is that state's facts (and its own goal).
    A plan optimal in M* for any goal that holds at its end is optimal for this one (docs/search.md)."""
    final = execute(trace.task, trace.ground_plan).final
    task = trace.task
    goal = tuple(dict.fromkeys([*trace.problem.goal, *task.atoms_of(final)]))
    problem = replace(trace.problem, goal=goal)
    return replace(trace, problem=problem, task=replace(task, goal=task.goal | final, problem=problem))


def _problem_with(ctx: TraceContext, mu: int):
    atoms = frozenset(ctx.task.atoms_of(mu))
    problem = ctx.trace.problem
    return problem.with_init(problem.init | atoms)


def _divergence(plan: tuple[StepRef, ...], trace: list[StepRef]) -> int:
    for k, (a, b) in enumerate(zip(plan, trace, strict=False)):
        if a != b:
            return k
    return min(len(plan), len(trace))
