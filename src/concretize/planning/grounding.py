"""Grounding of a (domain, problem) pair into a compact STRIPS task.

Facts get indices and states are Python ints used as bitsets. Ground actions are
instantiated by a relaxed-reachability fixpoint: an operator is joined against the
facts reached so far (static predicates first), so only actions whose positive
preconditions can all become true are produced. Static preconditions are checked
during grounding and left out of the precondition masks. Ground actions that the
fixpoint did not produce (e.g. a step of a plan file) are made on demand by
`Task.action`, with a never-true fact standing for a false static precondition.
"""

from __future__ import annotations

from bisect import bisect_left
from dataclasses import dataclass, field, replace
from itertools import product

from concretize.errors import InputError
from concretize.strips.model import Atom, Domain, Operator, Problem

FALSE_FACT = Atom("__never__")


@dataclass(slots=True)
class GroundAction:
    """One instantiated operator, with bitmask precondition and effects."""

    operator: str
    args: tuple[str, ...]
    pre: int
    pre_neg: int
    add: int
    delete: int
    cost: int

    @property
    def label(self) -> str:
        return f"({' '.join((self.operator, *self.args))})"


@dataclass
class Task:
    """A ground STRIPS task: indexed facts, bitset states, ground actions."""

    domain: Domain
    problem: Problem
    facts: list[Atom]
    fact_index: dict[Atom, int]
    init: int
    goal: int
    goal_neg: int
    actions: list[GroundAction]
    action_index: dict[tuple[str, tuple[str, ...]], int]
    static_true: frozenset[Atom]
    static_predicates: frozenset[str]
    objects_by_type: dict[str, tuple[str, ...]]
    cost_table: dict[Atom, int] | None = None
    _extra: dict[tuple[str, tuple[str, ...]], GroundAction] = field(default_factory=dict)

    def private_copy(self) -> Task:
        """A copy whose new facts (and actions grounded on demand) do not leak into this task."""
        return replace(self, facts=list(self.facts), fact_index=dict(self.fact_index), _extra=dict(self._extra))

    def fact_id(self, atom: Atom) -> int:
        """Index of `atom`, allocating a new fact if the task has not seen it."""
        i = self.fact_index.get(atom)
        if i is None:
            i = len(self.facts)
            self.facts.append(atom)
            self.fact_index[atom] = i
        return i

    def mask(self, atoms) -> int:
        m = 0
        for a in atoms:
            m |= 1 << self.fact_id(a)
        return m

    def atoms_of(self, state: int) -> list[Atom]:
        result = []
        i = 0
        while state:
            if state & 1:
                result.append(self.facts[i])
            state >>= 1
            i += 1
        return result

    def is_goal(self, state: int) -> bool:
        return state & self.goal == self.goal and not state & self.goal_neg

    def action(self, operator: str, args: tuple[str, ...]) -> GroundAction:
        """The ground action `(operator args)`, grounded on demand if it was pruned."""
        key = (operator, args)
        idx = self.action_index.get(key)
        if idx is not None:
            return self.actions[idx]
        extra = self._extra.get(key)
        if extra is None:
            extra = _instantiate(self, self.domain.operator(operator), args)
            self._extra[key] = extra
        return extra


def _cost_table(domain: Domain, problem: Problem) -> dict[Atom, int] | None:
    if not (domain.has_action_costs and problem.metric):
        return None
    return dict(problem.numeric_init)


def _ground_cost(op: Operator, binding: dict[str, str], costs: dict[Atom, int] | None, problem: Problem) -> int:
    if costs is None:
        return 1
    if isinstance(op.cost, int):
        return op.cost
    atom = op.cost.substitute(binding)
    if atom not in costs:
        raise InputError(
            f"the cost {atom} of action ({op.name} {' '.join(binding.values())}) "
            "is not defined in the problem's initial state",
            file=problem.file,
        )
    return costs[atom]


def _instantiate(task: Task, op: Operator, args: tuple[str, ...]) -> GroundAction:
    binding = dict(zip(op.parameter_names, args, strict=True))
    pre_atoms = []
    never = False
    for a in op.pre:
        g = a.substitute(binding)
        if a.predicate in task.static_predicates:
            never |= g not in task.static_true
        else:
            pre_atoms.append(g)
    neg_atoms = []
    for a in op.pre_neg:
        g = a.substitute(binding)
        if a.predicate in task.static_predicates:
            never |= g in task.static_true
        else:
            neg_atoms.append(g)
    for left, right, equal in op.equalities:
        never |= (binding.get(left, left) == binding.get(right, right)) != equal
    if never:
        pre_atoms.append(FALSE_FACT)
    return GroundAction(
        operator=op.name,
        args=args,
        pre=task.mask(pre_atoms),
        pre_neg=task.mask(neg_atoms),
        add=task.mask(a.substitute(binding) for a in op.add),
        delete=task.mask(a.substitute(binding) for a in op.delete),
        cost=_ground_cost(op, binding, task.cost_table, task.problem),
    )


class _Facts:
    """The reached facts of one predicate in the order they were reached, with hash indexes on argument positions."""

    __slots__ = ("facts", "indexes", "known")

    def __init__(self) -> None:
        self.facts: list[tuple[str, ...]] = []
        self.known: set[tuple[str, ...]] = set()
        self.indexes: dict[tuple[int, ...], dict[tuple[str, ...], list[int]]] = {}

    def add(self, fact: tuple[str, ...]) -> bool:
        """Append `fact` unless it is known; True when it is new."""
        if fact in self.known:
            return False
        i = len(self.facts)
        self.known.add(fact)
        self.facts.append(fact)
        for cols, index in self.indexes.items():
            index.setdefault(tuple(fact[c] for c in cols), []).append(i)
        return True

    def index(self, cols: tuple[int, ...]) -> dict[tuple[str, ...], list[int]]:
        """The positions of the facts by their values at `cols`, each list ascending (built once, then kept)."""
        index = self.indexes.get(cols)
        if index is None:
            index = {}
            for i, fact in enumerate(self.facts):
                index.setdefault(tuple(fact[c] for c in cols), []).append(i)
            self.indexes[cols] = index
        return index


_NO_FACTS = _Facts()


class _OperatorJoin:
    """Enumerates the parameter bindings of one operator that the reached facts support.

    The join is semi-naive: an evaluation enumerates only the bindings that use at least one fact
    reached since the operator's previous evaluation (for each precondition in turn, the new facts
    of that one, the old facts of those before it, any facts of those after it), each such
    join starting from the new facts and following hash indexes on the arguments already bound.
    The bindings are then put in the order a nested-loop join over `order` would give them
    (by the positions of their facts in reaching order), so that the ground actions, and every
    tie-break of the planners after them, are those of that plain join.
    """

    def __init__(
        self,
        op: Operator,
        domain: Domain,
        objects_by_type: dict[str, tuple[str, ...]],
        static: frozenset[str],
        object_types: dict[str, tuple[str, ...]],
    ) -> None:
        self.op = op
        self.params = op.parameter_names
        pidx = {p: i for i, p in enumerate(self.params)}
        self.allowed: list[frozenset[str]] = []
        for p in op.parameters:
            names: set[str] = set()
            for t in p.types:
                names.update(objects_by_type.get(t, ()))
            self.allowed.append(frozenset(names))
        self.allowed_sorted = [sorted(a) for a in self.allowed]
        # Order the positive preconditions: static ones first, then by how many
        # already-bound parameters they share (a greedy join order).
        remaining = list(dict.fromkeys(op.pre))
        order: list[Atom] = []
        bound: set[str] = set()
        while remaining:

            def score(a: Atom) -> tuple[int, int, int]:
                shared = sum(1 for x in a.args if x in bound or not x.startswith("?"))
                return (a.predicate not in static, -shared, len(a.args))

            remaining.sort(key=score)
            nxt = remaining.pop(0)
            order.append(nxt)
            bound.update(x for x in nxt.args if x.startswith("?"))
        self.order = [(a.predicate, tuple(pidx.get(x, x) for x in a.args)) for a in order]
        self.free = [i for i, p in enumerate(self.params) if p not in bound]
        self.predicates = {a.predicate for a in op.pre}
        self.static_neg = [
            (a.predicate, tuple(pidx.get(x, x) for x in a.args)) for a in op.pre_neg if a.predicate in static
        ]
        self.equalities = [(pidx.get(a, a), pidx.get(b, b), eq) for a, b, eq in op.equalities]
        self.plans = [self._plan(k) for k in range(len(self.order))]
        self.seen: dict[str, int] | None = None  # facts per predicate at the previous evaluation

    def _plan(self, first: int) -> list[tuple[int, tuple[int, ...], tuple, tuple]]:
        """The join that starts from precondition `first`: per step (precondition, indexed columns,
        the key's terms (a parameter's index or a constant), the other columns with their parameter)."""
        bound: set[int] = set()
        todo = [k for k in range(len(self.order)) if k != first]
        steps = []
        k = first
        while True:
            _, args = self.order[k]
            cols = tuple(c for c, x in enumerate(args) if not isinstance(x, int) or x in bound)
            key = tuple(args[c] for c in cols)
            rest = []
            for c, x in enumerate(args):
                if c not in cols:
                    rest.append((c, x))
            bound.update(x for _, x in rest)
            steps.append((k, cols, key, tuple(rest)))
            if not todo:
                return steps

            def shared(j: int) -> int:
                return sum(1 for x in self.order[j][1] if not isinstance(x, int) or x in bound)

            k = max(todo, key=lambda j: (shared(j), -j))
            todo.remove(k)

    def bindings(self, reached: dict[str, _Facts], static_true: dict[str, set[tuple[str, ...]]]):
        """The bindings not enumerated by an earlier call (in plain nested-loop join order)."""
        seen = self.seen
        size = {pred: len(reached.get(pred, _NO_FACTS).facts) for pred, _ in self.order}
        self.seen = size
        if not self.order:
            matches: list[tuple[tuple[int, ...], list[str | None]]] = [((), [None] * len(self.params))]
            if seen is not None:
                return
        else:
            old = seen or dict.fromkeys(size, 0)
            matches = []
            for k, (pred, _) in enumerate(self.order):
                if size[pred] == old[pred] or any(old[p] == 0 for p, _ in self.order[:k]):
                    continue
                bounds = [
                    (0, old[p]) if j < k else (old[p], size[p]) if j == k else (0, size[p])
                    for j, (p, _) in enumerate(self.order)
                ]
                self._join(self.plans[k], reached, bounds, matches)
            matches.sort(key=lambda m: m[0])
        for _, values in matches:
            if not self.free:
                if self._consistent(values, static_true):
                    yield tuple(values)  # type: ignore[arg-type]
                continue
            for combo in product(*(self.allowed_sorted[i] for i in self.free)):
                for i, v in zip(self.free, combo, strict=True):
                    values[i] = v
                if self._consistent(values, static_true):
                    yield tuple(values)  # type: ignore[arg-type]

    def _join(self, plan, reached: dict[str, _Facts], bounds: list[tuple[int, int]], out: list) -> None:
        values: list[str | None] = [None] * len(self.params)
        positions = [0] * len(self.order)
        allowed = self.allowed
        order = self.order

        def rec(d: int) -> None:
            if d == len(plan):
                out.append((tuple(positions), list(values)))
                return
            k, cols, key, rest = plan[d]
            facts = reached.get(order[k][0], _NO_FACTS)
            lo, hi = bounds[k]
            if cols:
                found = facts.index(cols).get(tuple(values[x] if isinstance(x, int) else x for x in key))
                if not found:
                    return
                candidates = found[bisect_left(found, lo) : bisect_left(found, hi)]
            else:
                candidates = range(lo, hi)
            for i in candidates:
                fact = facts.facts[i]
                assigned: list[int] = []
                ok = True
                for c, x in rest:
                    v = fact[c]
                    if values[x] is None:
                        if v not in allowed[x]:
                            ok = False
                            break
                        values[x] = v
                        assigned.append(x)
                    elif values[x] != v:
                        ok = False
                        break
                if ok:
                    positions[k] = i
                    rec(d + 1)
                for x in assigned:
                    values[x] = None

        rec(0)

    def _consistent(self, values, static_true) -> bool:
        def term(x) -> str | None:
            return values[x] if isinstance(x, int) else x

        for a, b, eq in self.equalities:
            if (term(a) == term(b)) != eq:
                return False
        return all(tuple(term(x) for x in args) not in static_true.get(pred, ()) for pred, args in self.static_neg)


def ground(domain: Domain, problem: Problem) -> Task:
    """Ground `problem` in `domain`, keeping only relaxed-reachable actions."""
    objects_by_type = domain.objects_by_type(problem.objects)
    object_types = {c.name: c.types for c in (*domain.constants, *problem.objects)}
    fluent = {a.predicate for op in domain.operators for a in (*op.add, *op.delete)}
    static = frozenset(p.name for p in domain.predicates if p.name not in fluent)
    static_true = frozenset(a for a in problem.init if a.predicate in static)
    static_by_pred: dict[str, set[tuple[str, ...]]] = {}
    for a in static_true:
        static_by_pred.setdefault(a.predicate, set()).add(a.args)

    # Dicts, not sets, keep the facts in a run-independent order (string hashes
    # vary between processes), so the ground actions, and with them every
    # tie-break of the planners, are the same in every run.
    reached: dict[str, _Facts] = {}
    for a in sorted(problem.init):
        reached.setdefault(a.predicate, _Facts()).add(a.args)

    joins = [_OperatorJoin(op, domain, objects_by_type, static, object_types) for op in domain.operators]
    found: dict[tuple[str, tuple[str, ...]], None] = {}
    dirty = set(reached) | {"__always__"}
    while dirty:
        new_preds: set[str] = set()  # only tested for membership
        for join in joins:
            if "__always__" not in dirty and not (join.predicates & dirty):
                continue
            op = join.op
            for values in list(join.bindings(reached, static_by_pred)):
                key = (op.name, values)
                if key in found:
                    continue
                found[key] = None
                binding = dict(zip(join.params, values, strict=True))
                for a in op.add:
                    g = a.substitute(binding)
                    if reached.setdefault(g.predicate, _Facts()).add(g.args):
                        new_preds.add(g.predicate)
        dirty = new_preds

    task = Task(
        domain=domain,
        problem=problem,
        facts=[],
        fact_index={},
        init=0,
        goal=0,
        goal_neg=0,
        actions=[],
        action_index={},
        static_true=static_true,
        static_predicates=static,
        objects_by_type=objects_by_type,
        cost_table=_cost_table(domain, problem),
    )
    for atom in sorted(a for a in problem.init if a.predicate not in static):
        task.fact_id(atom)
    task.init = task.mask(a for a in problem.init if a.predicate not in static)
    for op_name, values in found:
        task.action_index[(op_name, values)] = len(task.actions)
        task.actions.append(_instantiate(task, domain.operator(op_name), values))
    goal_static_false = [a for a in problem.goal if a.predicate in static and a not in static_true]
    goal_static_neg = [a for a in problem.goal_neg if a.predicate in static and a in static_true]
    task.goal = task.mask(
        [a for a in problem.goal if a.predicate not in static]
        + ([FALSE_FACT] if goal_static_false or goal_static_neg else [])
    )
    task.goal_neg = task.mask(a for a in problem.goal_neg if a.predicate not in static)
    return task
