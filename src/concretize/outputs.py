"""Results written so that nothing is lost or half-written.

Every output of a command is *prepared* before the work that produces it, and *written*
when the work is done:

- Preparing checks the path: it is not an input and does not lie inside an input
  directory (nor, for a directory, contain an input), it is not a directory where a file
  is expected nor a file where a directory is, its parent can be created and written, and
  its file system has space left. It then takes the output's lock, `.NAME.lock` beside it:
  an advisory `flock` that the kernel releases when the process ends, even by kill -9.
  A second run writing the same output stops at once with an error instead of mixing
  its result with the first one's.
- Writing puts the result in a temporary sibling, `.NAME.tmp-PID-N`, forces it to disk
  and renames it into place: a file by rename(2), a directory by exchanging it with the
  old one (Linux `renameat2(RENAME_EXCHANGE)`). At every instant NAME is the old complete
  result or the new complete one. A kill leaves at most hidden `.NAME.*` siblings behind,
  which the next write of NAME removes.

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
from collections.abc import Iterable, Mapping
from functools import cache
from pathlib import Path

from concretize import __version__
from concretize.errors import OutputError

MARKER = ".concretize.json"
MIN_FREE_BYTES = 1 << 20  # an output's file system needs at least this much space when it is prepared
KILL_AT = "CONCRETIZE_TEST_KILL_AT"

Data = str | bytes
PathLike = str | os.PathLike

_step_counter = itertools.count(1)
_held: set[_Output] = set()


def _step() -> None:
    """A point between two file-system operations of a write (the kill tests stop the process here)."""
    at = os.environ.get(KILL_AT)
    if at and next(_step_counter) == int(at):
        os.kill(os.getpid(), signal.SIGKILL)


def sha256(data: bytes) -> str:
    """The hex SHA-256 digest that manifests and markers record."""
    return hashlib.sha256(data).hexdigest()


def _bytes(data: Data) -> bytes:
    return data.encode("utf-8") if isinstance(data, str) else data


def release_all() -> None:
    """Release every output still prepared (the command line calls it when a command ends)."""
    for output in list(_held):
        output.release()


class _Output:
    """A prepared output: its checked, resolved path and its lock."""

    def __init__(self, path: PathLike, inputs: Iterable[PathLike], directory: bool) -> None:
        self.shown = os.fspath(path)
        if not self.shown:
            raise OutputError("an output path is empty")
        self._lock: tuple[int, Path] | None = None
        self.special = not directory and _is_special(path)
        if self.special:  # a device or a pipe (/dev/stdout, /dev/full): written directly, nothing to lock
            self.path = Path(path)
            return
        self.path = Path(os.path.realpath(path))
        _check_place(self.path, self.shown, inputs, directory)
        _make_parent(self.path, self.shown)
        self._lock = _lock(self.path, self.shown)
        _held.add(self)
        try:
            _remove_leftovers(self.path)
            _check_space(self.path.parent, self.shown)
        except BaseException:
            self.release()
            raise

    def release(self) -> None:
        """Give up the output (its lock); idempotent."""
        if self._lock is not None:
            lock, self._lock = self._lock, None
            _unlock(*lock)
        _held.discard(self)

    def _temp(self) -> Path:
        return self.path.with_name(f".{self.path.name}.tmp-{os.getpid()}-{next(_temp_counter)}")

    def _fail(self, exc: OSError) -> OutputError:
        return OutputError(f"cannot write: {exc.strerror or exc}", file=self.shown)


_temp_counter = itertools.count(1)


class OutputFile(_Output):
    """A file output: written whole by rename, or appended to (the bench results file)."""

    def __init__(self, path: PathLike, inputs: Iterable[PathLike] = ()) -> None:
        super().__init__(path, inputs, directory=False)

    def write(self, data: Data) -> Path:
        """Replace the file with `data`, atomically; releases the output. Returns the path as given."""
        data = _bytes(data)
        temp = None
        try:
            if self.special:
                with open(self.path, "wb") as f:
                    f.write(data)
                return Path(self.shown)
            temp = self._temp()
            _write_new(temp, data)
            _step()
            os.replace(temp, self.path)
            temp = None
            _step()
            _fsync_dir(self.path.parent)
        except OSError as exc:
            raise self._fail(exc) from None
        finally:
            if temp is not None:
                _remove(temp)
            self.release()
        return Path(self.shown)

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

    def write(self, files: Mapping[str, Data], record: Mapping | None = None) -> Path:
        """Replace the directory with exactly `files` (flat names) and the marker; returns the path as given.

        `record`: more entries of the marker, what the command wants later commands to know
        (`read_marker` returns them). Releases the output."""
        staging = self._temp()
        old: Path | None = None
        try:
            os.mkdir(staging)
            _step()
            digests = {}
            for name, data in files.items():
                if name != Path(name).name or name.startswith(".") or name in ("", MARKER):
                    raise ValueError(f"not a plain file name: {name!r}")
                data = _bytes(data)
                _write_new(staging / name, data)
                digests[name] = sha256(data)
                _step()
            marker = {**(record or {}), "written_by": f"concretize {self.command}", "version": __version__}
            marker["sha256"] = digests
            _write_new(staging / MARKER, json.dumps(marker, indent=2, sort_keys=True).encode() + b"\n")
            _fsync_dir(staging)
            _step()
            self._still_as_found(staging)
            old = _swap_in(staging, self.path)
            _step()
            _fsync_dir(self.path.parent)
            if old is not None:
                _remove(old)
                old = None
                _step()
        except OSError as exc:
            raise self._fail(exc) from None
        finally:
            for leftover in (staging, old):
                if leftover is not None and leftover.exists():
                    _remove(leftover)
            self.release()
        return Path(self.shown)

    def _still_as_found(self, staging: Path) -> None:
        """The directory changed while the work ran (a file of someone else's appeared): keep both, say where."""
        kind, detail = _inspect(self.path, self.shown)
        if kind == "foreign":
            kept = self.path.with_name(f"{self.path.name}.new-{os.getpid()}")
            os.rename(staging, kept)
            raise OutputError(
                f"changed while concretize ran and now {detail}; it is left as it is, and the new result is in {kept}",
                file=self.shown,
            )


def read_marker(directory: PathLike) -> dict:
    """The `.concretize.json` of a directory concretize wrote, or {} when it has none that can be read."""
    try:
        marker = json.loads((Path(directory) / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return marker if isinstance(marker, dict) else {}


def prepare_file(path: PathLike | OutputFile, inputs: Iterable[PathLike] = ()) -> OutputFile:
    """A checked and locked file output (`path` as is when it is one already)."""
    return path if isinstance(path, OutputFile) else OutputFile(path, inputs)


def prepare_dir(
    path: PathLike | OutputDir, command: str, inputs: Iterable[PathLike] = (), force: bool = False
) -> OutputDir:
    """A checked and locked directory output for `concretize COMMAND` (`path` as is when it is one already)."""
    return path if isinstance(path, OutputDir) else OutputDir(path, command, inputs, force)


# --- checks --------------------------------------------------------------------------------


def _check_place(path: Path, shown: str, inputs: Iterable[PathLike], directory: bool) -> None:
    """Not an input, not inside an input directory, and of the right kind if it exists."""
    for given in inputs:
        if given is None:
            continue
        source = Path(os.path.realpath(given))
        if path == source:
            raise OutputError(f"is an input of this command ({os.fspath(given)}); choose another path", file=shown)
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


def _inspect(directory: Path, shown: str) -> tuple[str, str]:
    """("empty", ""), ("ours", the command that wrote it) or ("foreign", why it is not ours)."""
    if not directory.exists():
        return "empty", ""
    try:
        names = sorted(p.name for p in directory.iterdir())
    except OSError as exc:
        raise OutputError(f"cannot read the directory: {exc.strerror}", file=shown) from None
    if not names:
        return "empty", ""
    try:
        marker = json.loads((directory / MARKER).read_text(encoding="utf-8"))
        digests, command = marker["sha256"], marker["written_by"]
        if not (isinstance(digests, dict) and isinstance(command, str)):
            raise TypeError
    except (OSError, ValueError, KeyError, TypeError):
        return "foreign", "was not written by concretize (it has no valid .concretize.json)"
    for name in names:
        if name == MARKER:
            continue
        p = directory / name
        if name not in digests or p.is_symlink() or not p.is_file():
            return "foreign", f"holds {name}, which concretize did not write there"
        try:
            same = sha256(p.read_bytes()) == digests[name]
        except OSError:
            same = False
        if not same:
            return "foreign", f"its {name} changed since concretize wrote it"
    return "ours", command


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
            raise OutputError(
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


def _unlock(fd: int, lock: Path) -> None:
    with contextlib.suppress(OSError):
        lock.unlink()
    os.close(fd)


def _remove_leftovers(path: Path) -> None:
    """The temporary siblings of earlier writes of `path` that were killed (we hold its lock: none is live)."""
    prefixes = (f".{path.name}.tmp-", f".{path.name}.old-")
    try:
        found = [p for p in path.parent.iterdir() if p.name.startswith(prefixes)]
    except OSError:
        return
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


def _write_new(path: Path, data: bytes) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view) :]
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


def _is_special(path: PathLike) -> bool:
    """Whether `path` is an existing device, pipe or socket (which cannot be renamed over)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))
