"""The bench results file: one JSON record per finished (configuration, method) pair, appended.

Each record is appended as one line and forced to disk before the runner says it is
written, so a kill loses at most the line being written. Reading takes every line that is
a complete record and reports the others, with their line numbers:

- a last line cut short by a crash (it does not parse) is ignored; `concretize bench` removes
  it before it appends, so that the next record starts a line of its own (its pair runs again);
  a last line that parses but lacks its newline (written by an editor, say) is read like any
  other, and `bench` ends it with a newline before it appends;
- a torn line that an older runner appended a complete record onto is repaired: the
  complete record is read;
- a record that lacks a field Table 1 needs, or holds one of the wrong kind (each field is read
  with its type and range, as the schema of its kind of record declares it in `records`:
  counts are whole numbers at least 0, successes at most the tests, `n_removed` the length of
  `removed`, a domain one the report knows, the entries of `per_test`, `picks` and the curves
  field by field), is rejected (`report` leaves it out with
  a warning, `bench` runs its pair again).

Several files (the shards of a suite, run as separate jobs) are read as one by
`merge_results`: one record per pair, a conflict between two finished records of the
same pair an error.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from concretize.errors import InputError, OutputError
from concretize.evaluation import SUITE_METHODS, TEACH
from concretize.evaluation.records import OPTIONAL, REQUIRED, STATUSES, TEACHING_REQUIRED
from concretize.outputs import OutputFile, PathLike, prepare_file

SUCCESSES = ("plan_success", "default_success", "safe_success")


@dataclass
class Results:
    """The records of a results file and what was wrong with its other lines (`FILE:LINE: message`)."""

    records: list[dict] = field(default_factory=list)
    where: list[str] = field(default_factory=list)  # `FILE:LINE` of each record
    problems: list[str] = field(default_factory=list)
    torn_end: str | None = None  # a last line that does not parse: a write that was cut short
    unended: bool = False  # the last line is a record (or a line) without its final newline
    foreign: int | None = None  # the first line that is no record at all: not a results file


def record_problem(record) -> str | None:
    """Why `record` is not a complete results record, or None (every field it holds read with its kind)."""
    if not isinstance(record, dict):
        return "not a JSON object"
    for key, allowed in (("config", None), ("method", SUITE_METHODS), ("status", STATUSES)):
        value = record.get(key)
        if not isinstance(value, str) or not value or (allowed and value not in allowed):
            return f"'{key}' is missing or not one of {', '.join(allowed)}" if allowed else f"'{key}' is missing"
    required = (TEACHING_REQUIRED if record["method"] == TEACH else REQUIRED)[record["status"]]
    missing = [k for k in required if k not in record]
    if missing:
        return f"the record (status '{record['status']}') lacks {', '.join(missing)}"
    for key, spec in (*required.items(), *((k, v) for k, v in OPTIONAL.items() if k not in required)):
        if key in record and (why := spec.problem(record[key])):
            return f"'{key}' has the wrong type ({json.dumps(record[key])[:30]}; expected {why})"
    if "removed" in record and "n_removed" in record and record["n_removed"] != len(record["removed"]):
        return f"'n_removed' is {record['n_removed']} but 'removed' names {len(record['removed'])} predicate(s)"
    present = [k for k in SUCCESSES if k in record]
    if present and "tests" not in record:
        return "it has plan figures but no 'tests'"
    for k in present:
        if record[k] > record["tests"]:
            return f"'{k}' is {record[k]}, more than its {record['tests']} test(s)"
    if "safe_success" in record and "per_test" not in record:
        return "it has safe plan figures but no 'per_test'"
    return None


def _parse(line: str):
    try:
        return json.loads(line)
    except ValueError:
        return None


def _repaired(line: str) -> dict | None:
    """The complete record at the end of a line that begins with a torn one, if there is one."""
    start = line.find('{"', 1)
    while start > 0:
        record = _parse(line[start:])
        if record_problem(record) is None:
            return record
        start = line.find('{"', start + 1)
    return None


def load_results(path: PathLike) -> Results:
    """Every complete record of the results file, and the problems of its other lines."""
    p = Path(path)
    out = Results()
    if not p.exists():
        return out
    try:
        if not (p.is_file() or p.is_dir()):
            raise OSError(0, "not a regular file")
        text = p.read_bytes().decode("utf-8", errors="replace")
    except OSError as exc:
        raise OutputError(f"cannot read: {exc.strerror}", file=str(p)) from None
    lines = text.split("\n")
    last = lines.pop()  # "" when the file ends with a newline
    if last.strip() and _parse(last) is not None:  # complete, only its newline is missing: a line like the others
        lines.append(last)
        out.unended, last = True, ""
    for number, line in enumerate(lines, start=1):
        where = f"{p}:{number}"
        if not line.strip():
            continue
        record = _parse(line)
        if not (isinstance(record, dict) and "config" in record and "method" in record):
            repaired = _repaired(line)
            if repaired is None:
                out.foreign = out.foreign or number
                out.problems.append(f"{where}: not a record of `concretize bench`; ignored")
            else:
                out.problems.append(f"{where}: a record cut short by a crash, then a complete one: that one is read")
                out.records.append(repaired)
                out.where.append(where)
            continue
        why = record_problem(record)
        if why is None:
            out.records.append(record)
            out.where.append(where)
        else:
            out.problems.append(f"{where}: {why}; the record is rejected")
    if last.strip():
        out.torn_end = last
        out.problems.append(f"{p}:{len(lines) + 1}: a record cut short (a write that was interrupted); ignored")
    return out


def results_files(paths: PathLike | Sequence[PathLike]) -> list[Path]:
    """The results files named: each file as given, each directory's `*.jsonl` files in name order."""
    files: list[Path] = []
    for given in [paths] if isinstance(paths, str | os.PathLike) else paths:
        p = Path(given)
        if p.is_dir():
            inside = sorted(f for f in p.glob("*.jsonl") if f.is_file() and not f.name.startswith("."))
            if not inside:
                raise InputError("a directory without results files (*.jsonl)", file=str(p))
            files += inside
        elif p.is_file():
            files.append(p)
        elif p.exists():  # a FIFO, a device, a socket: refused for what it is, not as missing
            raise InputError("neither a results file nor a directory (a FIFO, a device or a socket)", file=str(p))
        else:
            raise InputError("no such results file or directory", file=str(p))
    return files


def merge_results(paths: PathLike | Sequence[PathLike]) -> Results:
    """The records of several results files (shards of one suite, say) as one set: one record per pair.

    The same record found twice (a file given twice, a shard copied) counts once; a pair's
    error record gives way to a finished record of it (the pair ran again); a record of a pair
    run again under other conditions (`Suite.conditions`: another suite, time limit, ...) gives
    way to the later one, with a warning among the problems; two finished records of one pair
    under the same conditions that differ in anything are a conflict, an InputError naming both
    lines and the fields they differ in.
    """
    merged = Results()
    chosen: dict[tuple[str, str], int] = {}  # pair -> index in merged.records
    for path in results_files(paths):
        found = load_results(path)
        merged.problems += found.problems
        for record, where in zip(found.records, found.where, strict=True):
            key = (record["config"], record["method"])
            if key not in chosen:
                chosen[key] = len(merged.records)
                merged.records.append(record)
                merged.where.append(where)
                continue
            i = chosen[key]
            kept = merged.records[i]
            other = _other_conditions(kept, record)
            if other:
                merged.problems.append(
                    f"{merged.where[i]}: {key[0]} {key[1]} ran again under other conditions at {where} ({other}); "
                    "the later record is used"
                )
                merged.records[i], merged.where[i] = record, where
                continue
            finished = kept["status"] != "error", record["status"] != "error"
            if record == kept or finished == (True, False):
                continue  # the same record again; an error after the pair finished
            if finished == (True, True):
                differ = sorted(k for k in kept.keys() | record.keys() if kept.get(k) != record.get(k))
                raise InputError(
                    f"conflicting records of {key[0]} {key[1]}: {merged.where[i]} and {where} differ in "
                    f"{', '.join(differ)} (the pair ran twice; keep one of the two)"
                )
            merged.records[i], merged.where[i] = record, where  # the pair ran again after an error
    return merged


def _other_conditions(a: dict, b: dict) -> str:
    """How the conditions two records of one pair ran under differ ("" when they do not, or are not known)."""
    ca, cb = a.get("conditions"), b.get("conditions")
    if isinstance(ca, dict) and isinstance(cb, dict):
        differ = sorted(k for k in ca.keys() | cb.keys() if ca.get(k) != cb.get(k))
        return ", ".join(f"{k} {json.dumps(ca.get(k))} then {json.dumps(cb.get(k))}" for k in differ)
    if a.get("suite") is not None and b.get("suite") is not None and a["suite"] != b["suite"]:
        return f"suite {a['suite']} then {b['suite']}"
    return ""


def read_results(path: PathLike) -> list[dict]:
    """The complete records of a results file (see `load_results` for the others)."""
    return load_results(path).records


def open_results(path: PathLike | OutputFile) -> tuple[OutputFile, Results]:
    """The results file, checked and locked for appending, and what it holds.

    A file with a line that is no record of `concretize bench` is refused. A last line cut
    short by a crash is removed (its pair has no record and runs again), so that the next
    record starts a line of its own.
    """
    out = prepare_file(path)
    try:
        if out.special:
            raise OutputError(
                "is not a regular file; --results must be a file that a later run can read back", file=out.shown
            )
        found = load_results(out.path)
        if found.foreign is not None:
            raise OutputError(
                f"is not a results file of `concretize bench` (line {found.foreign} is not a record); "
                "choose another --results",
                file=out.shown,
            )
        if found.torn_end is not None:
            _drop_torn_end(out)
        elif found.unended:
            out.append("\n")  # the last record stays, the next one starts a line of its own
    except BaseException:
        out.release()
        raise
    return out, found


def _drop_torn_end(out: OutputFile) -> None:
    """Cut the file after its last newline (we hold its lock)."""
    try:
        data = out.path.read_bytes()
        out.truncate(data.rfind(b"\n") + 1)
    except OSError as exc:
        raise OutputError(f"cannot write: {exc.strerror}", file=out.shown) from None


def append_record(path: PathLike | OutputFile, record: dict) -> None:
    """Append one record as a line and force it to disk (a path is opened, appended to and released)."""
    line = json.dumps(record, sort_keys=True, allow_nan=False) + "\n"
    if isinstance(path, OutputFile):
        path.append(line)
        return
    out, _ = open_results(path)
    try:
        out.append(line)
    finally:
        out.release()
