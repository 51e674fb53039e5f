"""Successor models: every single edit (brute force) or only the repairs of a failure (SS).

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
from concretize.learning.modeltest import Failure, FailureKind, ModelPatch, ModelTester, TraceContext
from concretize.strips.model import Part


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

    # --- brute force -----------------------------------------------------

    def all_single_edits(self, key: ModelKey) -> set[ModelKey]:
        """Every model with one more edit (BF)."""
        out: set[ModelKey] = set()
        if not self._room(key):
            return out
        for p, (arity, _) in enumerate(key):
            for widen in self._widen[arity]:
                w = len(widen)
                for op in range(self.n_ops):
                    for part in Part:
                        for b in self._bindings[(op, w)]:
                            m = with_edit(key, p, widen, (op, part, b))
                            if m is not None:
                                out.add(m)
        if len(key) < self.max_predicates:
            for op in range(self.n_ops):
                for w in range(self.max_arity + 1):
                    for b in self._fresh[(op, w)]:
                        for part in Part:
                            out.add(with_edit(key, None, (), (op, part, b)))  # type: ignore[arg-type]
        return out

    # --- sample-based repairs -----------------------------------------------

    def repairs(self, model: CandidateModel, failures: list[Failure], tester: ModelTester) -> set[ModelKey]:
        """The union of the repair successors of every failure (one per completion tried)."""
        out: set[ModelKey] = set()
        if not self._room(model.key):
            return out
        edits = tester.patch_edits(model)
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
        out: set[ModelKey],
    ) -> None:
        """Successors that put an edit on `step`'s operator producing exactly the atom pred(args)."""
        arity = model.key[pred][0]
        for widen in self._widen[arity]:
            target = tuple(args[c] for c in widen)
            for b in self._matching_bindings(ctx, step[0], step[1], target):
                m = with_edit(model.key, pred, widen, (step[0], part, b))
                if m is not None:
                    out.add(m)

    def _repair_skip(
        self, model: CandidateModel, ctx: TraceContext, patch: ModelPatch, f: Failure, out: set[ModelKey]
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
        self, model: CandidateModel, ctx: TraceContext, patch: ModelPatch, f: Failure, out: set[ModelKey]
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
                        if self._holds(ctx, name, widen, arity, ctx.ground_args(b, args), before):
                            continue
                        mk = with_edit(key, p, widen, (op, Part.PRE, b))
                        if mk is not None:
                            out.add(mk)
            if len(key) < self.max_predicates:
                for w in range(self.max_arity + 1):
                    for b in self._fresh[(op, w)]:
                        out.add(with_edit(key, None, (), (op, Part.PRE, b)))  # type: ignore[arg-type]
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
