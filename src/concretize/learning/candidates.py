"""The weighted candidate set: what learning returns and robust planning reads, in memory and on disk.

    DIR/incomplete.pddl     the incomplete model M~ the search started from
    DIR/candidate_NN.pddl   each candidate model (M~ plus new predicates and edits)
    DIR/manifest.json       weights, edits, completions, diffs and search statistics

    DIR/safe_candidate_NN.pddl   its safe completion, where it adds unobserved edits or contexts

`manifest.json` holds `candidates` (each: `domain`, `weight`, `support` (the number
of (trace, mu) pairs it passes under, the weight before normalising), `cost`,
`new_predicates`, `edits`, `init_facts` (per trace, the minimal completions mu
under which it passes), `diff`, `failed_traces`, and `safe`: its safe completion
(learning/completion.py) as `domain` (a file, null when it equals the candidate),
`unobserved` (the edits on new predicates it adds), `contexts` (the literals of M~'s
predicates it requires), `diff`, `invariants` and `links`), `stats` (learning/stats.py),
`settings`, `traces`, and `sha256`: the digest of every file it names. The directory
is written whole by `concretize.outputs` (a kill leaves the old one or the new one), and
reading it checks every digest and every field: a mismatch is an error naming the file.
"""

from __future__ import annotations

import json
import math
import re
import types
import typing
from dataclasses import dataclass, field, fields
from pathlib import Path

from concretize.errors import InputError
from concretize.learning.invariants import AtMostOne, Link
from concretize.learning.modelspace import CandidateModel
from concretize.learning.noise import Finding
from concretize.learning.settings import LearnSettings
from concretize.learning.stats import C3Stats, Iteration, LearnStats
from concretize.outputs import OutputDir, PathLike, prepare_dir, settle_input, sha256
from concretize.strips.model import Atom, Domain, Part, PredicateDef
from concretize.strips.pddl_io import domain_to_pddl, parse_domain_text, read_input
from concretize.version import __version__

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

    def __str__(self) -> str:
        return self.part.describe(self.operator, self.atom)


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
    safe: Domain | None = None  # its safe completion (learning/completion.py); None: not computed
    unobserved: tuple[Edit, ...] = ()  # the edits on new predicates the safe completion adds
    contexts: tuple[Edit, ...] = ()  # the literals of M~'s predicates it requires (learning/completion.py)
    link_contexts: tuple[Edit, ...] = ()  # its copies of an argument a consumer shared with its producer
    invariants: tuple[AtMostOne, ...] = ()  # what no state of the completion's runs broke
    links: tuple[Link, ...] = ()  # the causal links on its new predicates that the traces showed
    set_aside: list[str] = field(default_factory=list)  # the traces --drop-traces set aside for it
    excused: dict[str, list[tuple[int, ...]]] = field(default_factory=dict)  # trace -> steps left out (from 1),
    # aligned with init_facts[trace] (--unjustified)
    as_reached: list[str] = field(default_factory=list)  # traces judged by the M~ state they end in (--as-reached)
    reordered: dict[str, list[tuple[tuple[int, int], ...]]] = field(default_factory=dict)  # trace -> the step
    # numbers (from 1) exchanged in turn, aligned with init_facts[trace] (--reorder)

    @property
    def safe_file(self) -> str:
        """The file of its safe completion in the candidate directory ('' when it adds nothing)."""
        return f"safe_{self.file}" if self.unobserved or self.contexts or self.link_contexts else ""

    @property
    def untested(self) -> tuple[Edit, ...]:
        """Everything its safe completion adds: the unobserved edits, then the contexts."""
        return (*self.unobserved, *self.contexts)

    @classmethod
    def learned(
        cls,
        model: CandidateModel,
        weight: float,
        init_facts: dict[str, list[tuple[Atom, ...]]],
        failed_traces: list[str],
        support: int,
        set_aside: list[str] | None = None,
        excused: dict[str, list[tuple[int, ...]]] | None = None,
        as_reached: list[str] | None = None,
        reordered: dict[str, list[tuple[tuple[int, int], ...]]] | None = None,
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
            set_aside=set_aside or [],
            excused=excused or {},
            as_reached=as_reached or [],
            reordered=reordered or {},
        )


@dataclass
class CandidateSet:
    """The weighted candidate models, the incomplete model M~ and how they were found."""

    incomplete: Domain
    candidates: list[Candidate]
    stats: LearnStats = field(default_factory=LearnStats)
    settings: LearnSettings = field(default_factory=LearnSettings)
    traces: list[str] = field(default_factory=list)  # the names of the traces learned from
    demonstrated: list[str] | None = None  # the operators the traces use (None: not recorded)
    noise: list[Finding] = field(default_factory=list)  # what no model, or only a working one, explains (noise.py)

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


def write_candidates(
    directory: PathLike | OutputDir, cs: CandidateSet, force: bool = False, inputs: tuple[PathLike, ...] = ()
) -> Path:
    """Write the candidate directory whole (`directory` a path or a prepared output); returns the manifest's path."""
    out = prepare_dir(directory, "learn", inputs, force)
    files = {INCOMPLETE: domain_to_pddl(cs.incomplete)}
    entries = []
    for c in cs.candidates:
        files[c.file] = domain_to_pddl(c.domain)
        if c.safe_file and c.safe is not None:
            files[c.safe_file] = domain_to_pddl(c.safe)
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
                "set_aside": c.set_aside,
                "excused": {t: [list(e) for e in es] for t, es in c.excused.items()},
                **({"as_reached": c.as_reached} if c.as_reached else {}),
                **({"reordered": _reordered_json(c.reordered)} if c.reordered else {}),
                "safe": None
                if c.safe is None
                else {
                    "domain": c.safe_file or None,
                    "unobserved": [e.to_json() for e in c.unobserved],
                    "contexts": [e.to_json() for e in c.contexts],
                    "link_contexts": [e.to_json() for e in c.link_contexts],
                    "diff": [f"+ {e}" for e in (*c.untested, *c.link_contexts)],
                    "invariants": [i.to_json() for i in c.invariants],
                    "links": [link.to_json() for link in c.links],
                },
            }
        )
    manifest = {
        "concretize_version": __version__,
        "incomplete": INCOMPLETE,
        "traces": cs.traces,
        "demonstrated": cs.demonstrated,
        "noise": [f.to_json() for f in cs.noise],
        "settings": cs.settings.to_json(),
        "candidates": entries,
        "stats": cs.stats.to_json(cs.settings),
        "sha256": {name: sha256(text.encode("utf-8")) for name, text in files.items()},
    }
    files[MANIFEST] = json.dumps(manifest, indent=2, allow_nan=False) + "\n"
    return out.write(files) / MANIFEST


_ATOM = re.compile(r"^\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)$")


class _Manifest:
    """The fields of a manifest.json, each read with its type checked; errors name the file and the field."""

    def __init__(self, directory: Path) -> None:
        self.dir = directory
        self.path = directory / MANIFEST
        self.file = str(self.path)

    def error(self, message: str) -> InputError:
        return InputError(message, file=self.file)

    def get(self, obj: dict, key: str, kind, where: str, default=...):
        """`obj[key]`, which must be of `kind` (a type or a tuple, as for isinstance; never a bool for numbers)."""
        if key not in obj:
            if default is ...:
                raise self.error(f"{where} lacks '{key}'")
            return default
        value = obj[key]
        if not _is(value, kind):
            raise self.error(f"{where}: '{key}' must be {_kind_name(kind)}, got {json.dumps(value)[:40]}")
        return value

    def strings(self, obj: dict, key: str, where: str) -> list[str]:
        values = self.get(obj, key, list, where, [])
        if not all(isinstance(v, str) for v in values):
            raise self.error(f"{where}: '{key}' must be a list of strings")
        return values

    def file_text(self, name: str, digests: dict) -> str:
        """The text of a file the manifest names, checked against its digest."""
        if not isinstance(name, str) or name != Path(name).name or name in ("", ".", ".."):
            raise self.error(f"names the file {json.dumps(name)}, which is not a file name in the directory")
        if name not in digests:
            raise self.error(f"records no digest of {name}; write the directory again with `concretize learn`")
        path = self.dir / name
        if not path.exists():
            raise InputError("is missing (the manifest names it)", file=str(path))
        data = read_input(path, "a candidate's PDDL file")
        if sha256(data) != digests[name]:
            raise InputError(
                "does not match the digest in manifest.json: the candidate directory was changed or not "
                "completely written; write it again with `concretize learn`",
                file=str(path),
            )
        return data.decode("utf-8", errors="replace")

    def dataclass(self, cls, data: dict, where: str):
        """An instance of `cls` from `data`: known keys, each of its field's type; missing ones take the defaults."""
        hints = typing.get_type_hints(cls)
        names = {f.name for f in fields(cls)}
        for key, value in data.items():
            if key in names and not _fits(value, hints[key]):
                raise self.error(f"'{where}.{key}' cannot be {json.dumps(value)[:40]}")
        return {k: v for k, v in data.items() if k in names}


def _is(value, kind) -> bool:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if isinstance(value, bool) and bool not in kinds:
        return False
    if isinstance(value, float) and not math.isfinite(value):
        return False
    return isinstance(value, kinds)


def _kind_name(kind) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    names = {dict: "an object", list: "a list", str: "a string", int: "an integer", float: "a number"}
    return "a number" if float in kinds else " or ".join(names.get(k, "null") for k in kinds)


def _fits(value, hint) -> bool:
    """Whether a JSON value is of a dataclass field's type (int, float, str, bool, None, dict, list and unions)."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        return any(_fits(value, h) for h in typing.get_args(hint))
    if hint is type(None):
        return value is None
    if hint is float:
        return _is(value, (int, float))
    if hint in (int, str, bool):
        return _is(value, hint)
    if origin is dict:
        item = typing.get_args(hint)[1]
        return isinstance(value, dict) and all(_fits(v, item) for v in value.values())
    if origin is list:
        return isinstance(value, list)  # lists of records are read by their own class
    return True


def _atom(text, m: _Manifest, where: str) -> Atom:
    match = _ATOM.match(text.strip().lower()) if isinstance(text, str) else None
    if not match:
        raise m.error(f"{where}: cannot read {json.dumps(text)[:40]} as a ground atom")
    return Atom(match.group(1), tuple(match.group(2).split()))


def read_candidates(directory: str | Path) -> CandidateSet:
    """Read and check a candidate directory written by `concretize learn`."""
    d = Path(directory)
    if not d.is_dir():
        raise InputError("not a candidate directory", file=str(d))
    settle_input(d)  # not half of a result whose write was stopped (before its files are listed)
    m = _Manifest(d)
    if not m.path.exists():
        raise InputError("no manifest.json: not a candidate directory written by `concretize learn`", file=str(d))
    try:
        manifest = json.loads(read_input(m.path, "a manifest (JSON)"))
    except json.JSONDecodeError as exc:
        raise InputError(f"invalid JSON: {exc.msg}", file=m.file, line=exc.lineno) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise m.error(f"cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    if not isinstance(manifest, dict):
        raise m.error("the manifest must be a JSON object")
    entries = m.get(manifest, "candidates", list, "the manifest")
    digests = m.get(manifest, "sha256", dict, "the manifest", None)
    if digests is None:
        raise m.error("records no file digests ('sha256'); write the directory again with `concretize learn`")
    incomplete_file = m.get(manifest, "incomplete", str, "the manifest", INCOMPLETE)
    incomplete = parse_domain_text(m.file_text(incomplete_file, digests), str(d / incomplete_file))
    candidates = [_candidate(entry, i, m, digests, incomplete) for i, entry in enumerate(entries, start=1)]
    first: dict[str, int] = {}
    for i, c in enumerate(candidates, start=1):
        if c.file in first:
            raise m.error(f"candidates {first[c.file]} and {i} both name {c.file}: each has a file of its own")
        first[c.file] = i
    # Normalised through the largest weight, so that weights near the float range do not sum to infinity.
    largest = max((c.weight for c in candidates), default=1.0)
    scaled = [c.weight / largest for c in candidates]
    total = math.fsum(scaled)
    for c, w in zip(candidates, scaled, strict=True):
        c.weight = w / total
    stats = m.get(manifest, "stats", dict, "the manifest", {})
    settings = m.get(manifest, "settings", dict, "the manifest", {})
    iterations = m.get(stats, "iterations", list, "stats", [])
    if not all(isinstance(it, dict) for it in iterations):
        raise m.error("'stats.iterations' must be a list of objects")
    c3 = m.get(stats, "c3", dict, "stats", {})
    try:
        learn_stats = LearnStats(**m.dataclass(LearnStats, stats, "stats"))
        learn_stats.iterations = [Iteration(**m.dataclass(Iteration, it, "stats.iterations")) for it in iterations]
        learn_stats.c3 = C3Stats(**m.dataclass(C3Stats, c3, "stats.c3"))
        learn_settings = LearnSettings(**m.dataclass(LearnSettings, settings, "settings"))
    except TypeError as exc:
        raise m.error(f"the manifest's 'stats' or 'settings' cannot be read ({exc})") from None
    try:
        learn_settings.check()
    except InputError as exc:
        raise m.error(f"'settings': {exc.message}") from None
    traces = m.strings(manifest, "traces", "the manifest")
    demonstrated = None
    if manifest.get("demonstrated") is not None:
        demonstrated = m.strings(manifest, "demonstrated", "the manifest")
    noise = [_finding(f, m) for f in m.get(manifest, "noise", list, "the manifest", [])]
    return CandidateSet(incomplete, candidates, learn_stats, learn_settings, traces, demonstrated, noise)


def _finding(entry, m: _Manifest) -> Finding:
    """A finding of noise.py, as the manifest lists it under 'noise'."""
    where = "a finding of 'noise'"
    if not isinstance(entry, dict):
        raise m.error(f"{where} must be an object")
    steps = m.get(entry, "steps", list, where)
    if not all(isinstance(i, int) and not isinstance(i, bool) for i in steps):
        raise m.error(f"{where}: 'steps' must be a list of step numbers")
    return Finding(m.get(entry, "trace", str, where), m.get(entry, "kind", str, where), tuple(steps),
                   m.get(entry, "proven", bool, where), m.get(entry, "why", str, where))  # fmt: skip


def _candidate(entry, i: int, m: _Manifest, digests: dict, incomplete: Domain) -> Candidate:
    """Candidate `i` of the manifest, its domain read and checked against the manifest and M~."""
    where = f"candidate {i}"
    if not isinstance(entry, dict):
        raise m.error(f"{where} must be an object")
    file = m.get(entry, "domain", str, where)
    weight = m.get(entry, "weight", (int, float), where)
    try:
        weight = float(weight)
    except OverflowError:
        raise m.error(f"{where}: 'weight' {str(weight)[:12]}... ({len(str(weight))} digits) is too large") from None
    if not weight > 0:
        raise m.error(f"{where}: 'weight' must be positive (the candidate's support), got {weight:g}")
    support = m.get(entry, "support", int, where, 0)
    if support < 0:
        raise m.error(f"{where}: 'support' must be at least 0 (the (trace, mu) pairs it passes under), got {support}")
    domain = parse_domain_text(m.file_text(file, digests), str(m.dir / file))
    names = []
    for p in m.get(entry, "new_predicates", list, where, []):
        if not isinstance(p, dict):
            raise m.error(f"{where}: each of 'new_predicates' must be an object")
        names.append(m.get(p, "name", str, f"{where}: a new predicate"))
    missing = sorted(n for n in names if not domain.has_predicate(n))
    if missing:
        raise m.error(f"{where}: new predicate(s) {', '.join(missing)} not declared in {file}")
    known = sorted({n for n in names if incomplete.has_predicate(n)})
    if known:
        raise m.error(
            f"{where}: 'new_predicates' lists {', '.join(known)}, a predicate of the incomplete model, not a new one"
        )
    for p in incomplete.predicates:
        if not domain.has_predicate(p.name):
            raise InputError(f"is not an extension of the incomplete model (lacks {p.name})", file=str(m.dir / file))
    init_facts = {}
    for trace, mus in m.get(entry, "init_facts", dict, where, {}).items():
        if not isinstance(mus, list) or not all(isinstance(mu, list) for mu in mus):
            raise m.error(f"{where}: 'init_facts' of trace {trace} must be a list of lists of atoms")
        init_facts[trace] = [tuple(_atom(a, m, f"{where}: init_facts") for a in mu) for mu in mus]
    safe, unobserved, contexts, linked, invariants, links = _safe(entry, where, m, digests, domain, file)
    return Candidate(
        domain=domain,
        weight=weight,
        new_predicates=tuple(domain.predicate(n) for n in sorted(set(names))),
        cost=m.get(entry, "cost", int, where, 0),
        edits=_edits(m.get(entry, "edits", list, where, []), where, m),
        init_facts=init_facts,
        diff=m.strings(entry, "diff", where),
        failed_traces=m.strings(entry, "failed_traces", where),
        set_aside=m.strings(entry, "set_aside", where),
        excused=_excused(m.get(entry, "excused", dict, where, {}), where, m),
        as_reached=m.strings(entry, "as_reached", where),
        reordered=_reordered(m.get(entry, "reordered", dict, where, {}), where, m),
        file=file,
        support=support,
        safe=safe,
        unobserved=unobserved,
        contexts=contexts,
        link_contexts=linked,
        invariants=invariants,
        links=links,
    )


def _safe(entry: dict, where: str, m: _Manifest, digests: dict, domain: Domain, file: str):
    """A candidate's safe completion from the manifest: (its domain or None, the unobserved edits, the contexts,
    the link contexts, the invariants, the links)."""
    safe = m.get(entry, "safe", (dict, type(None)), where, None)
    if safe is None:
        return None, (), (), (), (), ()
    unobserved = _edits(m.get(safe, "unobserved", list, f"{where}: 'safe'", []), f"{where}: 'safe'", m)
    contexts = _edits(m.get(safe, "contexts", list, f"{where}: 'safe'", []), f"{where}: 'safe'", m)
    linked = _edits(m.get(safe, "link_contexts", list, f"{where}: 'safe'", []), f"{where}: 'safe'", m)
    invariants = m.get(safe, "invariants", list, f"{where}: 'safe'", [])
    try:
        links = tuple(Link.from_json(e) for e in m.get(safe, "links", list, f"{where}: 'safe'", []))
    except (TypeError, ValueError):
        raise m.error(f"{where}: each of 'safe.links' must be [producer, consumer, predicate, pairs]") from None
    name = m.get(safe, "domain", (str, type(None)), f"{where}: 'safe'", None)
    if name is None:
        if unobserved or contexts or linked:
            raise m.error(f"{where}: 'safe' lists unobserved edits or contexts but names no completion file")
        return domain, (), (), (), _invariants(invariants, where, m, domain), links
    completion = parse_domain_text(m.file_text(name, digests), str(m.dir / name))
    copies = {e.atom.predicate for e in linked}
    if {p.name for p in completion.predicates} != {p.name for p in domain.predicates} | copies:
        raise InputError(
            f"is not a completion of {file}: its predicates are not the candidate's and its link contexts'",
            file=str(m.dir / name),
        )
    return completion, unobserved, contexts, linked, _invariants(invariants, where, m, completion), links


def _invariants(entries: list, where: str, m: _Manifest, domain: Domain) -> tuple[AtMostOne, ...]:
    """The completion's invariants, each naming a declared predicate and one of its arguments (or none)."""
    result = []
    for e in entries:
        try:
            inv = AtMostOne.from_json(e)
        except (KeyError, TypeError):
            raise m.error(f"{where}: each of 'safe.invariants' needs 'predicate' and 'per'") from None
        arity = domain.predicate(inv.predicate).arity if domain.has_predicate(inv.predicate) else None
        if arity is None or not (inv.per is None or (isinstance(inv.per, int) and 0 <= inv.per < arity)):
            raise m.error(f"{where}: the invariant {json.dumps(e)[:60]} names no predicate argument of the candidate")
        result.append(inv)
    return tuple(result)


def _edits(entries: list, where: str, m: _Manifest) -> tuple[Edit, ...]:
    try:
        return tuple(Edit.from_json(e) for e in entries)
    except (AttributeError, KeyError, TypeError):
        raise m.error(f"{where} has an edit without 'operator', 'list', 'predicate' and 'args'") from None


def _excused(entries: dict, where: str, m: _Manifest) -> dict[str, list[tuple[int, ...]]]:
    """A candidate's excused steps: trace -> lists of step numbers (from 1)."""
    out = {}
    for trace, lists in entries.items():
        if not isinstance(lists, list) or not all(
            isinstance(e, list) and all(isinstance(i, int) and not isinstance(i, bool) and i >= 1 for i in e)
            for e in lists
        ):
            raise m.error(f"{where}: 'excused' of trace {trace} must be a list of lists of step numbers")
        out[trace] = [tuple(e) for e in lists]
    return out


def _reordered_json(reordered: dict[str, list[tuple[tuple[int, int], ...]]]) -> dict[str, list[list[list[int]]]]:
    return {t: [[list(x) for x in r] for r in rs] for t, rs in reordered.items()}


def _reordered(entries: dict, where: str, m: _Manifest) -> dict[str, list[tuple[tuple[int, int], ...]]]:
    """A candidate's reorderings: trace -> lists of exchanges [k, j] of step numbers (from 1, k < j)."""
    out = {}
    for trace, lists in entries.items():
        if not isinstance(lists, list) or not all(
            isinstance(r, list) and all(_exchange(x) for x in r) for r in lists
        ):
            raise m.error(f"{where}: 'reordered' of trace {trace} must be a list of lists of exchanges [k, j] (k < j)")
        out[trace] = [tuple((x[0], x[1]) for x in r) for r in lists]
    return out


def _exchange(x) -> bool:
    """Whether `x` is an exchange of two step numbers [k, j], 1 <= k < j."""
    ints = isinstance(x, list) and len(x) == 2 and all(isinstance(i, int) and not isinstance(i, bool) for i in x)
    return ints and 1 <= x[0] < x[1]
