"""Successor models for SS: only the repairs of a failure.

A successor adds one edit, either to a new predicate or to an existing one; an
existing predicate may first be widened by duplicating columns (the inverse of
docs/spec.md §3(d)), since a wider predicate restricted to fewer edits can be the narrower
canonical one. Single-edit successors keep the search uniform-cost by edit count.

Sample-based repairs (paper III.F, with the refinements of docs/search.md). For a
failing model M and any passing model M* that contains it, the repair set holds at
least one edit of M* minus M, which is what makes SS complete (Theorem 4):

* skip at step i with missing atom q: q must hold in M* before step i, and only an
  add edit on a step between the last step that deletes q and step i can make it
  so; the add edit must produce exactly q;
* skip at step i with no atom missing but a true atom q that a negative precondition
  forbids: q must be false in M* before step i, and only a delete edit on a step after
  the last one that adds q (add wins over delete) and before step i can make it so;
* cheaper plan pi (strict in M), leaving the trace at index d: pi must fail in M*,
  at some first step k >= d that M* cannot apply, because of a precondition that is
  false there. Either it is a new precondition of pi_k false in M's run (a pre edit
  on pi_k's operator whose atom is false before pi_k), or an atom that holds in M's
  run and that M* deletes at an earlier step (a delete edit on pi_j's operator, j < k,
  of an atom true after pi_j in M's run and not re-added by pi_j). Where the model space
  has negative preconditions, the step may also fail on one that is true there: a new
  negative precondition of pi_k (a neg edit on pi_k's operator, any atom: an
  over-approximation, since M*'s run, not M's, decides whether the atom is true), or
  one of M's, false in M's run, whose atom M* adds at an earlier step (an add edit on a
  step from the last that deletes it in M's run to k - 1, producing exactly it).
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
    pair_bit,
    twin,
)
from concretize.learning.modeltest import Failure, FailureKind, ModelPatch, ModelTester, TraceContext, TraceOutcome
from concretize.planning.search_problem import bit_indices
from concretize.strips.model import Part

Successor = tuple[int | None, tuple[int, ...], EditKey]  # (predicate or None for a new one, widening, edit)


def disjoint_count(masks) -> int:
    """How many of the bit masks are pairwise disjoint, taken greedily, fewest bits first: a lower
    bound on the edits that meet them all when each edit sets one bit."""
    taken, count = 0, 0
    for m in sorted(masks, key=int.bit_count):
        if not m & taken:
            taken |= m
            count += 1
    return count


def with_edit(key: ModelKey, pred: int | None, widen: tuple[int, ...], edit: EditKey) -> ModelKey | None:
    """`key` plus one edit: on a new predicate (`pred` None) or on predicate `pred` widened by `widen`; None
    if that is `key` itself or a contradiction."""
    if pred is None:
        return canonical_model((*key, canonical_predicate(len(edit[2]), [edit])))
    _, edits = key[pred]
    widened = [(op, part, tuple(b[c] for c in widen)) for op, part, b in edits]
    if edit in widened or twin(edit) in widened:
        return None  # a copy, or a contradiction (no model: modelspace.py)
    preds = list(key)
    identity = widen == tuple(range(len(widen)))  # a canonical predicate's columns stay genuine
    preds[pred] = canonical_predicate(len(widen), [*widened, edit], genuine=identity)
    return canonical_model(preds)


class RepairGenerator:
    """Successors within the arity bound, the predicate bound (sigma) and the cost bound."""

    def __init__(self, space: ModelSpace, max_arity: int, max_predicates: int, max_changes: int) -> None:
        self.space = space
        self.max_arity = max_arity
        self.max_predicates = max_predicates
        self.max_changes = max_changes
        self.n_ops = len(space.domain.operators)
        self.negative = Part.NEG in space.parts  # the model space has negative preconditions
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

    def expand(
        self, model: CandidateModel, outcomes: list[TraceOutcome], tester: ModelTester
    ) -> tuple[set[ModelKey], set[ModelKey]]:
        """The repair successors of a failing model, given its failing outcomes (one per failing
        trace), as (those that can pass, the others).

        Each failing trace's repairs (the union over the completions tried) hold an edit of
        every passing model that contains this one, so one trace suffices: the one with the
        fewest repairs by `_estimate` (docs/search.md). A successor can pass only if its edit
        repairs every failing trace (`final_repairs`); at the cost bound only those are kept.
        """
        if not self._room(model.key) or not outcomes:
            return set(), set()
        can_pass = self.final_repairs(model, outcomes, tester)
        if (
            model.cost + 1 == self.max_changes
            or model.cost + self.edits_needed(model, outcomes, tester) > self.max_changes
        ):
            return can_pass, set()
        chosen = min(outcomes, key=lambda o: self._estimate(model, o))
        return can_pass, set(self._canonical(model.key, self._trace_edits(model, chosen, tester), {})) - can_pass

    def final_repairs(self, model: CandidateModel, outcomes: list[TraceOutcome], tester: ModelTester) -> set[ModelKey]:
        """The successors (one edit more) that can pass: those repairing every failing trace (and,
        without unknown start facts, a new precondition only where the trace's run meets it)."""
        if not self._room(model.key) or not outcomes:
            return set()
        ordered = sorted(outcomes, key=lambda o: self._estimate(model, o))
        memo: dict[Successor, ModelKey | None] = {}
        best = self._canonical(model.key, self._trace_edits(model, ordered[0], tester, last=True), memo)
        for outcome in ordered[1:]:
            if not best:
                break
            # A successor adds one edit, so two edits giving the same model are on the same list
            # of the same operator: only those of the models left are worth generating.
            lists = {best[m][2][:2] for m in best}
            found = self._canonical(model.key, self._trace_edits(model, outcome, tester, lists, last=True), memo)
            best = {m: e for m, e in best.items() if m in found}
        return set(best)

    def edits_needed(self, model: CandidateModel, outcomes: list[TraceOutcome], tester: ModelTester) -> int:
        """A lower bound on the edits any passing model containing this failing one adds to it.

        Every failing trace needs one of its repairs, and two repairs on different (operator,
        list) pairs are different edits, so traces whose repairs lie on pairwise disjoint sets
        of pairs need as many edits as there are of them (docs/search.md); greedily, smallest
        sets first.
        """
        return max(disjoint_count([self.repair_lists(model, o, tester) for o in outcomes]), 1)

    def repair_lists(self, model: CandidateModel, outcome: TraceOutcome, tester: ModelTester) -> int:
        """The (operator, list) pairs a trace's repairs can lie on, as a bit mask (`pair_bit`): add
        lists of the steps before a skip (delete lists, for an atom a negative precondition forbids),
        the preconditions (and negative preconditions) of a cheaper plan's steps from its divergence,
        the delete lists of its steps (and their add lists, when the model has negative preconditions)."""
        out = 0
        neg_edits = any(part == Part.NEG for _, edits in model.key for _, part, _ in edits)
        for f in outcome.failures:
            steps = tester.contexts[f.trace].steps
            if f.kind is FailureKind.SKIP:
                part = Part.ADD if f.blocking < 0 else Part.DEL
                for op, _ in steps[: f.step]:
                    out |= pair_bit(op, part)
            elif f.divergence < len(f.plan):
                for op, _ in f.plan[f.divergence :]:
                    out |= pair_bit(op, Part.PRE)
                    if self.negative:
                        out |= pair_bit(op, Part.NEG)
                for op, _ in f.plan[:-1]:
                    out |= pair_bit(op, Part.DEL)
                    if neg_edits:
                        out |= pair_bit(op, Part.ADD)
        return out

    def _estimate(self, model: CandidateModel, outcome: TraceOutcome) -> int:
        """About how many repairs a trace's failures have: a skip's add edits lie on the steps
        before it, a cheaper plan's (R1) on every binding of every later step's operator."""
        total = 0
        for f in outcome.failures:
            if f.kind is FailureKind.SKIP:
                total += f.step + 1
            else:
                r1 = sum(self._r1_size(model, op) for op, _ in f.plan[f.divergence :])
                total += r1 * (1 + self.negative) + len(f.plan)
        return total

    def _r1_size(self, model: CandidateModel, op: int) -> int:
        size = sum(len(self._bindings[(op, len(w))]) for arity, _ in model.key for w in self._widen[arity])
        if len(model.key) < self.max_predicates:
            size += sum(len(self._fresh[(op, w)]) for w in range(self.max_arity + 1))
        return size

    @staticmethod
    def _canonical(key: ModelKey, edits, memo: dict) -> dict[ModelKey, Successor]:
        """The successor models of `edits` (each put in canonical form once), with an edit making each."""
        out: dict[ModelKey, Successor] = {}
        for edit in edits:
            if edit not in memo:
                memo[edit] = with_edit(key, *edit)
            if memo[edit] is not None:
                out.setdefault(memo[edit], edit)
        return out

    def _trace_edits(
        self,
        model: CandidateModel,
        outcome: TraceOutcome,
        tester: ModelTester,
        lists: set | None = None,
        last: bool = False,
    ) -> set[Successor]:
        """The repairs of one trace's failures (one per completion tried), as edits to make; with
        `lists`, only the edits on those (operator, list) pairs; with `last`, only those that can
        be the last edit of a passing model (`_repair_cheaper`)."""
        edits = tester.patch_edits(model)
        last = last and tester.init_facts == 0
        out: set[Successor] = set()
        for f in outcome.failures:
            ctx = tester.contexts[f.trace]
            patch = ModelPatch(ctx, edits)
            if f.kind is FailureKind.SKIP:
                self._repair_skip(model, ctx, patch, f, out, lists)
            else:
                self._repair_cheaper(model, ctx, patch, f, out, lists, last)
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

    def _true_bindings(self, ctx: TraceContext, op: int, args, atoms: list[tuple[str, ...]], widen) -> set:
        """The bindings of `op` (called with `args`) whose atom, widened by `widen`, is one of `atoms`."""
        return {b for atom in atoms for b in self._matching_bindings(ctx, op, args, tuple(atom[c] for c in widen))}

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
        lists: set | None = None,
    ) -> None:
        """Edits that put an edit on `step`'s operator producing exactly the atom pred(args)."""
        if lists is not None and (step[0], part) not in lists:
            return
        arity = model.key[pred][0]
        for widen in self._widen[arity]:
            target = tuple(args[c] for c in widen)
            for b in self._matching_bindings(ctx, step[0], step[1], target):
                out.add((pred, widen, (step[0], part, b)))

    def _repair_skip(
        self, model: CandidateModel, ctx: TraceContext, patch: ModelPatch, f: Failure, out: set[Successor], lists=None
    ) -> None:
        if f.missing < 0:
            if f.blocking >= 0:
                self._repair_blocked(model, ctx, patch, f, out, lists)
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
            self._add_producing(model, ctx, pred, args, ctx.steps[j], Part.ADD, out, lists)

    def _repair_blocked(
        self, model: CandidateModel, ctx: TraceContext, patch: ModelPatch, f: Failure, out: set[Successor], lists=None
    ) -> None:
        """A skip on a true atom q that a negative precondition forbids: delete edits producing exactly q on a
        step after the last one that adds it (add wins over delete) and before the skipped one."""
        found = self._pred_of(model, ctx, f.blocking)
        if found is None:
            return
        bit = 1 << f.blocking
        last = -1
        for j in range(f.step - 1, -1, -1):
            if patch.masks(ctx.steps[j])[2] & bit:
                last = j
                break
        for j in range(last + 1, f.step):
            self._add_producing(model, ctx, found[0], found[1], ctx.steps[j], Part.DEL, out, lists)

    def _repair_cheaper(
        self,
        model: CandidateModel,
        ctx: TraceContext,
        patch: ModelPatch,
        f: Failure,
        out: set[Successor],
        lists=None,
        last: bool = False,
    ) -> None:
        plan = f.plan
        m = len(plan)
        if f.divergence >= m:
            return  # a prefix of the trace reaches the goal: no superset model can pass
        states, skipped = patch.run(plan, ctx.start(f.mu))
        assert not skipped, "a cheaper plan must be strictly executable in the model"
        key = model.key
        # R1: a new precondition, false in the model's run, on a step at or after the divergence.
        # As the last edit (and without unknown start facts) it must also hold wherever the
        # trace applies the operator, since no other edit can make it true there.
        uses: dict[int, list[int]] = {}
        trace_states = None
        if last:
            trace_states, _ = patch.run(ctx.steps, ctx.start(f.mu))
            for t, (op_t, _) in enumerate(ctx.steps):
                uses.setdefault(op_t, []).append(t)
        for k in range(f.divergence, m):
            op, args = plan[k]
            if self.negative:
                self._repair_negative(model, ctx, patch, plan, states, k, out, lists, trace_states, uses.get(op, ()))
            if lists is not None and (op, Part.PRE) not in lists:
                continue
            for p, (arity, _) in enumerate(key):
                atoms_p = ctx.atoms_of_predicates([model.names[p]])
                true_atoms = [ctx.fact(i).args for i in bit_indices(states[k] & atoms_p)]
                for widen in self._widen[arity]:
                    holding = self._true_bindings(ctx, op, args, true_atoms, widen)
                    bindings = self._bindings[(op, len(widen))]
                    for t in uses.get(op, ()):
                        met = [ctx.fact(i).args for i in bit_indices(trace_states[t] & atoms_p)]
                        met_here = self._true_bindings(ctx, op, ctx.steps[t][1], met, widen)
                        bindings = [b for b in bindings if b in met_here]
                    for b in bindings:
                        if b not in holding:
                            out.add((p, widen, (op, Part.PRE, b)))
            if len(key) < self.max_predicates and not uses.get(op):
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
                    self._add_producing(model, ctx, found[0], found[1], plan[j], Part.DEL, out, lists)

    def _repair_negative(
        self,
        model: CandidateModel,
        ctx: TraceContext,
        patch: ModelPatch,
        plan,
        states: list[int],
        k: int,
        out: set[Successor],
        lists,
        trace_states: list[int] | None,
        uses,
    ) -> None:
        """The repairs of a cheaper plan whose step k fails in M* on a negative precondition: (R1n) a neg
        edit on pi_k's operator, any atom (with `trace_states`, as the last edit: one true before pi_k and
        false wherever the trace applies the operator; a new predicate's atoms are all false then), and
        (R3) for each of M's negative preconditions of pi_k, an add edit producing exactly its atom on a
        step from the last one before k that deletes it (add wins) to k - 1."""
        op, args = plan[k]
        key = model.key
        if lists is None or (op, Part.NEG) in lists:
            for p, (arity, _) in enumerate(key):
                atoms_p = ctx.atoms_of_predicates([model.names[p]])
                for widen in self._widen[arity]:
                    bindings = self._bindings[(op, len(widen))]
                    if trace_states is not None:
                        true_atoms = [ctx.fact(i).args for i in bit_indices(states[k] & atoms_p)]
                        holding = self._true_bindings(ctx, op, args, true_atoms, widen)
                        bindings = [b for b in bindings if b in holding]
                        for t in uses:
                            met = [ctx.fact(i).args for i in bit_indices(trace_states[t] & atoms_p)]
                            met_here = self._true_bindings(ctx, op, ctx.steps[t][1], met, widen)
                            bindings = [b for b in bindings if b not in met_here]
                    for b in bindings:
                        out.add((p, widen, (op, Part.NEG, b)))
            if len(key) < self.max_predicates and trace_states is None:
                for w in range(self.max_arity + 1):
                    for b in self._fresh[(op, w)]:
                        out.add((None, (), (op, Part.NEG, b)))
        forbidden = patch.new_mask(plan[k], Part.NEG)
        for q in bit_indices(forbidden):
            found = self._pred_of(model, ctx, q)
            if found is None:
                continue
            bit = 1 << q
            first = 0
            for j in range(k - 1, -1, -1):
                _, _, add, dele, _ = patch.masks(plan[j])
                if dele & bit and not add & bit:
                    first = j
                    break
            for j in range(first, k):
                self._add_producing(model, ctx, found[0], found[1], plan[j], Part.ADD, out, lists)
