"""Results written so that nothing is lost or half-written.

Every output of a command is *prepared* before the work that produces it, and *written*
when the work is done:

- Preparing checks the path: it is not an input and does not lie inside an input
  directory (nor, for a directory, contain an input), it is not a directory where a file
  is expected nor a file where a directory is, it is not a new file in /dev, /proc or /sys,
  its parent can be created and written, and its file system has space left. It then takes
  the output's locks: `.NAME.lock` beside it and, when NAME exists, NAME itself (so that a
  hard link or a bind mount of it, another name of the same file, is locked too), both
  advisory `flock`s that the kernel releases when the process ends, even by kill -9.
  A second run writing the same output stops at once with an error instead of mixing
  its result with the first one's. Holding the lock, it removes what killed writes of NAME
  left behind.
- Writing puts the result in a temporary sibling, `.NAME.tmp-PID-N`, forces it to disk
  and renames it into place: a file by rename(2), a directory by exchanging it with the
  old one (Linux `renameat2(RENAME_EXCHANGE)`). At every instant NAME is the old complete
  result or the new complete one. A replaced file keeps its mode (a 0600 plan stays 0600)
  and, where allowed, its owner; a file with other hard links is replaced by a new file
  (rename cannot keep them; a warning says that the other names keep the old content).
- A mount point (a tmpfs, a bind mount as `docker -v` makes) cannot be renamed: such a
  directory is written inside, each file by rename from a staging directory within it,
  so that every file is whole, but the directory is not swapped at once (a warning says
  so, and a marker records the write until it is done); such a file is rewritten in place.
- Results made of several outputs (a plan and its report, a picture's PNG and GIF, `run`'s
  candidates and plan) are *committed* together: every part is staged, a journal naming
  the parts is written beside each, then the parts are renamed. A kill among the renames is
  finished (rolled forward) by the next run that prepares any of the parts.

An output directory carries `.concretize.json`: the command that wrote it and the SHA-256
of each of its files. A non-empty directory without it, or holding a file it does not list
or one that changed since, was not written by concretize and is never replaced; one that
was is replaced only when asked (`force`, the command line's `--force`).

Setting `CONCRETIZE_TEST_KILL_AT=N` makes the process SIGKILL itself at the N-th step of
its writes (tests/test_outputs.py kills a writer at every step this way).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import hashlib
import itertools
import json
import os
import shutil
import signal
import stat
import sys
import time
import warnings
from collections.abc import Iterable, Mapping
from functools import cache
from pathlib import Path

from concretize.errors import InputError, OutputError, OutputWarning
from concretize.version import __version__

MARKER = ".concretize.json"
MIN_FREE_BYTES = 1 << 20  # an output's file system needs at least this much space when it is prepared
KILL_AT = "CONCRETIZE_TEST_KILL_AT"
PSEUDO = (Path("/dev"), Path("/proc"), Path("/sys"))  # where a new output file is never created
BUSY = (errno.EBUSY, errno.EXDEV)  # what rename(2) says of a mount point
BUSY_WAITS = 40  # 50 ms waits for a live run committing a unit that a reader or writer needs

Data = str | bytes
PathLike = str | os.PathLike

_step_counter = itertools.count(1)
_held: set[_Output] = set()


def kill_at() -> int | None:
    """The step `CONCRETIZE_TEST_KILL_AT` names, or None; an error for a value that is not a step number."""
    at = os.environ.get(KILL_AT, "").strip()
    if not at:
        return None
    if not (at.isascii() and at.isdigit()):
        raise OutputError(f"{KILL_AT} must be a step number (a whole number), got {at!r}")
    return int(at)


def _step() -> None:
    """A point between two file-system operations of a write (the kill tests stop the process here)."""
    at = os.environ.get(KILL_AT)
    if at and next(_step_counter) == kill_at():
        os.kill(os.getpid(), signal.SIGKILL)


def sha256(data: bytes) -> str:
    """The hex SHA-256 digest that manifests and markers record."""
    return hashlib.sha256(data).hexdigest()


def _bytes(data: Data) -> bytes:
    return data.encode("utf-8") if isinstance(data, str) else data


def release_all() -> None:
    """Release every output still prepared (the command line calls it when a command ends)."""
    for output in list(_held):
        output.release(force=True)


class _Output:
    """A prepared output: its checked, resolved path, its locks and, once staged, its new content."""

    def __init__(self, path: PathLike, inputs: Iterable[PathLike], directory: bool) -> None:
        self.shown = os.fspath(path)
        if not self.shown:
            raise OutputError("an output path is empty")
        if "\0" in self.shown:
            raise OutputError(f"the output path {self.shown!r} holds a NUL character, which no file name can")
        kill_at()  # a bad value is an error now, not after the work
        self._lock: tuple[int, Path] | None = None
        self._identity: int | None = None  # the fd of NAME itself, flocked
        self._swapped_in: list[int] = []  # the fds of the new results, flocked before they are renamed to NAME
        self.staged: Path | None = None
        self.ready = False  # staged (or, for a device or a mount point, its data held) and not yet in place
        self.deferred = False
        self.inside = False  # a mount point: written inside, file by file
        self.special = not directory and _is_special(path)
        if self.special:  # a device or a pipe (/dev/stdout, /dev/full): written directly, nothing to lock
            self.path = Path(path)
            return
        try:
            self._check(path, inputs, directory)
        except OSError as exc:  # a name too long, a component that is not a directory, no permission
            raise OutputError(f"cannot be used as an output: {exc.strerror or exc}", file=self.shown) from None
        self._lock = _lock(self.path, self.shown)
        _held.add(self)
        try:
            self._identity = _lock_identity(self.path, self.shown)
            _finish_unit(self.path, self.shown, own=self.path)
            if directory and self.path.is_dir():
                with contextlib.suppress(OSError):
                    _finish_inside(self.path)  # else replaced whole below: every file, old or new, is ours
            _remove_leftovers(self.path)
            self.inside = _is_mount_point(self.path)
        except BaseException:
            self.release()
            raise

    def _check(self, path: PathLike, inputs: Iterable[PathLike], directory: bool) -> None:
        self.path = Path(os.path.realpath(path))
        _check_place(self.path, self.shown, inputs, directory)
        if os.path.islink(path) and not os.path.exists(path) and _loops(path):
            raise OutputError("is a symbolic link that loops (too many levels of symbolic links)", self.shown)
        if os.path.islink(path) and not os.path.isdir(self.path.parent):
            raise OutputError(f"is a dangling symbolic link to {self.path}, whose directory does not exist", self.shown)
        _check_space(next(p for p in self.path.parents if p.exists()), self.shown)
        _make_parent(self.path, self.shown)

    def release(self, force: bool = False) -> None:
        """Give up the output (its locks, and a staged result not committed); idempotent.

        A deferred output stays held until it is committed (or `force`d: the command ended)."""
        if self.deferred and not force:
            return
        self.ready = False
        if self.staged is not None:
            staged, self.staged = self.staged, None
            _remove(staged)
        if self._identity is not None:
            fd, self._identity = self._identity, None
            os.close(fd)
        while self._swapped_in:
            os.close(self._swapped_in.pop())
        if self._lock is not None:
            lock, self._lock = self._lock, None
            _unlock(*lock)
        _held.discard(self)

    def defer(self) -> _Output:
        """Make `write` only stage the result: `commit(..., deferred=True)` puts it in place with others."""
        self.deferred = True
        return self

    def _lock_new(self, new: Path) -> None:
        """Flock the new result before it is renamed to NAME, so that NAME's identity stays locked across
        the swap (a second writer reaching it by another name finds it locked until this output is released)."""
        try:
            fd = os.open(new, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
        except OSError:
            return
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            return
        self._swapped_in.append(fd)

    def _temp(self) -> Path:
        return self.path.with_name(f".{self.path.name}.tmp-{os.getpid()}-{next(_temp_counter)}")

    def _fail(self, exc: OSError) -> OutputError:
        return OutputError(f"cannot write: {exc.strerror or exc}", file=self.shown)

    def _install(self) -> None:
        raise NotImplementedError

    def _journal_entry(self) -> dict:
        raise NotImplementedError


_temp_counter = itertools.count(1)


class OutputFile(_Output):
    """A file output: written whole by rename, or appended to (the bench results file)."""

    def __init__(self, path: PathLike, inputs: Iterable[PathLike] = ()) -> None:
        super().__init__(path, inputs, directory=False)
        self._data = b""
        if self.inside:
            _warn(f"{self.shown}: is a mount point (a bind-mounted file), which cannot be replaced by rename: "
                  "it is rewritten in place, not atomically")  # fmt: skip

    def write(self, data: Data) -> Path:
        """Replace the file with `data`, atomically; releases the output. Returns the path as given.

        A deferred output is only staged (see `defer`)."""
        self.stage(data)
        if not self.deferred:
            commit(self)
        return Path(self.shown)

    def stage(self, data: Data) -> None:
        """Write `data` to the temporary sibling, on disk, with the mode of the file it replaces."""
        self._data = _bytes(data)
        self.ready = True
        if self.special or self.inside:
            self.staged = None
            return
        links = _links(self.path)
        if links > 1:  # appending keeps them (the results file); a replacement cannot
            _warn(f"{self.shown}: has {links - 1} other hard link(s); it is replaced by a new file with its mode, "
                  "and the other names keep the old content")  # fmt: skip
        temp = self._temp()
        try:
            _write_new(temp, self._data, _mode_of(self.path))
        except BaseException as exc:  # a full disk, or a third signal: no half-written temporary file stays
            _remove(temp)
            self.release()
            if isinstance(exc, OSError):
                raise self._fail(exc) from None
            raise
        if self.staged is not None:
            _remove(self.staged)
        self.staged = temp
        self.ready = True
        _step()

    def _install(self) -> None:
        if self.special:
            with open(self.path, "wb") as f:
                f.write(self._data)
            return
        if self.staged is not None:
            self._lock_new(self.staged)
            try:
                os.replace(self.staged, self.path)
                self.staged = None
                _step()
                _fsync_dir(self.path.parent)
                return
            except OSError as exc:
                if exc.errno not in BUSY:
                    raise
            _remove(self.staged)
            self.staged = None
            _warn(f"{self.shown}: cannot be replaced by rename (a mount point): rewritten in place, not atomically")
        _rewrite_in_place(self.path, self._data)

    def truncate(self, size: int) -> None:
        """Cut the file to `size` bytes, on disk (the output stays prepared: the results file's torn end)."""
        try:
            os.truncate(self.path, size)
        except OSError as exc:
            raise self._fail(exc) from None

    def _journal_entry(self) -> dict:
        return {"kind": "file", "staged": os.fspath(self.staged), "target": os.fspath(self.path)}

    def append(self, data: Data) -> None:
        """Append `data` and force it to disk (the output stays prepared)."""
        try:
            with open(self.path, "ab") as f:
                f.write(_bytes(data))
                f.flush()
                os.fsync(f.fileno())
        except OSError as exc:
            raise self._fail(exc) from None


class OutputDir(_Output):
    """A directory output, written whole: every file of the result and the marker, swapped in at once."""

    def __init__(self, path: PathLike, command: str, inputs: Iterable[PathLike] = (), force: bool = False) -> None:
        self.command = command
        super().__init__(path, inputs, directory=True)
        try:
            kind, detail = _inspect(self.path, self.shown)
            if kind == "foreign":
                raise OutputError(
                    f"is not empty and {detail}; concretize replaces only its own results: "
                    "choose another output directory",
                    file=self.shown,
                )
            if kind == "ours" and not force:
                raise OutputError(
                    f"holds an earlier result of `{detail}`; pass --force to replace it, or choose another directory",
                    file=self.shown,
                )
        except BaseException:
            self.release()
            raise
        if self.inside:
            _warn(f"{self.shown}: is a mount point, which cannot be swapped whole: its files are replaced one by "
                  "one, each atomically (a kill leaves it marked incomplete)")  # fmt: skip

    def write(self, files: Mapping[str, Data], record: Mapping | None = None) -> Path:
        """Replace the directory with exactly `files` (flat names) and the marker; returns the path as given.

        `record`: more entries of the marker, what the command wants later commands to know
        (`read_marker` returns them). Releases the output (a deferred output is only staged)."""
        self.stage(files, record)
        if not self.deferred:
            commit(self)
        return Path(self.shown)

    def stage(self, files: Mapping[str, Data], record: Mapping | None = None) -> None:
        """Build the new directory in a staging directory (inside the output when it is a mount point)."""
        staging = self.path / f".{self.path.name}.tmp-{os.getpid()}-{next(_temp_counter)}" if self.inside else None
        staging = staging or self._temp()
        try:
            os.mkdir(staging, 0o700)
            _step()
            modes = _modes_in(self.path)
            digests = {}
            for name, data in files.items():
                if name != Path(name).name or name.startswith(".") or name in ("", MARKER):
                    raise ValueError(f"not a plain file name: {name!r}")
                data = _bytes(data)
                _write_new(staging / name, data, modes.get(name))
                digests[name] = sha256(data)
                _step()
            marker = {**(record or {}), "written_by": f"concretize {self.command}", "version": __version__}
            marker["sha256"] = digests
            _write_new(staging / MARKER, json.dumps(marker, indent=2, sort_keys=True).encode() + b"\n", None)
            os.chmod(staging, _mode_of(self.path, directory=True) or _default_mode(0o777))
            _fsync_dir(staging)
            _step()
        except BaseException as exc:
            _remove(staging)
            self.release()
            if isinstance(exc, OSError):
                raise self._fail(exc) from None
            raise
        if self.staged is not None:
            _remove(self.staged)
        self.staged = staging
        self.ready = True

    def _install(self) -> None:
        staging = self.staged
        assert staging is not None
        self._still_as_found(staging)
        if self.inside:
            self._install_inside(staging)
            return
        self._lock_new(staging)
        try:
            old = _swap_in(staging, self.path)
        except OSError as exc:
            if exc.errno not in BUSY:
                raise
            _warn(f"{self.shown}: cannot be swapped whole (a mount point): its files are replaced one by one, "
                  "each atomically")  # fmt: skip
            self._move_inside(staging)
            return
        self.staged = old  # the old result, now at the staging path: removed below (or by release)
        _step()
        _fsync_dir(self.path.parent)
        if old is not None:
            _remove(old)
            _step()
        self.staged = None

    def _move_inside(self, staging: Path) -> None:
        """The mount point found only by its rename: stage again inside it, then install file by file."""
        inner = self.path / f".{self.path.name}.tmp-{os.getpid()}-{next(_temp_counter)}"
        shutil.copytree(staging, inner, copy_function=shutil.copy2)
        _remove(staging)
        self.staged = inner
        self._install_inside(inner)

    def _install_inside(self, staging: Path) -> None:
        """Each file renamed from `staging` (inside the output) over its old self; the old files not in the
        new result removed; the marker last. Until then the marker is the union of old and new, marked
        incomplete (so that a kill leaves a directory concretize still knows as its own)."""
        new = json.loads((staging / MARKER).read_text(encoding="utf-8"))
        old = read_marker(self.path)
        interim = {**new, "incomplete": True, "replacing": {**old.get("replacing", {}), **old.get("sha256", {})}}
        _write_new(staging / ".interim", json.dumps(interim, indent=2, sort_keys=True).encode() + b"\n", None)
        os.rename(staging / ".interim", self.path / MARKER)
        _step()
        for name in new["sha256"]:
            os.rename(staging / name, self.path / name)
            _step()
        for name in set(old.get("sha256", {})) | set(old.get("replacing", {})):
            if name not in new["sha256"]:
                _remove(self.path / name)
        os.rename(staging / MARKER, self.path / MARKER)
        _step()
        os.rmdir(staging)
        self.staged = None
        _fsync_dir(self.path)

    def _journal_entry(self) -> dict:
        st = os.stat(self.staged)  # its identity: after the exchange the staging path holds the old directory
        return {"kind": "dir", "staged": os.fspath(self.staged), "target": os.fspath(self.path),
                "identity": [st.st_dev, st.st_ino]}  # fmt: skip

    def _still_as_found(self, staging: Path) -> None:
        """The directory changed while the work ran (a file of someone else's appeared): keep both, say where."""
        kind, detail = _inspect(self.path, self.shown, ignore=staging.name)
        if kind == "foreign":
            kept = self.path.with_name(f"{self.path.name}.new-{os.getpid()}")
            if self.inside:
                shutil.copytree(staging, kept)
                _remove(staging)
            else:
                os.rename(staging, kept)
            self.staged = None
            raise OutputError(
                f"changed while concretize ran and now {detail}; it is left as it is, and the new result is in {kept}",
                file=self.shown,
            )


def commit(*outputs: _Output, deferred: bool = False) -> None:
    """Put the staged results of `outputs` in place as one unit, and release them.

    Deferred outputs are left staged unless `deferred` is set (their owner commits them).
    With several parts, a journal beside each part names them all before the first rename,
    so that a kill among the renames is finished by the next run that prepares one of them."""
    parts = [o for o in outputs if o.ready and (deferred or not o.deferred)]
    if not parts:
        return
    journals: list[Path] = []
    installed = 0
    try:
        atomic = [o for o in parts if o.staged is not None and not o.inside]
        if len(atomic) > 1:
            text = json.dumps({"unit": [o._journal_entry() for o in atomic]}, indent=1).encode() + b"\n"
            for o in atomic:
                journal = o.path.with_name(f".{o.path.name}.unit")
                journals.append(journal)
                _write_new(journal, text, None, replace=True)
            for journal in journals:
                _fsync_dir(journal.parent)
            _step()
        for o in atomic + [o for o in parts if o not in atomic]:
            try:
                o._install()
            except OSError as exc:
                raise o._fail(exc) from None
            installed += 1
        for journal in journals:
            _remove(journal)
    except BaseException:
        if installed and journals:  # some parts are in place: the rest stays staged for the next run to finish
            for o in parts:
                o.staged = None
        else:
            for journal in journals:
                _remove(journal)
        raise
    finally:
        for o in parts:
            o.deferred = False
            o.release()


def _journal(path: Path) -> Path:
    return path.with_name(f".{path.name}.unit")


def _unit_entries(journal: Path) -> list:
    """The parts a journal names (FileNotFoundError when there is none; [] when it was torn before any rename)."""
    try:
        entries = json.loads(journal.read_text(encoding="utf-8"))["unit"]
    except FileNotFoundError:
        raise
    except (OSError, ValueError, KeyError, TypeError):
        return []
    return entries if isinstance(entries, list) else []


def _finish_unit(path: Path, shown: str, own: Path | None = None) -> None:
    """Finish the unit a killed run left half-renamed beside `path`, holding the lock of every part (`own`,
    if given, is locked already). A live run that holds a part is committing the unit: waited for a little
    (its renames take milliseconds), then `_Busy`."""
    journal = _journal(path)
    try:
        entries = _unit_entries(journal)
    except FileNotFoundError:
        return
    parts = {path}
    for entry in entries:
        with contextlib.suppress(KeyError, TypeError, ValueError):
            parts.add(Path(entry["target"]))
    locks: list[tuple[int, Path]] = []
    mine = {o.path for o in _held}  # parts this process prepared: their locks are held already
    try:
        for part in sorted(parts - {own} - mine):
            for attempt in itertools.count():
                try:
                    locks.append(_lock(part, shown if part == path else os.fspath(part)))
                    break
                except _Busy:
                    if not os.path.lexists(journal):
                        return  # the live run finished the unit
                    if attempt >= BUSY_WAITS:
                        raise
                    time.sleep(0.05)
        _recover(path)
    finally:
        for lock in locks:
            _unlock(*lock)


def _recover(path: Path) -> None:
    """Finish the unit a killed run left half-renamed (its journal beside `path`): roll it forward."""
    journal = _journal(path)
    try:
        entries = _unit_entries(journal)
    except FileNotFoundError:
        return
    for entry in entries if isinstance(entries, list) else []:
        with contextlib.suppress(OSError, KeyError, TypeError, ValueError):
            staged, target = Path(entry["staged"]), Path(entry["target"])
            if entry["kind"] == "file" and staged.is_file():
                os.replace(staged, target)
            elif entry["kind"] == "dir" and staged.is_dir():
                st = os.stat(staged)
                if [st.st_dev, st.st_ino] == entry["identity"]:  # the new result, not swapped in yet
                    old = _swap_in(staged, target)
                    if old is not None:
                        _remove(old)
            other = target.with_name(f".{target.name}.unit")
            if other != journal:
                _remove(other)
    _remove(journal)


def _finish_inside(path: Path) -> bool:
    """Finish a write inside a mount point that a kill stopped half-way (its marker says `incomplete`), from
    the staging directory inside it; the caller holds the lock. True when the directory is whole (now or
    already), False when it holds old and new files and its staging directory is gone."""
    marker = read_marker(path)
    if marker.get("incomplete") is not True:
        return True
    new = {k: v for k, v in marker.items() if k not in ("incomplete", "replacing")}
    digests = new.get("sha256")
    if not isinstance(digests, dict):
        return False
    for staging in sorted(path.glob(f".{path.name}.tmp-*")):
        if not staging.is_dir() or read_marker(staging) != new:
            continue
        for name, digest in digests.items():
            source, target = staging / name, path / name
            if source.is_file() and sha256(source.read_bytes()) == digest:
                os.rename(source, target)
                _step()
            elif not (target.is_file() and sha256(target.read_bytes()) == digest):
                return False
        for name in marker.get("replacing", {}):
            if name not in digests and isinstance(name, str) and name == Path(name).name:
                _remove(path / name)
        os.rename(staging / MARKER, path / MARKER)
        _step()
        _remove(staging)
        _fsync_dir(path)
        return True
    return False


_settled: dict[Path, tuple] = {}  # directories found whole, by their marker's identity (a marker is not reparsed)


def settle_input(source: PathLike) -> None:
    """Make sure the input `source` (a file, or a directory) is not part of a write that was stopped
    half-way: a unit of several files whose journal lies beside it or beside its directory, or a directory
    written inside a mount point and marked `incomplete`. Such a write is finished when no run holds it
    (as the next writer would); else an InputError says why it cannot be read as it is."""
    shown = os.fspath(source)
    try:
        path = Path(os.path.realpath(source))
    except (OSError, ValueError):
        return
    for target in (path, path.parent):
        if not os.path.lexists(_journal(target)):
            continue
        try:
            _finish_unit(target, shown)
        except _Busy:
            raise InputError(
                f"is being replaced by another concretize run, with the other files of its result, and that "
                f"run did not finish within {BUSY_WAITS * 0.05:g} s; read it when that run ends",
                file=shown,
            ) from None
        except (OutputError, OSError) as exc:
            why = exc.message if isinstance(exc, OutputError) else (exc.strerror or str(exc))
            raise InputError(
                f"is part of a result of several files whose replacement was stopped half-way "
                f"(journal {_journal(target)}), and it cannot be finished here ({why}): the next concretize run "
                "that writes it finishes it",
                file=shown,
            ) from None
    for directory in (path, path.parent):
        _settle_inside(directory, shown)


def _settle_inside(directory: Path, shown: str) -> None:
    try:
        st = os.stat(directory / MARKER)
    except OSError:
        return
    key = (st.st_dev, st.st_ino, st.st_mtime_ns, st.st_size)
    if _settled.get(directory) == key or not incomplete(directory) or directory in {o.path for o in _held}:
        _settled[directory] = key
        return
    lock = None
    try:
        lock = _lock(directory, shown)
        whole = _finish_inside(directory)
    except _Busy:
        raise InputError(
            f"lies in {directory}, which another concretize run is replacing file by file (a mount point); "
            "read it when that run ends",
            file=shown,
        ) from None
    except (OutputError, OSError):
        whole = False
    finally:
        if lock is not None:
            _unlock(*lock)
    if not whole:
        raise InputError(
            f"lies in {directory}, a result whose replacement file by file (a mount point) was stopped half-way: "
            f"it holds old and new files (its {MARKER} says incomplete), and it cannot be finished here; "
            "write it again (the same command with --force)",
            file=shown,
        )


def read_marker(directory: PathLike) -> dict:
    """The `.concretize.json` of a directory concretize wrote, or {} when it has none that can be read."""
    try:
        marker = json.loads((Path(directory) / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return marker if isinstance(marker, dict) else {}


def incomplete(directory: PathLike) -> bool:
    """Whether the directory is a result written inside a mount point whose write was stopped half-way."""
    return read_marker(directory).get("incomplete") is True


def prepare_file(path: PathLike | OutputFile, inputs: Iterable[PathLike] = ()) -> OutputFile:
    """A checked and locked file output (`path` as is when it is one already)."""
    return path if isinstance(path, OutputFile) else OutputFile(path, inputs)


def prepare_dir(
    path: PathLike | OutputDir, command: str, inputs: Iterable[PathLike] = (), force: bool = False
) -> OutputDir:
    """A checked and locked directory output for `concretize COMMAND` (`path` as is when it is one already)."""
    return path if isinstance(path, OutputDir) else OutputDir(path, command, inputs, force)


def write_scratch(path: PathLike, data: Data, executable: bool = False) -> None:
    """Write a file of a private scratch directory (a planner's input; `executable`: a program only its owner
    may run): no checks, no lock, no rename."""
    if executable:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
        with os.fdopen(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o700), "wb") as f:
            f.write(_bytes(data))
        return
    with open(path, "wb") as f:
        f.write(_bytes(data))


def remove_scratch(path: PathLike) -> None:
    """Remove a file of a private scratch directory, if it is there."""
    with contextlib.suppress(FileNotFoundError):
        os.unlink(path)


def _warn(message: str) -> None:
    warnings.warn(OutputWarning(message), stacklevel=3)


# --- checks --------------------------------------------------------------------------------


def _check_place(path: Path, shown: str, inputs: Iterable[PathLike], directory: bool) -> None:
    """Not an input, not inside an input directory, of the right kind if it exists, not new in /dev."""
    for given in inputs:
        if given is None:
            continue
        source = Path(os.path.realpath(given))
        if path == source:
            raise OutputError(f"is an input of this command ({os.fspath(given)}); choose another path", file=shown)
        with contextlib.suppress(OSError, ValueError):
            if os.path.samefile(path, source):  # a hard link (or a bind mount) of the input
                raise OutputError(
                    f"is the same file as the input {os.fspath(given)} (a hard link of it); choose another path",
                    file=shown,
                )
        if source in path.parents and source.is_dir():
            raise OutputError(
                f"lies inside the input directory {os.fspath(given)}; choose a path outside it", file=shown
            )
        if directory and path in source.parents:
            raise OutputError(
                f"contains the input {os.fspath(given)}; choose an output directory that holds no input", file=shown
            )
    if directory and path.exists() and not path.is_dir():
        raise OutputError("is a file; expected the path of a directory to write", file=shown)
    if not directory and path.is_dir():
        raise OutputError("is a directory; expected the path of a file to write", file=shown)
    for parent in path.parents:
        owner = read_marker(parent).get("written_by")
        if isinstance(owner, str):
            raise OutputError(
                f"lies inside {parent}, a result of `{owner}` that holds only what that command wrote "
                "(it could not be read or replaced as such any more); choose a path outside it",
                file=shown,
            )
    pseudo = next((p for p in PSEUDO if p in path.parents or p == path), None)
    if pseudo is not None:
        raise OutputError(
            f"lies in {pseudo}, where concretize creates no files (an existing device is written to as it is)",
            file=shown,
        )


def _make_parent(path: Path, shown: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        blocking = next(p for p in (path.parent, *path.parent.parents) if p.exists() and not p.is_dir())
        raise OutputError(f"cannot be created: {blocking} is a file, not a directory", file=shown) from None
    except OSError as exc:
        raise OutputError(f"cannot create its directory {path.parent}: {exc.strerror}", file=shown) from None


def _check_space(directory: Path, shown: str) -> None:
    try:
        st = os.statvfs(directory)
    except OSError:
        return  # no figures for this file system: the write will tell
    free = st.f_bavail * st.f_frsize
    if free < MIN_FREE_BYTES:
        raise OutputError(f"no space left on its file system ({free} bytes free in {directory})", file=shown)


def _inspect(directory: Path, shown: str, ignore: str = "") -> tuple[str, str]:
    """("empty", ""), ("ours", the command that wrote it) or ("foreign", why it is not ours)."""
    if not directory.exists():
        return "empty", ""
    try:
        names = sorted(p.name for p in directory.iterdir() if p.name != ignore)
    except OSError as exc:
        raise OutputError(f"cannot read the directory: {exc.strerror}", file=shown) from None
    if not names:
        return "empty", ""
    try:
        marker = json.loads((directory / MARKER).read_text(encoding="utf-8"))
        digests, command = marker["sha256"], marker["written_by"]
        replacing = marker.get("replacing", {})
        if not (isinstance(digests, dict) and isinstance(command, str) and isinstance(replacing, dict)):
            raise TypeError
    except (OSError, ValueError, KeyError, TypeError):
        return "foreign", "was not written by concretize (it has no valid .concretize.json)"
    for name in names:
        if name == MARKER:
            continue
        p = directory / name
        if (name not in digests and name not in replacing) or p.is_symlink() or not p.is_file():
            return "foreign", f"holds {name}, which concretize did not write there"
        try:
            same = sha256(p.read_bytes()) in (digests.get(name), replacing.get(name))
        except OSError:
            same = False
        if not same:
            return "foreign", f"its {name} changed since concretize wrote it"
    return "ours", command


@cache
def _mount_points() -> frozenset[str]:
    """The mount points of this process (/proc/self/mountinfo; none where it cannot be read)."""
    try:
        text = Path("/proc/self/mountinfo").read_text(encoding="utf-8", errors="surrogateescape")
    except OSError:
        return frozenset()
    points = set()
    for line in text.splitlines():
        fields = line.split()
        if len(fields) > 4:
            points.add(fields[4].encode("latin-1", "surrogateescape").decode("unicode_escape", "replace"))
    return frozenset(points)


def _is_mount_point(path: Path) -> bool:
    """Whether `path` is a mount point (rename(2) on it fails with EBUSY)."""
    if not path.exists():
        return False
    return os.path.ismount(path) or os.fspath(path) in _mount_points()


# --- file-system steps ---------------------------------------------------------------------


def _lock(path: Path, shown: str) -> tuple[int, Path]:
    """Take `.NAME.lock` beside `path` (a flock on a file whose inode is checked to be the current one)."""
    lock = path.with_name(f".{path.name}.lock")
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
        except OSError as exc:
            raise OutputError(f"cannot write in {path.parent}: {exc.strerror}", file=shown) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            if holder == str(os.getpid()):
                raise OutputError("is named twice as an output of this command", file=shown) from None
            raise _Busy(
                f"another concretize run (pid {holder}) is writing it; wait for that run or choose another path",
                file=shown,
            ) from None
        try:
            current = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            current = False
        if current:
            break
        os.close(fd)  # the run before us removed this lock file: take the new one
    with contextlib.suppress(OSError):  # the holder's pid, for the message of a second run (a full disk: none)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
    return fd, lock


class _Busy(OutputError):
    """Another live run holds the lock of an output."""


def _lock_identity(path: Path, shown: str) -> int | None:
    """Flock NAME itself when it exists: the lock of its (device, inode), whatever name reaches it.

    The lock is taken again when NAME was swapped for another file between the open and the flock,
    so that it is always the lock of what NAME is (a writer locks its new result before it swaps it in)."""
    for _ in range(100):
        fd = _lock_identity_once(path, shown)
        if fd is None:
            return None
        with contextlib.suppress(OSError):
            now, held = os.stat(path), os.fstat(fd)
            if (now.st_dev, now.st_ino) == (held.st_dev, held.st_ino):
                return fd
        os.close(fd)
    return None


def _lock_identity_once(path: Path, shown: str) -> int | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode)):
        return None
    for other in _held:
        if other._identity is not None and other.path != path:
            with contextlib.suppress(OSError):
                o = os.fstat(other._identity)
                if (o.st_dev, o.st_ino) == (st.st_dev, st.st_ino):
                    raise OutputError(
                        f"is named twice as an output of this command: it is the same file as {other.shown}",
                        file=shown,
                    )
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return None  # unreadable: the lock beside it is all there is
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise OutputError(
            "another concretize run is writing it under another name (a hard link or a bind mount of it); "
            "wait for that run or choose another path",
            file=shown,
        ) from None
    except OSError:
        os.close(fd)
        return None
    return fd


def _unlock(fd: int, lock: Path) -> None:
    with contextlib.suppress(OSError):
        lock.unlink()
    os.close(fd)


def _remove_leftovers(path: Path) -> None:
    """The temporary siblings of earlier writes of `path` that were killed, and their staging directories
    inside it when it is a mount point (we hold its lock: none is live)."""
    prefixes = (f".{path.name}.tmp-", f".{path.name}.old-")
    found = []
    for directory in (path.parent, path):
        with contextlib.suppress(OSError):
            found += [p for p in directory.iterdir() if p.name.startswith(prefixes)]
    for p in found:
        _remove(p)


def _remove(path: Path) -> None:
    try:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()
    except FileNotFoundError:
        pass


def _default_mode(full: int) -> int:
    mask = os.umask(0)
    os.umask(mask)
    return full & ~mask


def _mode_of(path: Path, directory: bool = False) -> int | None:
    """The permission bits of the file (or directory) `path` replaces, None when there is none."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    kind = stat.S_ISDIR if directory else stat.S_ISREG
    return stat.S_IMODE(st.st_mode) if kind(st.st_mode) else None


def _modes_in(directory: Path) -> dict[str, int]:
    """The permission bits of the files of an existing output directory, by name."""
    modes = {}
    with contextlib.suppress(OSError):
        for p in directory.iterdir():
            mode = _mode_of(p)
            if mode is not None:
                modes[p.name] = mode
    return modes


def _links(path: Path) -> int:
    try:
        st = os.stat(path)
    except OSError:
        return 0
    return st.st_nlink if stat.S_ISREG(st.st_mode) else 0


def _write_new(path: Path, data: bytes, mode: int | None, replace: bool = False) -> None:
    """Create `path` with `data`, on disk; `mode`: its permission bits (None: 0666 less the umask).

    The file is created private (0600) and given its mode only when written: a copy of a
    0600 file is never readable by others meanwhile."""
    flags = os.O_WRONLY | os.O_CREAT | getattr(os, "O_CLOEXEC", 0) | (os.O_TRUNC if replace else os.O_EXCL)
    fd = os.open(path, flags, 0o666 if mode is None else 0o600)
    try:
        if mode is not None:
            os.fchmod(fd, mode)
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view) :]
        os.fsync(fd)
    finally:
        os.close(fd)


def _rewrite_in_place(path: Path, data: bytes) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o666)
    try:
        view = memoryview(data)
        offset = 0
        while offset < len(data):
            offset += os.pwrite(fd, view[offset:], offset)
        os.ftruncate(fd, len(data))
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):  # some file systems cannot sync a directory
            os.fsync(fd)
    finally:
        os.close(fd)


def _swap_in(staging: Path, target: Path) -> Path | None:
    """Put `staging` at `target` atomically; returns where the old `target` now is (to remove), if anywhere."""
    try:
        os.rename(staging, target)  # no target yet, or an empty directory
        return None
    except OSError as exc:
        if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
            raise
    if _exchange(staging, target):
        return staging
    # No atomic exchange here: two renames (a kill between them leaves the old result in .NAME.old-*).
    old = target.with_name(f".{target.name}.old-{os.getpid()}-{next(_temp_counter)}")
    os.rename(target, old)
    _step()
    os.rename(staging, target)
    return old


@cache
def _renameat2():
    if not sys.platform.startswith("linux"):
        return None
    return getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False where that is not available."""
    fn = _renameat2()
    if fn is None:
        return False
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), os.fspath(b))


def _loops(path: PathLike) -> bool:
    try:
        os.stat(path)
    except OSError as exc:
        return exc.errno == errno.ELOOP
    return False


def _is_special(path: PathLike) -> bool:
    """Whether `path` is an existing device, pipe or socket (which cannot be renamed over)."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))
