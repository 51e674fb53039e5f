"""The weighted candidate set on disk: one PDDL domain per candidate and a manifest.

    DIR/incomplete.pddl     the incomplete model M~ the search started from
    DIR/candidate_NN.pddl   each candidate model (M~ plus new predicates and edits)
    DIR/manifest.json       weights, edits, completions, diffs and search statistics

`manifest.json` holds `candidates` (each: `domain`, `weight`, `support` (the number
of (trace, mu) pairs it passes under, the weight before normalising), `cost`,
`new_predicates`, `edits`, `init_facts` (per trace, the minimal completions mu
under which it passes), `diff`, `failed_traces`), `stats` (see learning.py),
`settings` and `traces`.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

from concretize import __version__
from concretize.errors import InputError
from concretize.learning.search import LearnResult
from concretize.strips.model import Atom, Domain, PredicateDef
from concretize.strips.pddl_io import domain_to_pddl, parse_domain

MANIFEST = "manifest.json"
INCOMPLETE = "incomplete.pddl"


@dataclass
class StoredCandidate:
    """One candidate model as the robust planner needs it."""

    domain: Domain
    weight: float
    new_predicates: tuple[PredicateDef, ...]
    cost: int = 0
    edits: list[dict] = field(default_factory=list)
    init_facts: dict[str, list[tuple[Atom, ...]]] = field(default_factory=dict)
    diff: list[str] = field(default_factory=list)
    failed_traces: list[str] = field(default_factory=list)
    file: str = ""
    support: int = 0  # (trace, mu) pairs passed: the exact weight before normalising (0: unknown)


@dataclass
class CandidateSet:
    """The weighted candidate models, the incomplete model and how they were found."""

    incomplete: Domain
    candidates: list[StoredCandidate]
    stats: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    traces: list[str] = field(default_factory=list)

    @property
    def init_facts_bound(self) -> int:
        return int(self.settings.get("init_facts", 0))

    @property
    def complete(self) -> bool:
        return bool(self.stats.get("complete", True))


def from_result(result: LearnResult, trace_names: list[str]) -> CandidateSet:
    """The candidate set of a learning run."""
    stored = []
    width = max(2, len(str(len(result.candidates))))
    for i, c in enumerate(result.candidates, start=1):
        stored.append(
            StoredCandidate(
                domain=c.model.domain,
                weight=c.weight,
                new_predicates=tuple(c.model.predicate_defs),
                cost=c.model.cost,
                edits=[
                    {"operator": op, "list": part, "predicate": atom.predicate, "args": list(atom.args)}
                    for op, part, atom in c.model.edit_atoms()
                ],
                init_facts=c.init_facts,
                diff=c.model.diff(),
                failed_traces=list(c.failed_traces),
                file=f"candidate_{i:0{width}d}.pddl",
                support=c.support,
            )
        )
    settings = {k: v for k, v in vars(result.settings).items()}
    return CandidateSet(result.incomplete, stored, result.stats, settings, trace_names)


def write_candidates(directory: str | Path, cs: CandidateSet) -> Path:
    """Write the candidate directory; returns the manifest's path."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    for old in d.glob("candidate_*.pddl"):
        old.unlink()
    (d / INCOMPLETE).write_text(domain_to_pddl(cs.incomplete))
    width = max(2, len(str(len(cs.candidates))))
    entries = []
    for i, c in enumerate(cs.candidates, start=1):
        c.file = c.file or f"candidate_{i:0{width}d}.pddl"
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
                "edits": c.edits,
                "init_facts": {t: [[str(a) for a in mu] for mu in mus] for t, mus in c.init_facts.items()},
                "diff": c.diff,
                "failed_traces": c.failed_traces,
            }
        )
    manifest = {
        "concretize_version": __version__,
        "incomplete": INCOMPLETE,
        "traces": cs.traces,
        "settings": cs.settings,
        "candidates": entries,
        "stats": cs.stats,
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
            StoredCandidate(
                domain=domain,
                weight=weight,
                new_predicates=new_preds,
                cost=int(entry.get("cost", 0)),
                edits=list(entry.get("edits", [])),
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
    return CandidateSet(
        incomplete,
        candidates,
        manifest.get("stats", {}),
        manifest.get("settings", {}),
        list(manifest.get("traces", [])),
    )
