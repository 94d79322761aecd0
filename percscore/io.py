"""File helpers: reading inputs safely, atomic writes and canonical JSON.

Every input percscore reads (scores, includes, gesture libraries, captures, MusicXML)
goes through :func:`read_input`: only a regular file is opened — a device, FIFO, socket
or folder is refused from its ``stat`` alone, never opened (opening a FIFO blocks, reading
/dev/zero never ends) — and a size limit is enforced while reading, since the size the
file system reports means nothing for special files.

An output file is written to a temporary file in the same folder and renamed over the
target only when complete (``os.replace`` is atomic on POSIX and Windows), so an
interrupted or failed render never leaves a half file behind.
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import math
import os
import stat
import tempfile
from pathlib import Path
from typing import Any, BinaryIO, Iterator

import numpy as np

from percscore.errors import Diagnostic, PercscoreError
from percscore.interrupt import signals_held


class InputFileError(PercscoreError):
    """An input that cannot be read.  Printed as ``FILE: error: message`` like any
    PercscoreError; ``message`` and ``hint`` let a caller place it elsewhere (the compiler
    puts an include's at the ``include`` statement)."""

    def __init__(self, message: str, hint: str | None = None, *, file: str = "") -> None:
        super().__init__(Diagnostic(file=file, line=0, col=0, message=message, hint=hint))
        self.message = message
        self.hint = hint


_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISFIFO, "a named pipe"), (stat.S_ISSOCK, "a socket"))


def _not_regular(st: os.stat_result, name: str) -> InputFileError | None:
    if stat.S_ISREG(st.st_mode):
        return None
    kind = next((k for test, k in _KINDS if test(st.st_mode)), "not a file")
    return InputFileError(f"{name} is not a regular file (it is {kind})", file=name)


def check_regular_file(path: str | Path, name: str | None = None) -> None:
    """Raise :class:`InputFileError` unless ``path`` is an existing regular file (after
    following symbolic links).  Looks at ``os.stat`` only: nothing is opened."""
    name = name or str(path)
    try:
        st = os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        raise InputFileError(f"no such file: {name}", file=name) from None
    except OSError as e:
        raise InputFileError(f"cannot read {name}: {e.strerror or e}", file=name) from None
    err = _not_regular(st, name)
    if err is not None:
        raise err


# The first bytes of a NumPy .npz (a zip archive's local file header): what the saved
# trajectories, performances and gesture libraries are.  numpy takes any other file for
# a pickle and says so, so the readers look at these bytes first.
NPZ_MAGIC = b"PK\x03\x04"


def starts_as_npz(path: str | Path) -> bool:
    """Whether the file at ``path`` begins as an .npz archive does (four bytes read).  True
    where it cannot be read: the reader's own open then says why."""
    try:
        with open(path, "rb") as f:
            return f.read(len(NPZ_MAGIC)) == NPZ_MAGIC
    except OSError:
        return True


def _size_text(n: int) -> str:
    return f"{n // (1024 * 1024)} MB" if n >= 1024 * 1024 else f"{n // 1024} kB"


def read_input(path: str | Path, *, limit: int, name: str | None = None, what: str = "file") -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them.

    Raises :class:`InputFileError` for a missing file, anything but a regular file (a
    folder, device, FIFO or socket: refused from ``os.stat`` before any open), and a file
    longer than ``limit`` bytes — found by reading at most ``limit + 1`` bytes, so a file
    that grows, or lies about its size, cannot make percscore read more.  ``what`` names
    the kind of input in the size message ("a score must be under 1 MB").
    """
    name = name or str(path)
    check_regular_file(path, name)
    # O_NONBLOCK: if the path was swapped for a FIFO since the stat, opening it must not
    # wait for a writer; the fstat below then refuses it.
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as e:
        raise InputFileError(f"cannot read {name}: {e.strerror or e}", file=name) from None
    with os.fdopen(fd, "rb") as f:
        err = _not_regular(os.fstat(fd), name)
        if err is not None:
            raise err
        return read_stream(f, limit=limit, name=name, what=what)


def read_stream(f: BinaryIO, *, limit: int, name: str, what: str = "file") -> bytes:
    """At most ``limit`` bytes of the open binary stream ``f`` (standard input, a file),
    read as :func:`read_input` reads a file: ``limit + 1`` bytes at most, more is an error."""
    try:
        data = f.read(limit + 1)
    except OSError as e:
        raise InputFileError(f"cannot read {name}: {e.strerror or e}", file=name) from None
    if len(data) > limit:
        raise InputFileError(f"{name} is larger than {_size_text(limit)}; a {what} must be under {_size_text(limit)}",
                             hint="is this the right file?", file=name)
    return data


class OutputFileError(PercscoreError, OSError):
    """An output that cannot be written: ``FILE: error: cannot write here: why``.  Also an
    OSError (``strerror`` = why, ``filename`` = FILE), for callers that report failed
    writes themselves (the preview's save)."""

    def __init__(self, name: str, why: str, hint: str | None = None) -> None:
        super().__init__(Diagnostic(file=name, line=0, col=0, message=f"cannot write here: {why}", hint=hint))
        self.strerror, self.filename = why, name


def _existing_folder(path: Path, name: str) -> Path:
    """The folder a new ``path`` goes into, or the nearest one above it that exists (the
    missing ones are created on writing)."""
    p = path.parent
    while not p.exists() and p != p.parent:
        p = p.parent
    if not p.is_dir():
        raise OutputFileError(name, f"{p} is a file, not a folder")
    return p


def _target_stat(path: Path, name: str, *, folder: bool) -> os.stat_result | None:
    """``os.stat(path)``, None where nothing is there yet; refuses what cannot be the
    target (writing is a rename over it, which would replace a device node, not write to it)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    except NotADirectoryError:
        _existing_folder(path, name)
        raise OutputFileError(name, "a folder on its path is a file") from None
    except OSError as e:
        raise OutputFileError(name, e.strerror or str(e)) from None
    wanted = stat.S_ISDIR(st.st_mode) if folder else stat.S_ISREG(st.st_mode)
    if not wanted:
        kind = next((k for test, k in _KINDS if test(st.st_mode)), "not a file")
        kind = "a file" if folder and stat.S_ISREG(st.st_mode) else kind
        raise OutputFileError(name, f"it is {kind}", hint="give a folder" if folder else "give the name of a file")
    return st


def check_output(path: str | Path, *, folder: bool = False) -> None:
    """Raise :class:`OutputFileError` unless an output can be written at ``path`` (with
    ``folder``: a folder of outputs): checked before a long job, so a render that cannot
    be saved fails at once, not after its work.

    ``path`` must be a regular file or nothing yet (``folder``: a folder or nothing); its
    folder, or the nearest one above that exists, must take a new file: one is made there
    and removed, which is what tells a read-only or virtual file system (/proc, /sys) from
    a writable one, whatever the permissions say."""
    path = Path(path)
    name = str(path)
    st = _target_stat(path, name, folder=folder)
    where = path if folder and st is not None else _existing_folder(path, name)
    try:
        fd, probe = tempfile.mkstemp(prefix=".percscore-probe.", dir=where)
    except OSError as e:
        raise OutputFileError(name, f"no file can be made in {where} ({e.strerror or e})") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it to ``path``.

    The temporary file keeps the target's suffix, so libraries that choose a format by
    extension (soundfile, PyAV, PIL) still do.  On any exception it is removed.  A target
    that cannot be written (see :func:`check_output`), or a full disk, raises
    :class:`OutputFileError`.
    """
    path = Path(path)
    _target_stat(path, str(path), folder=False)
    tmp_path = None
    try:
        # A stopping signal (Ctrl-C, SIGTERM, SIGHUP) that lands while the temporary file
        # is being made waits until its name is known, so the cleanup below removes it
        # (landing between mkstemp's open and the try, it left the part file behind).
        with signals_held():
            try:
                if path.parent and not path.parent.exists():
                    path.parent.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".part{path.suffix}",
                                           dir=path.parent or ".")
            except OSError as e:
                raise OutputFileError(str(path), e.strerror or str(e)) from None
            os.close(fd)
            tmp_path = Path(tmp)
        try:
            yield tmp_path
            # mkstemp creates the file private (0600); an output should get the ordinary
            # permissions the user's umask gives a new file.
            os.chmod(tmp_path, 0o666 & ~_umask())
            os.replace(tmp_path, path)
        except OutputFileError:
            raise
        except OSError as e:
            # the writing itself failed (a full disk, a quota, the folder gone): the
            # user's to fix, not a bug -- unless it is about something else than this file
            if e.filename not in (str(tmp_path), tmp_path, str(path), path) and e.errno not in _WRITE_ERRNOS:
                raise
            raise OutputFileError(str(path), e.strerror or str(e)) from None
    except BaseException:
        if tmp_path is not None:
            with contextlib.suppress(FileNotFoundError):
                tmp_path.unlink()
        raise


# errors of writing a file that say nothing about percscore: no space, quota, too large,
# I/O error, read-only file system
_WRITE_ERRNOS = {getattr(errno, n) for n in ("ENOSPC", "EDQUOT", "EFBIG", "EIO", "EROFS") if hasattr(errno, n)}


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def atomic_write_text(path: str | Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_npz(path: str | Path, **arrays: Any) -> None:
    """``np.savez_compressed`` through an atomic rename.  Deterministic bytes: numpy writes
    zip entries with a fixed timestamp, so equal arrays give equal files."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def _round_floats(x: Any, digits: int) -> Any:
    if isinstance(x, float):
        if not math.isfinite(x):
            return None
        r = round(x, digits)
        return 0.0 if r == 0 else r  # no "-0.0"
    if isinstance(x, dict):
        return {k: _round_floats(v, digits) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_round_floats(v, digits) for v in x]
    if isinstance(x, np.generic):
        return _round_floats(x.item(), digits)
    return x


def canonical_json(obj: Any, *, digits: int = 6) -> str:
    """Stable JSON text: sorted keys, floats rounded to ``digits`` decimals, 2-space indent,
    trailing newline.  Used for every JSON file percscore writes, so goldens diff cleanly."""
    return json.dumps(_round_floats(obj, digits), sort_keys=True, indent=2, ensure_ascii=False) + "\n"
