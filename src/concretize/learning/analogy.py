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

An *inverse* undoes a shown operator: its add list is the shown one's delete list and its
delete list the add list, and it is applicable right after it (IPC grid: `putdown` after
`pickup`). It needs and ends what the shown operator makes: a new atom the shown one adds
is the inverse's precondition and delete, one it deletes the inverse's add.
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
    inverse: bool = False  # the operator undoes the source rather than repeating it

    def edits(self, domain: Domain, new: dict) -> tuple[list[tuple[str, Part, Atom]], dict[str, PredicateDef]]:
        """The source's atoms of new predicates in `domain`, renamed onto the operator, and the new predicates
        whose argument types must widen to take them (a truck's `(pred_1 ?pkg ?truck)` read for an airplane
        widens `?truck`'s type to the types' common ancestor, `vehicle`)."""
        source, target = domain.operator(self.source), domain.operator(self.operator)
        rename = dict(self.renaming)
        types = {p.name: p.types for p in target.parameters} | {c.name: c.types for c in domain.constants}
        found = []
        signatures = {name: list(pred.parameters) for name, pred in new.items()}
        for part, atom in self._images(source, new):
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

    def _images(self, source: Operator, new: dict) -> list[tuple[Part, Atom]]:
        """The source's atoms of new predicates, each in the list of the operator it goes to."""
        own = [(part, a) for part in Part for a in source.atoms(part) if a.predicate in new]
        if not self.inverse:
            return own
        undo = {Part.ADD: (Part.PRE, Part.DEL), Part.DEL: (Part.ADD,)}
        return [(to, a) for part, a in own for to in undo.get(part, ())]


def analogues(incomplete: Domain, shown: set[str]) -> list[Analogy]:
    """For each operator of M~ that is not in `shown`, the first shown operator whose precondition, negative
    precondition, add and delete lists and equalities are its own under a renaming of the parameters;
    failing that, the first shown operator it is an inverse of (module docstring)."""
    found = []
    for op in incomplete.operators:
        if op.name in shown or len(op.parameters) > MAX_PARAMETERS:
            continue
        sources = [s for s in incomplete.operators if s.name in shown and len(s.parameters) == len(op.parameters)]
        for inverse in (False, True):
            match = next(((s, r) for s in sources if (r := _renaming(s, op, inverse)) is not None), None)
            if match is not None:
                found.append(Analogy(op.name, match[0].name, match[1], inverse))
                break
    return found


def _renaming(source: Operator, target: Operator, inverse: bool) -> tuple[tuple[str, str], ...] | None:
    """A renaming of the source's parameters under which its lists are the target's (or the target undoes
    it), or None."""
    names = source.parameter_names
    want = _lists(target, {})
    for image in permutations(target.parameter_names):
        rename = dict(zip(names, image, strict=True))
        if _undoes(source, target, rename) if inverse else _lists(source, rename) == want:
            return tuple(rename.items())
    return None


def _undoes(source: Operator, target: Operator, rename: dict[str, str]) -> bool:
    """The target adds what the source deletes, deletes what it adds, and applies right after it."""

    def atoms(op: Operator, part: Part, rename: dict[str, str]) -> frozenset[Atom]:
        return frozenset(a.substitute(rename) for a in op.atoms(part))

    add, dele = atoms(source, Part.ADD, rename), atoms(source, Part.DEL, rename)
    after = (atoms(source, Part.PRE, rename) - dele) | add
    return (
        bool(add or dele)
        and atoms(target, Part.ADD, {}) == dele
        and atoms(target, Part.DEL, {}) == add
        and atoms(target, Part.PRE, {}) <= after
    )


def _lists(op: Operator, rename: dict[str, str]):
    def atoms(part: Part) -> frozenset[Atom]:
        return frozenset(a.substitute(rename) for a in op.atoms(part))

    equalities = frozenset((*sorted((rename.get(x, x), rename.get(y, y))), eq) for x, y, eq in op.equalities)
    return tuple(atoms(part) for part in Part), equalities
