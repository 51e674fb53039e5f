"""The weighted candidate set: what learning returns and robust planning reads, in memory and on disk.

    DIR/incomplete.pddl     the incomplete model M~ the search started from
    DIR/candidate_NN.pddl   each candidate model (M~ plus new predicates and edits)
    DIR/manifest.json       weights, edits, completions, diffs and search statistics

`manifest.json` holds `candidates` (each: `domain`, `weight`, `support` (the number
of (trace, mu) pairs it passes under, the weight before normalising), `cost`,
`new_predicates`, `edits`, `init_facts` (per trace, the minimal completions mu
under which it passes), `diff`, `failed_traces`), `stats` (learning/stats.py),
`settings` and `traces`.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

from concretize import __version__
from concretize.errors import InputError
from concretize.learning.modelspace import CandidateModel
from concretize.learning.settings import LearnSettings
from concretize.learning.stats import LearnStats
from concretize.strips.model import Atom, Domain, Part, PredicateDef
from concretize.strips.pddl_io import domain_to_pddl, parse_domain

MANIFEST = "manifest.json"
INCOMPLETE = "incomplete.pddl"


@dataclass(frozen=True)
class Edit:
    """One edit of a candidate: `atom` (of a new predicate) added to one list of an operator."""

    operator: str
    part: Part
    atom: Atom

    def to_json(self) -> dict:
        atom = self.atom
        return {
            "operator": self.operator,
            "list": self.part.label,
            "predicate": atom.predicate,
            "args": list(atom.args),
        }

    @classmethod
    def from_json(cls, entry: dict) -> Edit:
        return cls(entry["operator"], Part[entry["list"].upper()], Atom(entry["predicate"], tuple(entry["args"])))


@dataclass
class Candidate:
    """A weighted candidate model: M~ plus new predicates and their edits, and the completions it passes under."""

    domain: Domain
    weight: float
    new_predicates: tuple[PredicateDef, ...] = ()
    cost: int = 0
    edits: tuple[Edit, ...] = ()
    init_facts: dict[str, list[tuple[Atom, ...]]] = field(default_factory=dict)  # trace -> minimal completions
    diff: list[str] = field(default_factory=list)
    failed_traces: list[str] = field(default_factory=list)
    support: int = 0  # (trace, mu) pairs passed: the exact weight before normalising (0: unknown)
    file: str = ""  # its file in the candidate directory
    model: CandidateModel | None = None  # its canonical form, when it was learned in this process

    @classmethod
    def learned(
        cls,
        model: CandidateModel,
        weight: float,
        init_facts: dict[str, list[tuple[Atom, ...]]],
        failed_traces: list[str],
        support: int,
    ) -> Candidate:
        """A candidate found by the search."""
        edits = tuple(Edit(op, part, atom) for op, part, atom in model.edit_atoms())
        return cls(
            model.domain,
            weight,
            tuple(model.predicate_defs),
            model.cost,
            edits,
            init_facts,
            model.diff(),
            failed_traces,
            support,
            model=model,
        )


@dataclass
class CandidateSet:
    """The weighted candidate models, the incomplete model M~ and how they were found."""

    incomplete: Domain
    candidates: list[Candidate]
    stats: LearnStats = field(default_factory=LearnStats)
    settings: LearnSettings = field(default_factory=LearnSettings)
    traces: list[str] = field(default_factory=list)  # the names of the traces learned from

    def __post_init__(self) -> None:
        width = max(2, len(str(len(self.candidates))))
        for i, c in enumerate(self.candidates, start=1):
            c.file = c.file or f"candidate_{i:0{width}d}.pddl"

    @property
    def init_facts_bound(self) -> int:
        """The learning run's bound on unknown start facts per trace."""
        return self.settings.init_facts

    @property
    def complete(self) -> bool:
        """Whether the search was complete (no budget stopped it)."""
        return self.stats.complete


def write_candidates(directory: str | Path, cs: CandidateSet) -> Path:
    """Write the candidate directory; returns the manifest's path."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    for old in d.glob("candidate_*.pddl"):
        old.unlink()
    (d / INCOMPLETE).write_text(domain_to_pddl(cs.incomplete))
    entries = []
    for c in cs.candidates:
        (d / c.file).write_text(domain_to_pddl(c.domain))
        entries.append(
            {
                "domain": c.file,
                "weight": c.weight,
                "support": c.support,
                "cost": c.cost,
                "new_predicates": [
                    {"name": p.name, "types": [a.types[0] for a in p.parameters]} for p in c.new_predicates
                ],
                "edits": [e.to_json() for e in c.edits],
                "init_facts": {t: [[str(a) for a in mu] for mu in mus] for t, mus in c.init_facts.items()},
                "diff": c.diff,
                "failed_traces": c.failed_traces,
            }
        )
    manifest = {
        "concretize_version": __version__,
        "incomplete": INCOMPLETE,
        "traces": cs.traces,
        "settings": cs.settings.to_json(),
        "candidates": entries,
        "stats": cs.stats.to_json(cs.settings),
    }
    path = d / MANIFEST
    path.write_text(json.dumps(manifest, indent=2) + "\n")
    return path


_ATOM = re.compile(r"^\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)$")


def _atom(text: str, file: str) -> Atom:
    m = _ATOM.match(text.strip().lower())
    if not m:
        raise InputError(f"cannot read '{text}' as a ground atom", file=file)
    return Atom(m.group(1), tuple(m.group(2).split()))


def read_candidates(directory: str | Path) -> CandidateSet:
    """Read and check a candidate directory written by `concretize learn`."""
    d = Path(directory)
    path = d / MANIFEST
    if not d.is_dir():
        raise InputError("not a candidate directory", file=str(d))
    if not path.exists():
        raise InputError("no manifest.json: not a candidate directory written by `concretize learn`", file=str(d))
    try:
        manifest = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"invalid JSON: {exc.msg}", file=str(path), line=exc.lineno) from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("candidates"), list):
        raise InputError("the manifest has no 'candidates' list", file=str(path))
    incomplete = parse_domain(d / manifest.get("incomplete", INCOMPLETE))
    candidates = []
    for i, entry in enumerate(manifest["candidates"], start=1):
        where = f"candidate {i}"
        try:
            file = entry["domain"]
            weight = float(entry["weight"])
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{where} lacks a 'domain' file name or a numeric 'weight'", file=str(path)) from None
        if weight < 0:
            raise InputError(f"{where} has a negative weight {weight:g}", file=str(path))
        domain = parse_domain(d / file)
        names = {p["name"] for p in entry.get("new_predicates", [])}
        missing = sorted(n for n in names if not domain.has_predicate(n))
        if missing:
            raise InputError(f"{where}: new predicate(s) {', '.join(missing)} not declared in {file}", file=str(path))
        new_preds = tuple(domain.predicate(n) for n in sorted(names))
        for p in incomplete.predicates:
            if not domain.has_predicate(p.name):
                raise InputError(f"{file} is not an extension of the incomplete model (lacks {p.name})", file=str(d))
        init_facts = {
            t: [tuple(_atom(a, str(path)) for a in mu) for mu in mus] for t, mus in entry.get("init_facts", {}).items()
        }
        candidates.append(
            Candidate(
                domain=domain,
                weight=weight,
                new_predicates=new_preds,
                cost=int(entry.get("cost", 0)),
                edits=_edits(entry, where, str(path)),
                init_facts=init_facts,
                diff=list(entry.get("diff", [])),
                failed_traces=list(entry.get("failed_traces", [])),
                file=file,
                support=int(entry.get("support", 0)),
            )
        )
    total = sum(c.weight for c in candidates)
    if candidates and total <= 0:
        raise InputError("the candidate weights sum to zero", file=str(path))
    for c in candidates:
        c.weight = c.weight / total
    try:
        stats = LearnStats.from_json(manifest.get("stats", {}))
        settings = LearnSettings.from_json(manifest.get("settings", {}))
    except (AttributeError, TypeError, ValueError):
        raise InputError("the manifest's 'stats' or 'settings' cannot be read", file=str(path)) from None
    return CandidateSet(incomplete, candidates, stats, settings, list(manifest.get("traces", [])))


def _edits(entry: dict, where: str, file: str) -> tuple[Edit, ...]:
    try:
        return tuple(Edit.from_json(e) for e in entry.get("edits", []))
    except (AttributeError, KeyError, TypeError):
        raise InputError(f"{where} has an edit without 'operator', 'list', 'predicate' and 'args'", file=file) from None
