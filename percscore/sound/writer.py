"""Writing audio: WAV or FLAC by the file's extension, 24-bit PCM, atomic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import soundfile as sf

from percscore.errors import Diagnostic, PercscoreError
from percscore.io import OutputFileError, atomic_path
from percscore.types import Audio

FORMATS: dict[str, str] = {".wav": "WAV", ".flac": "FLAC"}
SUBTYPE = "PCM_24"
WRITE_CHUNK = 1 << 16  # frames per write (1 MB of float64 stereo)


def audio_format(path: str | Path) -> str:
    """soundfile format name for ``path``'s extension; PercscoreError for any other."""
    ext = Path(path).suffix.lower()
    if ext not in FORMATS:
        raise PercscoreError(Diagnostic(file=str(path), line=0, col=0,
                                        message=f"unknown audio extension {ext or '(none)'!r}",
                                        hint="write .wav or .flac"))
    return FORMATS[ext]


PRE_ROLL_TAG = "percscore pre-roll "


def write_audio(path: str | Path, audio: Audio, *, pre_roll_s: float = 0.0) -> None:
    """Write ``audio`` to ``path`` (.wav or .flac), 24-bit PCM, through a temporary file
    renamed into place.  Same samples → same bytes (libsndfile writes no timestamps).

    Samples are clipped to [−1, 1] before quantisation only as a guard: ``synthesize``
    already keeps them below −1 dBFS.  They are handed to libsndfile as float64 (its
    double → 24-bit conversion) WRITE_CHUNK frames at a time, so no float64 copy of the
    whole signal is made; the bytes are those of a single write.
    """
    fmt = audio_format(path)
    x = np.asarray(audio.samples)
    with atomic_path(path) as tmp:
        try:
            with sf.SoundFile(str(tmp), "w", samplerate=int(audio.sample_rate), channels=x.shape[1],
                              subtype=SUBTYPE, format=fmt) as f:
                if pre_roll_s > 0:
                    f.comment = f"{PRE_ROLL_TAG}{pre_roll_s:.6f} s"
                for a in range(0, len(x), WRITE_CHUNK):
                    f.write(np.clip(np.asarray(x[a: a + WRITE_CHUNK], dtype=np.float64), -1.0, 1.0))
        except sf.LibsndfileError as e:
            # libsndfile's "System error.": the system refused a write (a full disk, a
            # quota, a file-size limit); it does not say which
            raise OutputFileError(str(path), f"the system refused to write it ({e.error_string.rstrip('.')}: "
                                  "a full disk, a quota or a file-size limit)") from None


def read_pre_roll_s(path: str | Path) -> float:
    """The pre-roll ``write_audio`` wrote into ``path`` (s); 0 when the file has none."""
    try:
        with sf.SoundFile(str(path)) as f:
            c = f.comment or ""
    except (RuntimeError, sf.LibsndfileError):
        return 0.0
    if c.startswith(PRE_ROLL_TAG):
        try:
            return max(0.0, float(c[len(PRE_ROLL_TAG):].split()[0]))
        except (ValueError, IndexError):
            return 0.0
    return 0.0
