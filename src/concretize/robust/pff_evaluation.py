"""Our evaluator of a plan on a compiled problem: the probability of the goal after `cz_init` and the plan,
over the initial worlds of its Bayes net (the check of Theorem 5, docs/spec.md §7).
"""

from __future__ import annotations

from concretize.errors import InputError
from concretize.robust.compile_pff import INIT_ACTION, Compiled, atom_text
from concretize.strips.model import Atom


class _Unknown(Exception):
    """The run read an uncertain initial fact that the branch has not fixed yet."""

    def __init__(self, fact: Atom) -> None:
        self.fact = fact


def success_probability(c: Compiled, steps) -> float:
    """P(goal) after `cz_init` and then `steps`, summed over the initial worlds of the Bayes net.

    Worlds are enumerated lazily: a run that reads an uncertain fact not yet fixed
    splits into the two values (its parents first), so only the facts a run
    actually depends on are enumerated; the rest marginalise out.
    """
    certain = frozenset(c.init)
    cpts = {x.fact: x.rows for x in c.cpts}
    actions = {a.name: a for a in c.actions}
    plan = [(INIT_ACTION, ()), *steps]
    for name, _ in plan:
        if name not in actions:
            raise InputError(f"the compiled domain has no action '{name}'")

    def initial(fact: Atom, fixed: dict[Atom, bool]) -> bool:
        if fact in cpts:
            if fact not in fixed:
                raise _Unknown(fact)
            return fixed[fact]
        return fact in certain

    def holds(lits, state: dict[Atom, bool], fixed: dict[Atom, bool]) -> bool:
        for atom, positive in lits:
            if atom.predicate == "=":
                value = atom.args[0] == atom.args[1]
            else:
                value = state[atom] if atom in state else initial(atom, fixed)
            if value != positive:
                return False
        return True

    def run(fixed: dict[Atom, bool]) -> bool:
        state: dict[Atom, bool] = {}  # facts written by effects so far
        for k, (name, args) in enumerate(plan):
            a = actions[name]
            binding = dict(zip((p.name for p in a.parameters), args, strict=True))

            def sub(lits, binding=binding):
                return [(x.substitute(binding), pos) for x, pos in lits]

            if not holds(sub(a.precondition), state, fixed):
                raise InputError(f"step {k} ({name} {' '.join(args)}) is not applicable in every initial world")
            fired = [e for e in a.effects if holds(sub(e.condition), state, fixed)]
            for e in fired:
                for x in e.delete:
                    state[x.substitute(binding)] = False
            for e in fired:
                for x in e.add:
                    state[x.substitute(binding)] = True
        return holds(c.goal, state, fixed)

    def p_true(fact: Atom, fixed: dict[Atom, bool]) -> float:
        for p, cond in cpts[fact]:
            if holds(cond, {}, fixed):
                return p
        raise InputError(f"no cpt row of {atom_text(fact)} covers the values of its parents")

    total = 0.0
    branches: list[tuple[float, dict[Atom, bool]]] = [(1.0, {})]
    while branches:
        prob, fixed = branches.pop()
        try:
            if run(fixed):
                total += prob
        except _Unknown as unknown:
            fact = unknown.fact
            while True:  # fix the parents first
                try:
                    p = p_true(fact, fixed)
                    break
                except _Unknown as parent:
                    fact = parent.fact
            branches.append((prob * p, {**fixed, fact: True}))
            branches.append((prob * (1 - p), {**fixed, fact: False}))
    return total
