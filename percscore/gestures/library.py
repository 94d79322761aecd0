"""Gesture libraries: labelled takes of mallet-tip motion and the units cut from them.

A library holds *takes*: continuous tip trajectories of one hand playing one label
(grip × mode × location × hand) at 250 Hz, with every impact marked.  Units are cut from
takes around each interior impact (the first and last strokes of a take are never units:
players test the mallet at the start and exaggerate at the end, §4.3.1/appendix B); a
unit keeps the motion from the previous impact to the next, so both extractions of the
thesis are possible:

* beat-to-beat (impact to impact, §4.3.1): ``unit.beat_to_beat()`` (the preparation of
  the unit's stroke), and the retraction ``unit.pos[unit.i_impact:]``;
* beat-centered (articulation point to articulation point, §6.1):
  ``unit.beat_centered()``; its ±60 ms impact profile is ``unit.profile()``.

File format (``.lib``, an NPZ archive; equal libraries give equal bytes):

==================  ===========  ==========================================================
array               shape/dtype  meaning
==================  ===========  ==========================================================
format              () str       ``"percscore.gestures/1"``
meta                () str       JSON: name, description, rate_hz, frame, calibration,
                                 and for a generated library the command that made it
take_grip/mode/     (K,) str     labels of each take
location/hand/name
take_origin         (K, 3) f8    m, lab position the take's samples are relative to
take_offset         (K+1,) i8    take k is samples take_offset[k]:take_offset[k+1] of pos_q
pos_q               (S, 3) i2    tip position - origin, in units of 0.1 mm
impact_offset       (K+1,) i8    take k's impacts are impact_index[impact_offset[k]:...]
impact_index        (M,) i8      sample index of an impact within its take
==================  ===========  ==========================================================

Frame of every take: x = performer's right, y = forward (towards the drum), z = up,
heights absolute in metres (the bundled library has the heads at 0.74 m).
"""

from __future__ import annotations

import io
import json
from collections import Counter
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from importlib import resources
from pathlib import Path
from typing import Iterable

import numpy as np

from percscore.errors import Diagnostic, PercscoreError
from percscore.io import NPZ_MAGIC
from percscore.gestures.constants import PROFILE_HALF_S, RATE_HZ
from percscore.types import GRIPS, HANDS, LOCATIONS, MODES

FORMAT = "percscore.gestures/1"
# What makes a library, for the errors that meet something else.
LIBRARY_HINT = "make one with 'percscore library import' (motion capture) or 'percscore library merge'"
QUANTUM_M = 1e-4  # 0.1 mm: far below marker noise, and ±3.2 m fits in int16
BUNDLED_NAME = "default.lib"
# A .lib stores 3 int16 per frame: 10 hours of 250 Hz capture is 10 * 3600 * 250 * 6 B =
# 54 MB before compression, so 256 MB refuses only a file that is not a library.
MAX_LIBRARY_BYTES = 256 * 1024 * 1024


@dataclass(frozen=True)
class Take:
    """One recorded (or modelled) roll of one hand.

    pos : (T, 3) m, tip positions in the library frame; impacts : (M,) sample indices.
    """

    grip: str
    mode: str
    location: str
    hand: str
    pos: np.ndarray
    impacts: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        for value, allowed, what in ((self.grip, GRIPS, "grip"), (self.mode, MODES, "mode"),
                                     (self.location, LOCATIONS, "location"), (self.hand, HANDS, "hand")):
            if value not in allowed:
                raise ValueError(f"bad {what} {value!r}")
        if self.pos.ndim != 2 or self.pos.shape[1] != 3:
            raise ValueError(f"take pos has shape {self.pos.shape}, expected (T, 3)")

    @property
    def label(self) -> tuple[str, str, str, str]:
        return (self.grip, self.mode, self.location, self.hand)


@dataclass(frozen=True)
class GestureUnit:
    """A stroke with its context: tip motion from the previous impact to the next.

    pos : (N, 3) m; ``pos[0]`` and ``pos[-1]`` are the neighbouring impacts of the same hand,
    ``pos[i_impact]`` is this unit's impact (a local minimum of the height).  Provenance:
    ``take`` is the name of the take it was cut from (for an imported take, the capture file
    and hand), ``take_stroke`` the 0-based index of its impact among the take's impacts.
    """

    id: str
    grip: str
    mode: str
    location: str
    hand: str
    pos: np.ndarray = field(repr=False)
    i_impact: int
    rate_hz: float = RATE_HZ
    take: str = ""
    take_stroke: int = -1

    @property
    def source(self) -> str:
        """Where the unit comes from, for messages: "stroke 4 of take 'Rim/VerticalRim/left1.csv:L'"."""
        return f"stroke {self.take_stroke + 1} of take {self.take!r}" if self.take else f"stroke {self.take_stroke + 1}"

    @property
    def label(self) -> tuple[str, str, str, str]:
        return (self.grip, self.mode, self.location, self.hand)

    @property
    def impact_point(self) -> np.ndarray:
        return self.pos[self.i_impact]

    @property
    def pre_s(self) -> float:
        """Beat-centered preparation: impact minus the articulation point before it (s)."""
        return self.i_impact / 2.0 / self.rate_hz

    @property
    def post_s(self) -> float:
        """Beat-centered retraction: the articulation point after the impact minus it (s)."""
        return (len(self.pos) - 1 - self.i_impact) / 2.0 / self.rate_hz

    def beat_to_beat(self) -> np.ndarray:
        """(n, 3) the preparation, previous impact to this impact, both included."""
        return self.pos[: self.i_impact + 1]

    def beat_centered(self) -> np.ndarray:
        """(n, 3) from the midpoint before the impact to the midpoint after it."""
        a = self.i_impact // 2
        b = self.i_impact + (len(self.pos) - 1 - self.i_impact) // 2
        return self.pos[a: b + 1]

    def profile(self) -> np.ndarray:
        """(n, 3) the ±60 ms around the impact (§4.3.4)."""
        k = int(round(PROFILE_HALF_S * self.rate_hz))
        return self.pos[max(0, self.i_impact - k): self.i_impact + k + 1]


@dataclass(frozen=True)
class GestureLibrary:
    """Takes plus their metadata; ``units`` are cut from the takes on first use."""

    takes: tuple[Take, ...]
    rate_hz: float = RATE_HZ
    name: str = ""
    description: str = ""
    meta: dict = field(default_factory=dict, compare=False, repr=False)
    source: str = field(default="", compare=False)

    @cached_property
    def units(self) -> tuple[GestureUnit, ...]:
        out: list[GestureUnit] = []
        counters: Counter = Counter()
        for take in self.takes:
            imp = np.asarray(take.impacts, dtype=np.int64)
            for i in range(1, len(imp) - 1):
                n = counters[take.label]
                counters[take.label] += 1
                uid = "/".join(take.label) + f"/{n:02d}"
                out.append(GestureUnit(
                    id=uid, grip=take.grip, mode=take.mode, location=take.location, hand=take.hand,
                    pos=take.pos[imp[i - 1]: imp[i + 1] + 1], i_impact=int(imp[i] - imp[i - 1]),
                    rate_hz=self.rate_hz, take=take.name, take_stroke=i))
        return tuple(out)

    @cached_property
    def _by_id(self) -> dict[str, GestureUnit]:
        return {u.id: u for u in self.units}

    def unit(self, unit_id: str) -> GestureUnit | None:
        """The unit of this id (a plan's ``~mirrored`` suffix is ignored), or None."""
        return self._by_id.get(unit_id.split("~", 1)[0])

    @cached_property
    def _by_label(self) -> dict[tuple[str, str, str, str], tuple[GestureUnit, ...]]:
        d: dict[tuple[str, str, str, str], list[GestureUnit]] = {}
        for u in self.units:
            d.setdefault(u.label, []).append(u)
        return {k: tuple(v) for k, v in d.items()}

    def select(self, grip: str, mode: str, location: str, hand: str) -> tuple[GestureUnit, ...]:
        """Units with exactly this label (possibly none)."""
        return self._by_label.get((grip, mode, location, hand), ())

    def labels(self) -> list[tuple[str, str, str, str]]:
        return sorted(self._by_label)

    def units_for(self, *, grip: str | None = None, mode: str | None = None) -> list[GestureUnit]:
        return [u for u in self.units if (grip is None or u.grip == grip) and (mode is None or u.mode == mode)]

    # --- summary ----------------------------------------------------------------------
    def info(self) -> dict:
        """Counts per label, sample rate and mean beat-to-beat heights per grip (m)."""
        counts = {"/".join(k): len(v) for k, v in sorted(self._by_label.items())}
        heights = {}
        for grip in GRIPS:
            us = self.units_for(grip=grip)
            if us:
                z = np.concatenate([u.beat_to_beat()[:-1, 2] for u in us])
                heights[grip] = {"mean_height_m": float(z.mean()), "max_height_m": float(z.max()),
                                 "units": len(us)}
        return {"name": self.name, "description": self.description, "rate_hz": self.rate_hz,
                "takes": len(self.takes), "units": len(self.units), "counts": counts, "grips": heights}

    # --- file IO ----------------------------------------------------------------------
    def to_bytes(self) -> bytes:
        """The ``.lib`` file's bytes (deterministic: equal libraries give equal bytes)."""
        K = len(self.takes)
        origins = np.zeros((K, 3))
        chunks, offsets, imp, imp_off = [], [0], [], [0]
        for k, t in enumerate(self.takes):
            # (+ 0.0 turns -0.0 into 0.0, so load + save gives the same bytes)
            origin = np.round(t.pos[int(t.impacts[0])] if len(t.impacts) else t.pos[0], 4) + 0.0
            origins[k] = origin
            q = np.round((t.pos - origin) / QUANTUM_M)
            if np.abs(q).max(initial=0) > np.iinfo(np.int16).max:
                raise PercscoreError(f"take {t.name or k}: motion spans more than ±3.2 m from its first impact")
            chunks.append(q.astype(np.int16))
            offsets.append(offsets[-1] + len(t.pos))
            imp.extend(int(i) for i in t.impacts)
            imp_off.append(len(imp))
        meta = dict(self.meta)
        meta.update(name=self.name, description=self.description, rate_hz=self.rate_hz)
        arrays = dict(
            format=np.array(FORMAT), meta=np.array(json.dumps(meta, sort_keys=True)),
            take_grip=np.array([t.grip for t in self.takes], dtype="U16"),
            take_mode=np.array([t.mode for t in self.takes], dtype="U16"),
            take_location=np.array([t.location for t in self.takes], dtype="U16"),
            take_hand=np.array([t.hand for t in self.takes], dtype="U1"),
            take_name=np.array([t.name for t in self.takes]) if K else np.zeros(0, dtype="U1"),
            take_origin=origins, take_offset=np.array(offsets, dtype=np.int64),
            pos_q=np.concatenate(chunks) if chunks else np.zeros((0, 3), dtype=np.int16),
            impact_offset=np.array(imp_off, dtype=np.int64), impact_index=np.array(imp, dtype=np.int64),
        )
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        return buf.getvalue()

    def save(self, path: str | Path) -> None:
        from percscore.io import atomic_write_bytes

        atomic_write_bytes(path, self.to_bytes())

    @classmethod
    def from_bytes(cls, data: bytes, *, source: str = "") -> "GestureLibrary":
        where = source or "<library>"
        if not data.startswith(NPZ_MAGIC):
            # numpy would take it for a pickle, and say so
            what = "a score" if where.lower().endswith(".pscore") else "not an .npz archive"
            raise PercscoreError(Diagnostic(file=where, line=0, col=0,
                                            message=f"cannot read gesture library: {what}", hint=LIBRARY_HINT))
        try:
            with np.load(io.BytesIO(data), allow_pickle=False) as z:
                if "format" not in z.files or str(z["format"]) != FORMAT:
                    raise ValueError("not a percscore gesture library")
                meta = json.loads(str(z["meta"]))
                off, ioff = z["take_offset"], z["impact_offset"]
                pos_q, imps, origins = z["pos_q"], z["impact_index"], z["take_origin"]
                takes = tuple(
                    Take(grip=str(z["take_grip"][k]), mode=str(z["take_mode"][k]),
                         location=str(z["take_location"][k]), hand=str(z["take_hand"][k]),
                         pos=pos_q[off[k]:off[k + 1]].astype(np.float64) * QUANTUM_M + origins[k],
                         impacts=imps[ioff[k]:ioff[k + 1]].copy(), name=str(z["take_name"][k]))
                    for k in range(len(off) - 1))
        except (ValueError, KeyError, OSError, EOFError) as e:
            raise PercscoreError(Diagnostic(file=where, line=0, col=0, message=f"cannot read gesture library ({e})",
                                            hint=LIBRARY_HINT)) from None
        return cls(takes=takes, rate_hz=float(meta["rate_hz"]), name=meta.get("name", ""),
                   description=meta.get("description", ""), meta=meta, source=source)

    @classmethod
    def load(cls, path: str | Path) -> "GestureLibrary":
        from percscore.io import InputFileError, read_input

        try:
            data = read_input(path, limit=MAX_LIBRARY_BYTES, what="gesture library")
        except InputFileError as e:
            raise PercscoreError(Diagnostic(file=str(path), line=0, col=0, message=f"cannot open gesture library: {e.message}",
                                            hint=e.hint)) from None
        return cls.from_bytes(data, source=str(path))


def merge(libraries: Iterable[GestureLibrary], *, name: str | None = None, description: str = "",
          sources: Iterable[str] = ()) -> GestureLibrary:
    """One library holding the takes of all, in order (deterministic).  Libraries with
    different sample rates or frames cannot be merged (PercscoreError naming them)."""
    libs = list(libraries)
    names = [str(s) for s in sources] or [lib.source or lib.name or f"library {i + 1}" for i, lib in enumerate(libs)]
    if not libs:
        raise PercscoreError("nothing to merge")
    for key, what, unit in (("rate_hz", "sample rate", " Hz"), ("frame", "frame", "")):
        values = [(lib.rate_hz if key == "rate_hz" else lib.meta.get("frame")) for lib in libs]
        known = {v for v in values if v is not None}
        if len(known) > 1:
            said = ", ".join(f"{n}: {v:g}{unit}" if key == "rate_hz" else f"{n}: {v!r}" for n, v in zip(names, values))
            raise PercscoreError(f"cannot merge libraries with different {what}s ({said})")
    frame = next((lib.meta["frame"] for lib in libs if lib.meta.get("frame")), None)
    return GestureLibrary(takes=tuple(t for lib in libs for t in lib.takes), rate_hz=libs[0].rate_hz,
                          name=name if name is not None else " + ".join(lib.name or n for lib, n in zip(libs, names)),
                          description=description or "merged from " + ", ".join(Path(n).name for n in names),
                          meta={"frame": frame} if frame else {})


def bundled_path() -> resources.abc.Traversable:
    return resources.files("percscore") / "data" / "gestures" / BUNDLED_NAME


@lru_cache(maxsize=1)
def bundled() -> GestureLibrary:
    """The default library shipped with percscore (modelled, not captured: docs/gestures.md)."""
    return GestureLibrary.from_bytes(bundled_path().read_bytes(), source="<bundled>")


# --- the modelled default library ------------------------------------------------------

DEFAULT_SEED = 20091204  # the thesis's defence year and month, any fixed number would do
DEFAULT_IMPACTS_PER_TAKE = 10  # 8 units per label: the first and last strokes are dropped


def generate_default(seed: int = DEFAULT_SEED, impacts_per_take: int = DEFAULT_IMPACTS_PER_TAKE) -> GestureLibrary:
    """Model one take per label with ``percscore.gestures.model`` (seeded, deterministic)."""
    from percscore.gestures import model

    takes = []
    for gi, grip in enumerate(GRIPS):
        for mi, mode in enumerate(MODES):
            for li, location in enumerate(LOCATIONS):
                for hi, hand in enumerate(HANDS):
                    rng = np.random.default_rng([seed, gi, mi, li, hi])
                    pos, imp = model.generate_take(grip, mode, location, hand,
                                                   n_impacts=impacts_per_take, rng=rng)
                    takes.append(Take(grip=grip, mode=mode, location=location, hand=hand, pos=pos,
                                      impacts=imp, name=f"model/{grip}/{mode}/{location}/{hand}"))
    return GestureLibrary(
        takes=tuple(takes), rate_hz=RATE_HZ, name="percscore default (modelled)",
        description=("Modelled, not captured: French strokes fitted per mode to a real timpanist's "
                     "capture (measured-references.md §1), German strokes on Bouenard 2009, TAB 4.3 "
                     "and §4.1.3/§4.3 (see docs/gestures.md)."),
        meta={"seed": seed, "model": "percscore.gestures.model", "frame": "x right, y forward, z up; m",
              "command": (f"python tools/make_gesture_library.py --seed {seed}"
                          if impacts_per_take == DEFAULT_IMPACTS_PER_TAKE
                          else f"percscore.gestures.library.generate_default({seed}, {impacts_per_take})")},
    )
