"""Provenance of output files and writing them without ever leaving a partial file."""

from __future__ import annotations

import contextlib
import datetime as _dt
import glob
import os
import platform
from collections.abc import Iterable, Iterator
from importlib import metadata
from pathlib import Path

from robots.errors import OutputError


def esig_version() -> str:
    try:
        return metadata.version("esig")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def provenance(model_hash: str | None = None, seed: int | None = None, **extra: object) -> dict:
    """What every output file records about how it was made.

    Args:
        model_hash: hash of the robot model files (``Robot.model_hash``), if a robot is involved.
        seed: the seed of all randomness in the run, if any.
        **extra: further entries (command line, data set, ...), stored as given.
    """
    record: dict[str, object] = {
        "esig_version": esig_version(),
        "python": platform.python_version(),
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
    if model_hash is not None:
        record["model_hash"] = model_hash
    if seed is not None:
        record["seed"] = int(seed)
    record.update(extra)
    return record


#: The name of :func:`atomic_output`'s temporary beside ``name``; the pid tells
#: :func:`remove_stale_temporaries` whether its writer is still alive.
_TEMPORARY = ".{name}.{pid}.tmp"


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    An exception, a kill or a power loss before the end leaves ``path`` as it was, never
    half-written. This is the one way esig writes a file.

    Raises:
        OutputError: ``path`` is a folder, or its folder is missing or not writable, named by
            ``path`` as given (never by the temporary's name), before anything is written.
    """
    path = Path(path)
    check_writable(path)
    tmp = path.with_name(_TEMPORARY.format(name=path.name, pid=os.getpid()))
    try:
        yield tmp
        # the data reach the disk before the name does: a crash never leaves an empty file
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def check_writable(path: str | os.PathLike, what: str = "output") -> None:
    """Raise :class:`OutputError` unless a file can be written at ``path``: not a folder, and in
    an existing folder this process may write to."""
    shown, path = os.fspath(path), Path(path)
    if path.is_dir():
        raise OutputError(f"{what} {shown}: is a folder, expected a file name")
    folder = path.parent
    if not folder.is_dir():
        raise OutputError(f"{what} {shown}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {shown}: folder {folder} is not writable")
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputError(f"{what} {shown}: the file exists and is read-only")


def check_folder_writable(path: str | os.PathLike, what: str = "output folder") -> None:
    """Raise :class:`OutputError` unless ``path`` is, or can be made as, a writable folder."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{what} {path}: is a file, expected a folder")
    existing = path
    while not existing.exists():  # the nearest folder that exists is the one written into
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {path}: {existing} is not a writable folder")


def _same_file(a: Path, b: Path) -> bool:
    """``a`` and ``b`` name one file: by inode when both exist, else by resolved path."""
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet)
        return a.resolve() == b.resolve()


def check_outputs(
    outputs: Iterable[tuple[str, str | os.PathLike | None]],
    inputs: Iterable[str | os.PathLike],
    folders: Iterable[tuple[str, str | os.PathLike | None]] = (),
) -> None:
    """Refuse, before any work, an output that would destroy an input or cannot be written.

    Args:
        outputs: (option, path) of every file the command writes; None for one not asked for.
        inputs: every file the command reads (a folder input stands for the files in it).
        folders: (option, path) of every folder the command writes files into.

    Raises:
        OutputError: ``<option> <path>: is the input <input>`` when an output is an input in
            any spelling (``./m.mod``, a symlink, a hard link) or two outputs are one file;
            otherwise :func:`check_writable`'s and :func:`check_folder_writable`'s errors.
    """
    read: list[Path] = []
    read_folders: list[Path] = []
    for item in inputs:
        p = Path(item)
        if p.is_dir():
            read_folders.append(p)
            read += sorted(q for q in p.iterdir() if q.is_file())
        else:
            read.append(p)
    written: list[tuple[str, Path]] = []
    for option, path in outputs:
        if path is None:
            continue
        out, shown = Path(path), os.fspath(path)  # messages name the path as it was given
        for p in read:
            if _same_file(out, p):
                raise OutputError(
                    f"{option} {shown}: is the input {p}; esig never writes over an input"
                )
        for other_option, other in written:
            if _same_file(out, other):
                raise OutputError(f"{option} {shown}: is also the {other_option} output")
        check_writable(path, option)
        written.append((option, out))
    for option, path in folders:
        if path is None:
            continue
        folder = Path(path)
        for p in read + read_folders:
            if _same_file(folder, p):
                raise OutputError(
                    f"{option} {os.fspath(path)}: is the input {p}; esig never writes over an input"
                )
        check_folder_writable(folder, option)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, but another user's
        return True
    return True


def remove_stale_temporaries(folder: str | os.PathLike, name: str | None = None) -> list[Path]:
    """Delete the temporaries that :func:`atomic_output` of killed processes left in ``folder``.

    A temporary is stale when the process that made it is gone (SIGKILL, power loss); one of a
    live process, this one included, is left alone.

    Args:
        folder: where the outputs are written.
        name: the output file's name, or None for the temporaries of every file in ``folder``.

    Returns:
        The paths removed.
    """
    pattern = _TEMPORARY.format(name=glob.escape(name) if name else "*", pid="*")
    removed = []
    for tmp in sorted(Path(folder).glob(pattern)):
        with contextlib.suppress(ValueError, OSError):
            pid = int(tmp.name.removesuffix(".tmp").rsplit(".", 1)[1])  # a pid has no dot
            if not _pid_alive(pid):
                tmp.unlink()
                removed.append(tmp)
    return removed
