"""File output that is never half-written.

Only the CLI writes files, and only through these functions: a single file is written
to a temporary name in the same directory and renamed over the target; a directory of
generated files is built completely in a temporary sibling directory and then swapped
into place (atomically with Linux's renameat2(RENAME_EXCHANGE) where available).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import json
import os
import re
import secrets
import shutil
import signal
import stat
import tempfile
import time
from collections.abc import Iterator, Mapping
from pathlib import Path

from nfgen.errors import NfgenError

_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


class OutputPathError(NfgenError):
    """A path that output cannot be written to (exit 2: the path is bad input)."""


def check_output_directory(path: Path, place: str | None = None) -> Path:
    """The directory to write generated files into, or OutputPathError before any work.

    Refused: an existing non-directory, a symbolic link to a file or to nothing, a path
    under a file, and a path whose nearest existing ancestor does not take new
    directories (permissions, read-only or virtual file systems such as /proc: probed by
    creating and removing an empty directory there). A link to a directory is followed;
    missing parents are created later, by the writer.
    """
    p = Path(path)
    place = place or str(p)
    if p.is_symlink():
        if p.is_dir():
            return p.resolve()
        what = "a file" if p.exists() else "nothing (a dangling link)"
        raise OutputPathError(
            place,
            f"{p} is a symbolic link to {what}",
            "give a directory path, or a link to a directory",
        )
    if p.exists() and not p.is_dir():
        raise OutputPathError(place, f"{p} exists and is not a directory", "give a directory path")
    base = p.absolute()
    ancestor = next(a for a in (base, *base.parents) if a.exists() or a.is_symlink())
    if not ancestor.is_dir():
        raise OutputPathError(
            place,
            f"{ancestor} is a file, so {p} cannot be a directory inside it",
            "give a path whose parent is a directory",
        )
    parent = ancestor if ancestor != base else base.parent
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".nfgen-probe-", dir=parent))
    except OSError as exc:
        why = exc.strerror if exc.errno != errno.ENOENT else "it takes no new entries"
        raise OutputPathError(
            place,
            f"cannot create directories in {parent} ({why})",
            "choose a directory you can write to, on a writable file system",
        ) from None
    return p


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_file_atomically(path: Path, data: bytes | str) -> None:
    """Write ``data`` to ``path`` via a temporary file and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp makes it 0600; give it a normal file's mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(path.parent)


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2); False if unsupported.

    Raises OSError if the swap is supported but fails (e.g. a path vanished): falling
    back to two renames would then not be safe either.
    """
    libc_name = ctypes.util.find_library("c")
    if not libc_name:
        return False
    libc = ctypes.CDLL(libc_name, use_errno=True)
    fn = getattr(libc, "renameat2", None)
    if fn is None:
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    rc = fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP):  # kernel or file system lacks it
        return False
    raise OSError(err, os.strerror(err), os.fsdecode(a), None, os.fsdecode(b))


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block is done (their handlers then run)."""
    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None:
        yield
        return
    old = mask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, old)


def _sibling(target: Path, kind: str) -> Path:
    """A fresh name ``.NAME.nfgen-KIND-PID-RANDOM`` next to ``target``."""
    return target.parent / f".{target.name}.nfgen-{kind}-{os.getpid()}-{secrets.token_hex(4)}"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. EPERM: it exists but belongs to someone else
        return True
    return True


def remove_stale_siblings(target: Path, before: float) -> list[Path]:
    """Remove temporary siblings of ``target`` left behind by killed runs.

    Only directories named exactly ``.NAME.nfgen-tmp-*`` or ``.NAME.nfgen-old-*`` (as
    :func:`replace_directory` creates them for this target), last modified before
    ``before`` (a time.time() value) and, if the name holds a process id, whose process is
    gone: a concurrent run's directory is left alone. Returns the directories removed.
    """
    target = Path(target).absolute()
    pattern = re.compile(
        r"\." + re.escape(target.name) + r"\.nfgen-(?:tmp|old)-(?:(\d+)-)?[A-Za-z0-9_]+"
    )
    removed: list[Path] = []
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return removed
    for entry in entries:
        match = pattern.fullmatch(entry.name)
        if not match:
            continue
        try:
            st = entry.stat(follow_symlinks=False)
        except OSError:
            continue
        if not stat.S_ISDIR(st.st_mode) or st.st_mtime >= before:
            continue
        pid = int(match.group(1)) if match.group(1) else None
        if pid is not None and (pid == os.getpid() or _pid_alive(pid)):
            continue
        shutil.rmtree(entry.path, ignore_errors=True)
        removed.append(Path(entry.path))
    return removed


def check_replaceable(path: Path, place: str | None = None) -> None:
    """Refuse to replace a directory that holds anything nfgen did not write there: a
    directory that exists and is not empty must hold a ``manifest.json`` that lists every
    other entry (a previous generation). :func:`replace_directory` swaps the whole tree,
    so a user's files in it (``--out .``) would be lost."""
    p = Path(path)
    if not p.is_dir():
        return
    entries = sorted(os.listdir(p))
    if not entries:
        return
    listed: set[str] = set()
    try:
        manifest = json.loads((p / "manifest.json").read_text())
        listed = {str(k) for k in manifest.get("files", {})} | {"manifest.json"}
    except (OSError, ValueError, AttributeError):
        if "manifest.json" in entries:
            raise OutputPathError(
                place or str(p),
                f"{p}/manifest.json is not a readable nfgen manifest, so nothing shows which "
                "files nfgen wrote there; generating replaces the whole directory",
                "remove the directory if it is an old nfgen output, or give another one",
            ) from None
    foreign = [e for e in entries if e not in listed]
    if foreign:
        shown = ", ".join(foreign[:3]) + (
            f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        )
        raise OutputPathError(
            place or str(p),
            f"{p} holds files nfgen did not write ({shown}); generating replaces the whole "
            "directory",
            "give a new or empty directory, or one nfgen generated before",
        )


def replace_directory(target: Path, files: Mapping[str, bytes | str]) -> None:
    """Make ``target`` contain exactly ``files`` (name -> content), all or nothing.

    Refused (:class:`OutputPathError`, before anything is written): a ``target`` that
    :func:`check_output_directory` or :func:`check_replaceable` refuses.

    The new tree is written in full to a temporary sibling, then swapped with the old
    one; a reader sees either the old tree or the new one, never a mix. If the process
    dies before the swap, ``target`` is untouched (a ``.nfgen-tmp`` sibling may remain;
    the next successful run removes it, see :func:`remove_stale_siblings`). On a
    KeyboardInterrupt (the CLI turns SIGTERM into one) the sibling is removed.
    """
    started = time.time()
    target = check_output_directory(Path(target)).absolute()
    check_replaceable(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    for name in files:
        if not name or "/" in name or name.startswith("."):
            raise ValueError(f"bad generated file name {name!r}")
    tmp: Path | None = None
    old: Path | None = None
    try:
        with _signals_deferred():  # no interrupt between creating tmp and knowing its name
            while tmp is None:
                candidate = _sibling(target, "tmp")
                with contextlib.suppress(FileExistsError):
                    os.mkdir(candidate, 0o700)
                    tmp = candidate
        for name, data in files.items():
            raw = data.encode() if isinstance(data, str) else data
            with open(tmp / name, "wb") as fh:
                fh.write(raw)
                fh.flush()
                os.fsync(fh.fileno())
        os.chmod(tmp, 0o755)
        _fsync_dir(tmp)
        published = False
        if not target.exists():
            try:
                os.rename(tmp, target)
                published = True
            except OSError as exc:
                # Another process published target since the test (two runs generating
                # the same cached bundle): swap ours in, as below.
                if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                    raise
        if not published:
            if _exchange(tmp, target):
                shutil.rmtree(tmp)  # now holds the old tree
            else:
                # Two renames: not atomic against SIGKILL, but an interrupt cannot split them.
                old = _sibling(target, "old")
                with _signals_deferred():
                    os.rename(target, old)
                    try:
                        os.rename(tmp, target)
                    except BaseException:
                        os.rename(old, target)
                        raise
                shutil.rmtree(old)
        _fsync_dir(target.parent)
    except BaseException:
        # Every temporary sibling of this process goes, also one whose creation an
        # interrupt raced with (seen once under load: the name was never bound to tmp).
        with _signals_deferred():
            for leftover in target.parent.glob(f".{target.name}.nfgen-tmp-{os.getpid()}-*"):
                shutil.rmtree(leftover, ignore_errors=True)
            if old is not None and target.exists():  # the swap is done; drop the old tree
                shutil.rmtree(old, ignore_errors=True)
        raise
    remove_stale_siblings(target, before=started)
