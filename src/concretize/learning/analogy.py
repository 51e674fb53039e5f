"""Analogues: an action no trace shows, read through a shown action with the same lists in M~.

IPC logistics' traces may drive only trucks: they show `load-truck` and `unload-truck`,
never `load-airplane` or `unload-airplane`. In M~ (without `in`) loading an airplane is
loading a truck with an airplane for the truck: the same precondition, add and delete
lists under a renaming of the parameters, only the types differ. A candidate that says a
truck's load makes a new fact that its unload needs says nothing about airplanes, so a
plan over it may unload a package from an airplane it was never loaded into. The safe
completion (learning/completion.py) gives such an action its analogue's edits on the new
predicates (widening an argument's type to the common ancestor where it must: a truck's
`(pred_1 ?pkg ?truck)` becomes a vehicle's), and keeps them only if no trace becomes
beatable (C3: the new adds could open a cheaper plan).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import permutations

from concretize.strips.model import Atom, Domain, Operator, Part, PredicateDef, TypedName

MAX_PARAMETERS = 7  # operators with more parameters are not matched (7! renamings)


@dataclass(frozen=True)
class Analogy:
    """An operator no trace shows (`operator`) and a shown one (`source`) with the same lists in M~."""

    operator: str
    source: str
    renaming: tuple[tuple[str, str], ...]  # the source's parameter -> the operator's

    def edits(self, domain: Domain, new: dict) -> tuple[list[tuple[str, Part, Atom]], dict[str, PredicateDef]]:
        """The source's atoms of new predicates in `domain`, renamed onto the operator, and the new predicates
        whose argument types must widen to take them (a truck's `(pred_1 ?pkg ?truck)` read for an airplane
        widens `?truck`'s type to the types' common ancestor, `vehicle`)."""
        source, target = domain.operator(self.source), domain.operator(self.operator)
        rename = dict(self.renaming)
        types = {p.name: p.types for p in target.parameters} | {c.name: c.types for c in domain.constants}
        found = []
        signatures = {name: list(pred.parameters) for name, pred in new.items()}
        for part in Part:
            for atom in source.atoms(part):
                if atom.predicate not in new:
                    continue
                mapped = atom.substitute(rename)
                signature = signatures[atom.predicate]
                for k, (arg, declared) in enumerate(zip(mapped.args, signature, strict=True)):
                    if not domain.types.fits(types[arg], declared.types):
                        wide = domain.types.covering_type({*declared.types, *types[arg]})
                        signature[k] = TypedName(declared.name, (wide,))
                if mapped not in target.atoms(part):
                    found.append((target.name, part, mapped))
        widened = {
            name: PredicateDef(name, tuple(params))
            for name, params in signatures.items()
            if tuple(params) != new[name].parameters
        }
        return found, widened


def analogues(incomplete: Domain, shown: set[str]) -> list[Analogy]:
    """For each operator of M~ that is not in `shown`, the first shown operator whose precondition, negative
    precondition, add and delete lists and equalities are its own under a renaming of the parameters."""
    found = []
    for op in incomplete.operators:
        if op.name in shown or len(op.parameters) > MAX_PARAMETERS:
            continue
        for source in incomplete.operators:
            if source.name not in shown or len(source.parameters) != len(op.parameters):
                continue
            renaming = _renaming(source, op)
            if renaming is not None:
                found.append(Analogy(op.name, source.name, renaming))
                break
    return found


def _renaming(source: Operator, target: Operator) -> tuple[tuple[str, str], ...] | None:
    """A renaming of the source's parameters under which its lists are the target's, or None."""
    names = source.parameter_names
    want = _lists(target, {})
    for image in permutations(target.parameter_names):
        rename = dict(zip(names, image, strict=True))
        if _lists(source, rename) == want:
            return tuple(rename.items())
    return None


def _lists(op: Operator, rename: dict[str, str]):
    def atoms(part: Part) -> frozenset[Atom]:
        return frozenset(a.substitute(rename) for a in op.atoms(part))

    equalities = frozenset((*sorted((rename.get(x, x), rename.get(y, y))), eq) for x, y, eq in op.equalities)
    return tuple(atoms(part) for part in Part), equalities
