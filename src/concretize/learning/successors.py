"""Successor models for SS: only the repairs of a failure.

A successor adds one edit, either to a new predicate or to an existing one; an
existing predicate may first be widened by duplicating columns (the inverse of
SPEC 3(d)), since a wider predicate restricted to fewer edits can be the narrower
canonical one. Single-edit successors keep the search uniform-cost by edit count.

Sample-based repairs (paper III.F, with the refinements of docs/search.md). For a
failing model M and any passing model M* that contains it, the repair set holds at
least one edit of M* minus M, which is what makes SS complete (Theorem 4):

* skip at step i with missing atom q: q must hold in M* before step i, and only an
  add edit on a step between the last step that deletes q and step i can make it
  so; the add edit must produce exactly q;
* cheaper plan pi (strict in M), leaving the trace at index d: pi must fail in M*,
  at some first step k >= d that M* cannot apply, because of a precondition that is
  false there. Either it is a new precondition of pi_k false in M's run (a pre edit
  on pi_k's operator whose atom is false before pi_k), or an atom that holds in M's
  run and that M* deletes at an earlier step (a delete edit on pi_j's operator, j < k,
  of an atom true after pi_j in M's run and not re-added by pi_j).
"""

from __future__ import annotations

from itertools import combinations, product

from concretize.learning.modelspace import (
    CandidateModel,
    EditKey,
    ModelKey,
    ModelSpace,
    canonical_model,
    canonical_predicate,
    expansions,
)
from concretize.learning.modeltest import Failure, FailureKind, ModelPatch, ModelTester, TraceContext, TraceOutcome
from concretize.strips.model import Part

FEW = 8  # a repair set this small is not narrowed further: the model test judges its members

Successor = tuple[int | None, tuple[int, ...], EditKey]  # (predicate or None for a new one, widening, edit)


def with_edit(key: ModelKey, pred: int | None, widen: tuple[int, ...], edit: EditKey) -> ModelKey | None:
    """`key` plus one edit: on a new predicate (`pred` None) or on predicate `pred` widened by `widen`."""
    if pred is None:
        return canonical_model((*key, canonical_predicate(len(edit[2]), [edit])))
    _, edits = key[pred]
    widened = [(op, part, tuple(b[c] for c in widen)) for op, part, b in edits]
    if edit in widened:
        return None
    preds = list(key)
    preds[pred] = canonical_predicate(len(widen), [*widened, edit])
    return canonical_model(preds)


class SuccessorGenerator:
    """Successors within the arity bound, the predicate bound (sigma) and the cost bound."""

    def __init__(self, space: ModelSpace, max_arity: int, max_predicates: int, max_changes: int) -> None:
        self.space = space
        self.max_arity = max_arity
        self.max_predicates = max_predicates
        self.max_changes = max_changes
        self.n_ops = len(space.domain.operators)
        self._widen = {a: expansions(a, max_arity) for a in range(max_arity + 1)}
        self._fresh = {
            (op, w): list(combinations(range(len(o.parameters)), w))
            for op, o in enumerate(space.domain.operators)
            for w in range(max_arity + 1)
        }
        self._bindings = {(op, w): space.bindings(op, w) for op in range(self.n_ops) for w in range(max_arity + 1)}

    def _room(self, key: ModelKey) -> bool:
        return sum(len(e) for _, e in key) < self.max_changes

    # --- sample-based repairs -----------------------------------------------

    def repairs(self, model: CandidateModel, outcomes: list[TraceOutcome], tester: ModelTester) -> set[ModelKey]:
        """The repair successors of a failing model, given its failing outcomes (one per failing trace).

        Each failing trace's repairs (the union over the completions tried) hold an edit of
        every passing model that contains this one, so one trace suffices: the one with the
        fewest (docs/search.md). When one more edit reaches the cost bound, the successors
        are `final_repairs`.
        """
        if model.cost + 1 == self.max_changes:
            return self.final_repairs(model, outcomes, tester)
        best: set[ModelKey] | None = None
        for found in self._trace_repair_sets(model, outcomes, tester):
            if best is None or len(found) < len(best):
                best = found
            if len(best) <= FEW:
                break
        return best or set()

    def final_repairs(self, model: CandidateModel, outcomes: list[TraceOutcome], tester: ModelTester) -> set[ModelKey]:
        """The successors (one edit more) that can pass: a superset of those repairing every failing
        trace (the intersection stops once it holds only a few models, which the model test then judges)."""
        best: set[ModelKey] | None = None
        for found in self._trace_repair_sets(model, outcomes, tester):
            best = found if best is None else best & found
            if len(best) <= FEW:
                break
        return best or set()

    def _trace_repair_sets(self, model: CandidateModel, outcomes: list[TraceOutcome], tester: ModelTester):
        """Each failing trace's repair successors, the traces that fail by a skipped step first
        (their sets are small and cheap); each edit is put in canonical form once."""
        if not self._room(model.key):
            return
        edits = tester.patch_edits(model)
        canonical: dict[Successor, ModelKey | None] = {}
        for outcome in sorted(outcomes, key=lambda o: any(f.kind != FailureKind.SKIP for f in o.failures)):
            found = set()
            for edit in self._trace_edits(model, outcome.failures, tester, edits):
                if edit not in canonical:
                    canonical[edit] = with_edit(model.key, *edit)
                if canonical[edit] is not None:
                    found.add(canonical[edit])
            yield found

    def _trace_edits(
        self, model: CandidateModel, failures: list[Failure], tester: ModelTester, edits
    ) -> set[Successor]:
        """The repairs of one trace's failures (one per completion tried), as edits to make."""
        out: set[Successor] = set()
        for f in failures:
            ctx = tester.contexts[f.trace]
            patch = ModelPatch(ctx, edits)
            if f.kind is FailureKind.SKIP:
                self._repair_skip(model, ctx, patch, f, out)
            else:
                self._repair_cheaper(model, ctx, patch, f, out)
        return out

    def _matching_bindings(self, ctx: TraceContext, op: int, args: tuple[str, ...], target: tuple[str, ...]):
        """Bindings of operator `op` (called with `args`) whose atom arguments are `target`."""
        consts = self.space.constants
        options = []
        for value in target:
            col = [i for i, a in enumerate(args) if a == value]
            col += [-1 - j for j, c in enumerate(consts) if c == value]
            if not col:
                return []
            options.append(col)
        return list(product(*options))

    def _pred_of(self, model: CandidateModel, ctx: TraceContext, bit_index: int) -> tuple[int, tuple[str, ...]] | None:
        atom = ctx.fact(bit_index)
        if atom.predicate not in model.names:
            return None
        return model.names.index(atom.predicate), atom.args

    def _add_producing(
        self,
        model: CandidateModel,
        ctx: TraceContext,
        pred: int,
        args: tuple[str, ...],
        step: tuple[int, tuple[str, ...]],
        part: Part,
        out: set[Successor],
    ) -> None:
        """Edits that put an edit on `step`'s operator producing exactly the atom pred(args)."""
        arity = model.key[pred][0]
        for widen in self._widen[arity]:
            target = tuple(args[c] for c in widen)
            for b in self._matching_bindings(ctx, step[0], step[1], target):
                out.add((pred, widen, (step[0], part, b)))

    def _repair_skip(
        self, model: CandidateModel, ctx: TraceContext, patch: ModelPatch, f: Failure, out: set[Successor]
    ) -> None:
        if f.missing < 0:
            return
        found = self._pred_of(model, ctx, f.missing)
        if found is None:
            return  # an atom of M~ is missing: no edit can supply it
        pred, args = found
        bit = 1 << f.missing
        first = 0
        for j in range(f.step - 1, -1, -1):
            _, _, add, dele, _ = patch.masks(ctx.steps[j])
            if dele & bit and not add & bit:
                first = j
                break
        for j in range(first, f.step):
            self._add_producing(model, ctx, pred, args, ctx.steps[j], Part.ADD, out)

    def _repair_cheaper(
        self, model: CandidateModel, ctx: TraceContext, patch: ModelPatch, f: Failure, out: set[Successor]
    ) -> None:
        plan = f.plan
        m = len(plan)
        if f.divergence >= m:
            return  # a prefix of the trace reaches the goal: no superset model can pass
        states, skipped = patch.run(plan, ctx.start(f.mu))
        assert not skipped, "a cheaper plan must be strictly executable in the model"
        key = model.key
        # R1: a new precondition, false in the model's run, on a step at or after the divergence.
        for k in range(f.divergence, m):
            op, args = plan[k]
            before = states[k]
            for p, (arity, _) in enumerate(key):
                name = model.names[p]
                for widen in self._widen[arity]:
                    for b in self._bindings[(op, len(widen))]:
                        if not self._holds(ctx, name, widen, arity, ctx.ground_args(b, args), before):
                            out.add((p, widen, (op, Part.PRE, b)))
            if len(key) < self.max_predicates:
                for w in range(self.max_arity + 1):
                    for b in self._fresh[(op, w)]:
                        out.add((None, (), (op, Part.PRE, b)))
        # R2: delete, at an earlier step, an atom that holds in the model's run.
        new_atoms = ctx.atoms_of_predicates(model.names)
        for j in range(0, m - 1):
            true_after = states[j + 1] & new_atoms & ~patch.new_mask(plan[j], Part.ADD)
            while true_after:
                low = true_after & -true_after
                true_after ^= low
                found = self._pred_of(model, ctx, low.bit_length() - 1)
                if found is not None:
                    self._add_producing(model, ctx, found[0], found[1], plan[j], Part.DEL, out)

    @staticmethod
    def _holds(
        ctx: TraceContext, name: str, widen: tuple[int, ...], arity: int, args: tuple[str, ...], state: int
    ) -> bool:
        """Whether the widened atom `name(args)` is true: it must repeat a true atom of the model."""
        original: list[str | None] = [None] * arity
        for c, src in enumerate(widen):
            if original[src] is None:
                original[src] = args[c]
            elif original[src] != args[c]:
                return False
        bit = ctx.known_bit(name, tuple(original))  # type: ignore[arg-type]
        return bool(bit and state & bit)
