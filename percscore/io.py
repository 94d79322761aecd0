"""Output helpers: atomic writes and canonical JSON.

An output file is written to a temporary file in the same folder and renamed over the
target only when complete (``os.replace`` is atomic on POSIX and Windows), so an
interrupted or failed render never leaves a half file behind.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Iterator

import numpy as np


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it to ``path``.

    The temporary file keeps the target's suffix, so libraries that choose a format by
    extension (soundfile, PyAV, PIL) still do.  On any exception it is removed.
    """
    path = Path(path)
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".part{path.suffix}", dir=path.parent or ".")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp creates the file private (0600); an output should get the ordinary
        # permissions the user's umask gives a new file.
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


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
