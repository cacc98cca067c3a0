"""Writing outputs completely or not at all (inputs are read by :mod:`platoonlab.input_files`).

Every output folder is claimed by :func:`claim_output`: it carries a marker file
(:data:`MARKER`); an existing folder without it is refused unless forced; a lock
file beside it makes a second concurrent writer fail at once; scratch folders of
killed runs beside it are removed. Files keep the user's umask.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from platoonlab.errors import OutputBusy, ScenarioError

#: The file that marks a folder as written by platoonlab.
MARKER = ".platoonlab-output"

_TMP, _OLD = ".tmp-", ".old-"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# ---------------------------------------------------------------- output folders

#: Output folders this process holds the lock of: absolute path -> (lock fd, claims).
_HELD: dict[str, list[int]] = {}


def _lock_path(target: Path) -> Path:
    return target.parent / f".{target.name}.lock"


def _try_lock(path: Path) -> int | None:
    """An exclusive lock on ``path`` (created if missing), or None if another holds it."""
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)  # the holder removed the file as we opened it: take the new one


def _unlock(path: Path, fd: int) -> None:
    with contextlib.suppress(FileNotFoundError):
        os.unlink(path)
    os.close(fd)


def _scratch_owner(entry: str) -> str | None:
    """``NAME`` of a scratch entry ``.NAME.tmp-*`` / ``.NAME.old-*``, else None."""
    if not entry.startswith("."):
        return None
    for sep in (_TMP, _OLD):
        head, found, _ = entry[1:].rpartition(sep)
        if found and head:
            return head
    return None


def _clean_scratch(parent: Path, own: str) -> None:
    """Remove scratch folders and lock files of killed runs in ``parent`` (locks nobody holds)."""
    owners: dict[str, list[Path]] = {}
    for entry in parent.iterdir():
        name = _scratch_owner(entry.name)
        if name is not None and entry.is_dir() and not entry.is_symlink():
            owners.setdefault(name, []).append(entry)
        elif entry.name.startswith(".") and entry.name.endswith(".lock") and entry.is_file():
            owners.setdefault(entry.name[1 : -len(".lock")], [])  # a lock file left by a kill
    for name, entries in owners.items():
        lock = parent / f".{name}.lock"
        fd = None if name == own else _try_lock(lock)
        if name != own and fd is None:
            continue  # a live run of that folder
        try:
            for e in entries:
                shutil.rmtree(e, ignore_errors=True)
        finally:
            if fd is not None:
                _unlock(lock, fd)


def is_platoonlab_output(folder: Path) -> bool:
    """True when ``folder`` holds platoonlab's marker file.

    Parameters
    ----------
    folder : pathlib.Path
        The folder to look in for :data:`MARKER`.
    """
    return (Path(folder) / MARKER).is_file()


def _check_target(target: Path, force: bool) -> None:
    if target.is_symlink() or (target.exists() and not target.is_dir()):
        raise ScenarioError(f"--out: {str(target)!r} exists and is not a folder")
    if target.is_dir() and not force and not is_platoonlab_output(target) and any(target.iterdir()):
        raise ScenarioError(
            f"--out: {str(target)!r} exists and was not written by platoonlab (no {MARKER} file);"
            " choose another folder, or pass --force to replace it"
        )


@contextlib.contextmanager
def claim_output(target: Path, *, force: bool = False) -> Iterator[Path]:
    """Hold the output folder ``target`` for this process while the block runs.

    Refuses (``ScenarioError``) an existing folder that is not a platoonlab output unless
    ``force``; raises :class:`~platoonlab.errors.OutputBusy` at once when another process
    holds it; removes scratch folders of killed runs beside it. Re-entrant in one process.

    Parameters
    ----------
    target : pathlib.Path
        The output folder (need not exist yet; its parent is created).
    force : bool
        Accept an existing non-empty folder that has no :data:`MARKER` (it will be
        replaced or written into).

    Yields
    ------
    pathlib.Path
        ``target`` as an absolute path.
    """
    target = Path(os.path.abspath(target))
    key = str(target)
    if key in _HELD:
        _HELD[key][1] += 1
        try:
            yield target
        finally:
            _HELD[key][1] -= 1
        return
    _check_target(target, force)
    make_folder(target.parent, "--out")
    lock = _lock_path(target)
    fd = _try_lock(lock)
    if fd is None:
        raise OutputBusy(
            f"--out: another platoonlab process is writing {str(target)!r} (lock {lock.name});"
            " wait for it to finish or choose another folder"
        )
    _HELD[key] = [fd, 1]
    try:
        _clean_scratch(target.parent, target.name)
        _check_target(target, force)  # again, now that no other writer can change it
        yield target
    finally:
        del _HELD[key]
        _unlock(lock, fd)


def write_marker(folder: Path, kind: str) -> None:
    """Mark ``folder`` as a platoonlab output of ``kind`` (``run``, ``sweep``, …).

    Writes :data:`MARKER` there: JSON with ``written_by``, the package ``version`` and
    ``kind``.

    Parameters
    ----------
    folder : pathlib.Path
        An existing folder.
    kind : str
        What wrote it (``run``, ``sweep``, …).
    """
    from platoonlab import __version__

    doc = {"written_by": "platoonlab", "version": __version__, "kind": kind}
    atomic_write_bytes(Path(folder) / MARKER, (json.dumps(doc) + "\n").encode())


@contextlib.contextmanager
def atomic_dir(target: Path, *, force: bool = False, kind: str = "run") -> Iterator[Path]:
    """Yield a scratch folder beside ``target`` that replaces it only on success.

    On any exception the scratch folder is removed and ``target`` is left as it was.
    The folder is claimed (:func:`claim_output`) and marked (:data:`MARKER`).

    Parameters
    ----------
    target : pathlib.Path
        The output folder that the scratch folder replaces on success.
    force : bool
        Replace an existing folder that is not a platoonlab output (see
        :func:`claim_output`).
    kind : str
        The marker's kind (see :func:`write_marker`).

    Yields
    ------
    pathlib.Path
        The scratch folder to write into.
    """
    with claim_output(target, force=force) as target:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}{_TMP}", dir=target.parent))
        # mkdtemp makes the folder private (0700); give it the permissions of a normal mkdir.
        tmp.chmod(0o777 & ~_umask())
        try:
            write_marker(tmp, kind)
            yield tmp
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        old = None
        if target.exists():
            old = target.parent / f".{target.name}{_OLD}{os.getpid()}"
            shutil.rmtree(old, ignore_errors=True)
            target.rename(old)
        tmp.rename(target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def output_folder(target: Path, *, force: bool = False, kind: str) -> Iterator[Path]:
    """Claim and mark a folder written in place over time (a sweep store, a tune study).

    Unlike :func:`atomic_dir` the folder is written directly and what is in it is kept;
    the marker is written only if the folder has none.

    Parameters
    ----------
    target : pathlib.Path
        The output folder, created if missing.
    force : bool
        Accept an existing folder that is not a platoonlab output (see
        :func:`claim_output`).
    kind : str
        The marker's kind (see :func:`write_marker`).

    Yields
    ------
    pathlib.Path
        ``target`` as an absolute path.
    """
    with claim_output(target, force=force) as target:
        make_folder(target, "--out")
        if not is_platoonlab_output(target):
            write_marker(target, kind)
        yield target


def make_folder(folder: Path, option: str) -> None:
    """Create ``folder`` and its parents, or raise ScenarioError naming ``option`` and why not.

    Parameters
    ----------
    folder : pathlib.Path
        The folder.
    option : str
        The option that named it (``--out``): a part of the path that is a file, or a
        folder that cannot be made (permissions, a missing file system), is one line.
    """
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        part = next((p for p in [folder, *folder.parents] if p.exists() and not p.is_dir()), folder)
        raise ScenarioError(f"{option}: {str(part)!r} is a file, not a folder; choose another path") from None
    except OSError as exc:
        why = exc.strerror or exc
        raise ScenarioError(f"{option}: cannot create the folder {str(folder)!r}: {why}") from None


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename (mode from the umask).

    A reader sees the old file or the new one, never a part; the parent folder is
    created if missing.

    Parameters
    ----------
    path : pathlib.Path
        The file to write.
    data : bytes
        Its new content.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        # mkstemp makes the file private (0600); give it the mode of a normal open().
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
