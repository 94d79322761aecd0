"""Analysis of timpani gestures, after the thesis's chapter 4.

Features (§4.3.2, FIG 4.8): per stroke, a 16-dimensional vector of eight extrema and the
instants at which they occur, computed on the tip *height* only:

====  =========================================================================
idx   feature
====  =========================================================================
0, 1  E1 phase, height (m): the highest point in the first 40 % of the beat-to-beat
      preparation (previous impact of the same hand -> this impact)
2, 3  E2 phase, height: the lowest point between E1 and E3 (the air-beat / the rest)
4, 5  E3 phase, height: the highest point in the last 50 %
6, 7  time (s, from the impact), value (m/s) of the most negative vertical velocity in
      the 60 ms before the impact (the arrival)
8, 9  time, value of the largest vertical velocity in the 60 ms after it (the leave)
10,11 time, value (m/s²) of the lowest vertical acceleration in [-60, -8) ms (the push)
12,13 time, value of the largest acceleration in [-8, +8] ms (the bounce)
14,15 time, value of the lowest acceleration in (+8, +60] ms (the braking of the rebound)
====  =========================================================================

Phases are fractions of the beat-to-beat gesture; velocity and acceleration are central
differences of the height at the sample rate (no smoothing), as for captured data.

Public functions (the evaluation stage classifies *simulated* strokes with these):

``stroke_features(height, impact_times, *, rate_hz=250.0, t0=0.0, refine=False) -> (K-1, 16)``
    One row per impact after the first (row k describes the stroke at ``impact_times[k+1]``).
    ``height`` (T,) m sampled at ``rate_hz`` from ``t0`` s; the profile columns (6-15) of a
    stroke whose ±60 ms window leaves the series are NaN (the classifiers skip such rows).  ``refine=True`` snaps each impact to the lowest sample within
    ±8 ms (for contact onsets reported by a simulator).
``unit_features(unit) -> (16,)`` and ``library_features(library, grip=None) -> (X, labels)``.
``fit_mode_classifier(library, grip, *, kind="svm", features="thesis") -> ModeClassifier``
    (``.predict(X)`` takes (N, 16) rows and returns mode names; RBF-SVM with scikit-learn's
    default parameters on standardised features; ``features="thesis"``: the thesis's subset,
    velocity+acceleration for French, position+acceleration for German (§4.3.4);
    ``features="robust"``: E1-E3 heights and the arrival/leave speeds only, which transfer
    to simulated strokes, whose contact accelerations come from the simulated membrane).
``fit_grip_classifier(library, *, kind="svm") -> ModeClassifier`` (position extrema, §4.3.3).
``grip_stats(library) -> dict``: the statistics of TAB 4.3 per grip.
``evaluate(library, *, repeats=10, seed=0) -> dict``: the recognition protocol of §4.3.3-4
    (RBF-SVM and k-NN; train on 1/8 for grips, 1/4 for modes within a grip; repeated seeded
    stratified splits), with confusion matrices like TAB 4.4-4.9, plus the SVM on the
    robust subset (``robust_mode_accuracy``).
``analyze_trajectory(traj, library=None, *, features="thesis") -> dict``: per-stroke
    recognised grip and mode of a TipTrajectory, and its TAB 4.3 statistics per hand.

A recogniser that knows the tempo (the evaluation's ``simulated_mode_accuracy_tempo``; see the
section at the end and docs/gestures.md):

``fit_tempo_mode_classifier(library, grip, *, seed=0) -> TempoModeClassifier``
    RBF-SVM trained on ``planned_training_set`` (the planner's own strokes of seeded
    synthetic scores over a grid of tempi, dynamics and modes); ``.predict(X)`` on (N, 23)
    ``tempo_features`` rows; cached per library content for the process.
``tempo_features(height, impact_times, score_times, intensities, *, unit_duration_s, ...)``
    (K-1, 23): the scale-normalised ±40 ms height profile without the contact samples, the
    normalised robust extrema, log inter-onset intervals before/after (TEMPO_FEATURE_NAMES).
``planned_mode_recognition(timeline, traj, classifier) -> (recognised, counted)`` on a plan.
``training_timelines(library, grip, *, seed=0, scores, strokes) -> [Timeline]``: the seeded
    synthetic scores both tempo-aware recognisers are trained on.  The evaluation's headline
    recogniser (``percscore.evaluation.recognition``) trains the same SVM on the rows of
    these scores *simulated* (the physics stage is not this stage's to import).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from percscore.gestures.constants import (GRIP_TRAIN_FRACTION, MODE_TRAIN_FRACTION, PROFILE_HALF_S,
                                          RATE_HZ, TAB_4_3)
from percscore.gestures.library import GestureLibrary, GestureUnit
from percscore.types import GRIPS, MODES

N_FEATURES = 16
POSITION = (0, 1, 2, 3, 4, 5)
VELOCITY = (6, 7, 8, 9)
ACCELERATION = (10, 11, 12, 13, 14, 15)
FEATURE_NAMES = ("E1_t", "E1_z", "E2_t", "E2_z", "E3_t", "E3_z",
                 "vmin_t", "vmin", "vmax_t", "vmax",
                 "a_push_t", "a_push", "a_bounce_t", "a_bounce", "a_brake_t", "a_brake")
# Feature subsets of the thesis: grips on position extrema (TAB 4.4), French modes on
# velocity + acceleration (TAB 4.5), German modes on position + acceleration (TAB 4.6).
GRIP_FEATURES = POSITION
MODE_FEATURES = {"french": VELOCITY + ACCELERATION, "german": POSITION + ACCELERATION}
# For strokes played by a simulator: the extrema *values* a tracking controller reproduces
# (E1-E3 heights, arrival and leave speeds), without their instants and without the contact
# accelerations, which come from the simulated mallet-membrane contact rather than from the
# gesture.  Measured: 93.8 % (French) / 97.0 % (German) on the bundled library with the
# thesis's 1/4 protocol, and 96 % on the simulated French validation exercises, where the
# thesis subset transfers at under 10 % (docs/decisions/0016-simulated-mode-recognition.md).
ROBUST_MODE_FEATURES = (1, 3, 5, 7, 9)
FEATURE_SETS = ("thesis", "robust")
BOUNCE_HALF_S = 0.008
KNN_NEIGHBOURS = 5
# Samples within this of the lowest point belong to the mallet's contact with the head (the
# tip rests on it 3-6 ms, one or two samples at 250 Hz); an impact is the contact's onset.
CONTACT_TOLERANCE_M = 0.001


def contact_onset(height: np.ndarray, i: int, half: int) -> int:
    """Index of the contact onset near sample ``i``: from the lowest sample within ±``half``
    samples, back to the first of the run of samples within CONTACT_TOLERANCE_M of it."""
    z = np.asarray(height)
    lo, hi = max(0, i - half), min(len(z), i + half + 1)
    j = lo + int(np.argmin(z[lo:hi]))
    floor = z[j]
    while j > 0 and z[j - 1] - floor <= CONTACT_TOLERANCE_M:  # the contact may start earlier
        j -= 1
    return j


def _extrema(g: np.ndarray) -> np.ndarray:
    """(6,) E1..E3 phase/height of one beat-to-beat gesture g (n+1,) (impact to impact)."""
    n = len(g) - 1
    ph = np.arange(n + 1) / n
    i1 = int(np.argmax(np.where((ph > 0) & (ph <= 0.4), g, -np.inf)))
    i3 = int(np.argmax(np.where((ph >= 0.5) & (ph < 1), g, -np.inf)))
    i2 = i1 + int(np.argmin(g[i1:i3 + 1]))
    return np.array([ph[i1], g[i1], ph[i2], g[i2], ph[i3], g[i3]])


def _profile(z: np.ndarray, i: int, rate_hz: float) -> np.ndarray:
    """(10,) velocity/acceleration extrema of the ±60 ms around sample i of z."""
    k = int(round(PROFILE_HALF_S * rate_hz))
    b = max(1, int(round(BOUNCE_HALF_S * rate_hz)))
    if i - k - 2 < 0 or i + k + 2 >= len(z):
        return np.full(10, np.nan)
    seg = z[i - k - 2: i + k + 3]
    v = np.gradient(seg) * rate_hz
    a = np.gradient(v) * rate_hz
    v, a = v[2:-2], a[2:-2]  # samples -k..k
    lag = (np.arange(-k, k + 1)) / rate_hz
    c = k  # index of the impact

    def pick(arr: np.ndarray, lo: int, hi: int, fn) -> tuple[float, float]:
        j = lo + int(fn(arr[lo:hi]))
        return lag[j], arr[j]

    out = [*pick(v, 0, c + 1, np.argmin), *pick(v, c, 2 * k + 1, np.argmax),
           *pick(a, 0, c - b, np.argmin), *pick(a, c - b, c + b + 1, np.argmax),
           *pick(a, c + b + 1, 2 * k + 1, np.argmin)]
    return np.array(out, dtype=float)


def stroke_features(height: np.ndarray, impact_times: Sequence[float], *, rate_hz: float = RATE_HZ,
                    t0: float = 0.0, refine: bool = False) -> np.ndarray:
    """(K-1, 16) features of each stroke after the first (see the module docstring).

    height : (T,) m, tip height sampled at ``rate_hz`` starting at ``t0`` s;
    impact_times : (K,) s, the impacts of *one hand*, increasing.
    """
    z = np.asarray(height, dtype=float)
    idx = [int(round((float(t) - t0) * rate_hz)) for t in impact_times]
    if refine:
        w = max(1, int(round(BOUNCE_HALF_S * rate_hz)))
        idx = [contact_onset(z, i, w) if 0 <= i < len(z) else i for i in idx]
    rows = []
    for a, b in zip(idx[:-1], idx[1:]):
        if a < 0 or b >= len(z) or b - a < 4:
            rows.append(np.full(N_FEATURES, np.nan))
            continue
        rows.append(np.concatenate([_extrema(z[a: b + 1]), _profile(z, b, rate_hz)]))
    return np.array(rows).reshape(-1, N_FEATURES)


def unit_features(unit: GestureUnit) -> np.ndarray:
    """(16,) features of a library unit (its preparation and its impact profile)."""
    return stroke_features(unit.pos[:, 2], [0.0, unit.i_impact / unit.rate_hz], rate_hz=unit.rate_hz)[0]


def library_features(library: GestureLibrary, grip: str | None = None) -> tuple[np.ndarray, list[GestureUnit]]:
    """(N, 16) features of every unit (of one grip, if given) and the units in the same order."""
    units = library.units_for(grip=grip)
    X = np.array([unit_features(u) for u in units]).reshape(-1, N_FEATURES)
    return X, units


# --- statistics of TAB 4.3 ------------------------------------------------------------------

def _gesture_stats(gestures: list[np.ndarray]) -> dict[str, float]:
    z = np.concatenate([g[:-1] for g in gestures])
    ext = np.array([_extrema(g) for g in gestures])
    out = {"M": float(z.mean()), "Var": float(z.var()), "SD": float(z.std()),
           "RoM": float(np.mean([g.max() - g.min() for g in gestures])), "n": len(gestures)}
    for e in range(3):
        out[f"E{e + 1}_t"] = float(ext[:, 2 * e].mean())
        out[f"E{e + 1}_z"] = float(ext[:, 2 * e + 1].mean())
    return out


def grip_stats(library: GestureLibrary) -> dict[str, dict[str, float]]:
    """TAB 4.3 per grip over the units' beat-to-beat gestures: mean height ``M`` (m), its
    variance ``Var`` (m²) and standard deviation ``SD`` (m), mean range of motion ``RoM`` (m),
    and the mean phase ``E*_t`` / height ``E*_z`` (m) of the extrema."""
    out = {}
    for grip in GRIPS:
        gs = [u.beat_to_beat()[:, 2] for u in library.units_for(grip=grip)]
        if gs:
            out[grip] = _gesture_stats(gs)
    return out


def trajectory_stats(height: np.ndarray, impact_times: Sequence[float], *, rate_hz: float = RATE_HZ) -> dict[str, float]:
    """TAB 4.3 statistics of one hand's series between its consecutive impacts."""
    idx = [int(round(t * rate_hz)) for t in impact_times]
    gs = [np.asarray(height)[a: b + 1] for a, b in zip(idx[:-1], idx[1:]) if b - a >= 4 and b < len(height)]
    return _gesture_stats(gs) if gs else {}


# --- classifiers ----------------------------------------------------------------------------

@dataclass(frozen=True)
class ModeClassifier:
    """A fitted classifier over 16-dim stroke features (it picks its own feature subset)."""

    columns: tuple[int, ...]
    classes: tuple[str, ...]
    model: object  # a fitted scikit-learn Pipeline

    def predict(self, features: np.ndarray) -> np.ndarray:
        """features : (N, 16) or (16,) -> (N,) class names."""
        X = np.atleast_2d(np.asarray(features, dtype=float))[:, list(self.columns)]
        return np.asarray(self.model.predict(X))


def _svm():
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    # Default RBF parameters, as the thesis (§4.3.5.2: "no optimization process").
    return make_pipeline(StandardScaler(), SVC(kernel="rbf"))


def _knn(n_train: int = KNN_NEIGHBOURS):
    from sklearn.neighbors import KNeighborsClassifier
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    return make_pipeline(StandardScaler(), KNeighborsClassifier(n_neighbors=max(1, min(KNN_NEIGHBOURS, n_train))))


def _model(kind: str, n_train: int):
    return _svm() if kind == "svm" else _knn(n_train)


@dataclass(frozen=True)
class _OneClass:
    """What a classifier trained on a single class is: that class, whatever the input
    (scikit-learn refuses to fit one)."""

    label: str

    def predict(self, X: np.ndarray) -> np.ndarray:
        return np.full(len(X), self.label, dtype=object)


def _fit(kind: str, X: np.ndarray, y: np.ndarray):
    classes = sorted(set(y.tolist()))
    if len(classes) == 1:
        return _OneClass(classes[0])
    return _model(kind, len(y)).fit(X, y)


def fit_mode_classifier(library: GestureLibrary, grip: str, *, kind: str = "svm",
                        features: str = "thesis") -> ModeClassifier:
    """Train on every unit of ``grip`` in the library; classes are the modes it holds.

    ``features``: ``"thesis"`` (the subsets of §4.3.4) or ``"robust"``
    (``ROBUST_MODE_FEATURES``, for strokes from a simulator).
    """
    X, units = library_features(library, grip)
    if not units:
        raise ValueError(f"the library has no {grip} units")
    if features not in FEATURE_SETS:
        raise ValueError(f"features must be one of {FEATURE_SETS}")
    y = np.array([u.mode for u in units])
    cols = MODE_FEATURES[grip] if features == "thesis" else ROBUST_MODE_FEATURES
    model = _fit(kind, X[:, list(cols)], y)
    return ModeClassifier(columns=cols, classes=tuple(sorted(set(y))), model=model)


def fit_grip_classifier(library: GestureLibrary, *, kind: str = "svm") -> ModeClassifier:
    X, units = library_features(library)
    if not units:
        raise ValueError("the library has no units")
    y = np.array([u.grip for u in units])
    model = _fit(kind, X[:, list(GRIP_FEATURES)], y)
    return ModeClassifier(columns=GRIP_FEATURES, classes=tuple(sorted(set(y))), model=model)


def _recognition(X: np.ndarray, y: np.ndarray, classes: list[str], train_fraction: float, kind: str,
                 repeats: int, seed: int) -> dict | None:
    """Mean accuracy and row-normalised confusion (fractions) over seeded stratified splits;
    None when some class has too few units to be both trained on and queried."""
    from sklearn.model_selection import StratifiedShuffleSplit

    ok = ~np.isnan(X).any(axis=1)
    X, y = X[ok], y[ok]
    n_train = max(len(classes), int(round(train_fraction * len(y))))
    counts = [int(np.sum(y == c)) for c in classes]
    if min(counts) < 2 or len(y) - n_train < len(classes):
        return None
    conf = np.zeros((len(classes), len(classes)))
    accs = []
    split = StratifiedShuffleSplit(n_splits=repeats, train_size=n_train, random_state=seed)
    for tr, te in split.split(X, y):
        m = _model(kind, len(tr)).fit(X[tr], y[tr])
        pred = m.predict(X[te])
        accs.append(float(np.mean(pred == y[te])))
        for a, p in zip(y[te], pred):
            conf[classes.index(a), classes.index(p)] += 1
    conf = conf / np.maximum(conf.sum(axis=1, keepdims=True), 1)
    return {"accuracy": float(np.mean(accs)), "accuracy_sd": float(np.std(accs)), "classes": classes,
            "matrix": conf.tolist(), "queries_per_split": int(len(y) - round(train_fraction * len(y)))}


def evaluate(library: GestureLibrary, *, repeats: int = 10, seed: int = 0) -> dict:
    """The thesis's recognition protocol and TAB 4.3 statistics on a library.

    Returns ``{"grip_accuracy", "mode_accuracy": {grip: ...}, "knn": {...}, "confusion":
    {"svm_grips", "svm_modes_<grip>", "knn_grips", ...}, "stats": grip_stats, "reference":
    TAB 4.3}`` with accuracies as fractions.
    """
    out: dict = {"confusion": {}, "mode_accuracy": {}, "knn": {"mode_accuracy": {}},
                 "stats": grip_stats(library), "reference": TAB_4_3, "repeats": repeats, "seed": seed}
    X, units = library_features(library)
    grips = sorted({u.grip for u in units}, key=GRIPS.index)
    out["grip_accuracy"] = out["knn"]["grip_accuracy"] = None
    if len(grips) == 2:
        y = np.array([u.grip for u in units])
        for kind in ("svm", "knn"):
            r = _recognition(X[:, list(GRIP_FEATURES)], y, grips, GRIP_TRAIN_FRACTION, kind, repeats, seed)
            if r:
                out["confusion"][f"{kind}_grips"] = r
            (out if kind == "svm" else out["knn"])["grip_accuracy"] = r["accuracy"] if r else None
        if out["grip_accuracy"] is None:
            out["grip_accuracy_reason"] = ("not measurable: too few units of a grip to train on "
                                           f"{GRIP_TRAIN_FRACTION:.3g} of them and query the rest")
    else:
        out["grip_accuracy_reason"] = ("not measurable: the library holds one grip (" + ", ".join(grips) + ")"
                                       if grips else "not measurable: the library has no units")
    for grip in grips:
        sel = [i for i, u in enumerate(units) if u.grip == grip]
        y = np.array([units[i].mode for i in sel])
        modes = sorted(set(y), key=MODES.index)
        if len(modes) < 2:
            continue
        r = _recognition(X[sel][:, list(ROBUST_MODE_FEATURES)], y, modes, MODE_TRAIN_FRACTION, "svm", repeats, seed)
        if r is not None:
            out["confusion"][f"svm_modes_{grip}_robust"] = r
            out.setdefault("robust_mode_accuracy", {})[grip] = r["accuracy"]
        Xg = X[sel][:, list(MODE_FEATURES[grip])]
        for kind in ("svm", "knn"):
            r = _recognition(Xg, y, modes, MODE_TRAIN_FRACTION, kind, repeats, seed)
            if r is None:
                continue
            out["confusion"][f"{kind}_modes_{grip}"] = r
            (out["mode_accuracy"] if kind == "svm" else out["knn"]["mode_accuracy"])[grip] = r["accuracy"]
    return out


# --- trajectories (planned or simulated) ----------------------------------------------------

def analyze_trajectory(traj, library: GestureLibrary | None = None, *, features: str = "thesis") -> dict:
    """Features, TAB 4.3 statistics and recognised grip/mode of each stroke of a TipTrajectory.

    The classifiers are trained on ``library`` (default: the bundled one).  A stroke is
    described by its hand's beat-to-beat preparation from the previous impact, so each
    hand's first stroke has no row.  Returns ``{"stats": {hand: {...}}, "strokes": [{"stroke",
    "hand", "grip", "mode", "features"}]}``.
    """
    from percscore.gestures.library import bundled

    lib = library or bundled()
    grip_clf = fit_grip_classifier(lib)
    mode_clf = {g: fit_mode_classifier(lib, g, features=features) for g in GRIPS if lib.units_for(grip=g)}
    out: dict = {"stats": {}, "strokes": []}
    if len(grip_clf.classes) < 2:
        out["grip_recognition"] = f"not measurable: the library holds one grip ({grip_clf.classes[0]})"
    for h, hand in enumerate(traj.hands):
        sel = np.flatnonzero(np.asarray(traj.impact_hand) == h)
        if len(sel) < 2:
            continue
        times = np.asarray(traj.impact_t)[sel]
        z = traj.tip[h, :, 2]
        out["stats"][hand] = trajectory_stats(z, times, rate_hz=traj.rate_hz)
        X = stroke_features(z, times, rate_hz=traj.rate_hz)
        for k, row in zip(sel[1:], X):
            if np.isnan(row).any():
                continue
            grip = str(grip_clf.predict(row)[0])
            mode = str(mode_clf[grip].predict(row)[0]) if grip in mode_clf else None
            out["strokes"].append({"stroke": int(traj.impact_stroke[k]), "hand": hand, "grip": grip,
                                   "mode": mode, "features": dict(zip(FEATURE_NAMES, map(float, row)))})
    out["strokes"].sort(key=lambda d: d["stroke"])
    return out


# --- a mode recogniser that knows the tempo -------------------------------------------------
#
# The library SVMs above are the thesis's protocol: trained and tested on strokes at the
# capture tempo (each hand about once every 1-1.8 s).  The planner does not play a unit as
# captured when the score is faster: it compresses the whole stroke in time and lowers it
# (plan.py, step 3), and it scales every unit to the marking's arrival speed.  A roll's legato stroke at 0.2 s per hand is a third of the library's
# stroke, and the E1-E3 heights and speeds of the robust subset then read as piston or accent
# (48 % of the planned example targets recognised).  Those features are not shape but size,
# and size is what the tempo and the dynamic change.
#
# The recogniser below keeps the mode in what the planner leaves alone: the tip height in the
# ±TEMPO_PROFILE_HALF samples around the impact (less the contact's own samples) (the unit's own beat-centered profile, never
# time-warped down to inter-onset intervals of ~0.2 s) divided by the excursion scale the
# planner applied (dynamic x tempo, ``planner_scale``), plus the robust extrema values
# normalised the same way, plus the scored inter-onset intervals before and after the stroke
# (log s), which tell the classifier how much of the preparation survived.  It is trained on
# the planner's own output: seeded synthetic scores drawn over a grid of inter-onset intervals
# (TEMPO_IOI_RANGE_S, with runs of steady, dotted and halved patterns), dynamics and modes,
# planned with this library through plan.make_plan, so it never sees an example score.
TEMPO_PROFILE_HALF = 10          # samples each side of the impact (±40 ms at 250 Hz)
# ...leaving out the samples of the contact itself (within BOUNCE_HALF_S, ±8 ms = ±2 samples):
# there a simulated tip indents the head and leaves it under the simulated contact's dynamics,
# not the gesture's (the robust subset's argument).  Measured on a simulated
# validation-legato (hybrid): 9/11 with those samples, 11/11 without; planned targets 100 %
# either way.
TEMPO_CONTACT_HALF = 2
TEMPO_PROFILE_OFFSETS = tuple(k for k in range(-TEMPO_PROFILE_HALF, TEMPO_PROFILE_HALF + 1)
                              if abs(k) > TEMPO_CONTACT_HALF)
TEMPO_IOI_RANGE_S = (0.12, 2.8)  # same-hand inter-onset intervals of the training scores (s)
TEMPO_IOI_CAP_S = 3.0            # longer gaps are holds: the planner treats them alike
TEMPO_PATTERN_FACTORS = (1.0, 0.5, 2.0, 1.5, 2.0 / 3.0)  # steady, halved, doubled, dotted runs
TEMPO_TRAIN_SCORES = 24          # synthetic scores per grip (x 2 hands x TEMPO_TRAIN_STROKES)
TEMPO_TRAIN_STROKES = 30
# Every other German synthetic score is played seated, on a stool this high (m; the German
# example's `performer seat`): a seated German player's strokes differ from a standing
# one's once simulated (docs/decisions/0009-seated-german-player.md).  The plans do not depend on it.
TRAINING_SEAT_M = {"german": 0.54}
TEMPO_FEATURE_NAMES = tuple(f"z{k:+d}" for k in TEMPO_PROFILE_OFFSETS) + (
    "E1_z_n", "E2_z_n", "E3_z_n", "vmin_n", "vmax_n", "log_ioi_prev", "log_ioi_next")


def planner_scale(intensity: float, ioi_prev_s: float, ioi_next_s: float, unit_duration_s: float) -> float:
    """The excursion scale plan.make_plan gives a stroke (dimensionless), as far as it does
    not depend on the mode: the marking's ``dynamics.dynamic_factor`` over the stroke's
    uniform compression (``plan.compression_rates``), with the unit's natural span
    (pre_s + post_s) taken as ``unit_duration_s`` (the grip's mean over the library)."""
    from percscore.gestures.dynamics import dynamic_factor
    from percscore.gestures.plan import compression_rates

    half = unit_duration_s / 2.0
    r0 = compression_rates([0.0, ioi_prev_s, ioi_prev_s + ioi_next_s], [half] * 3, [half] * 3)[1]
    return dynamic_factor(intensity) / r0


def tempo_features(height: np.ndarray, impact_times: Sequence[float], score_times: Sequence[float],
                   intensities: Sequence[float], *, unit_duration_s: float, rate_hz: float = RATE_HZ,
                   t0: float = 0.0, refine: bool = False, head_z: float | None = None) -> np.ndarray:
    """(K-1, 23) features of each stroke of one hand after the first (TEMPO_FEATURE_NAMES).

    height : (T,) m tip height at ``rate_hz`` from ``t0`` s; impact_times : (K,) s where the
    impacts are in that series (planned or simulated); score_times : (K,) s the scored times
    of the same strokes (their differences are the inter-onset intervals; the last stroke's
    next interval is TEMPO_IOI_CAP_S); intensities : (K,) the scored dynamics in [0, 1].
    Rows whose profile window leaves the series are NaN.
    """
    from percscore.instrument import HEAD_HEIGHT_M

    head = HEAD_HEIGHT_M if head_z is None else head_z
    z = np.asarray(height, dtype=float)
    base = stroke_features(z, impact_times, rate_hz=rate_hz, t0=t0, refine=refine)
    idx = [int(round((float(t) - t0) * rate_hz)) for t in impact_times]
    if refine:
        w = max(1, int(round(BOUNCE_HALF_S * rate_hz)))
        idx = [contact_onset(z, i, w) if 0 <= i < len(z) else i for i in idx]
    st = np.asarray(score_times, dtype=float)
    gaps = np.minimum(np.diff(st), TEMPO_IOI_CAP_S) if len(st) > 1 else np.zeros(0)
    n = TEMPO_PROFILE_HALF
    rows = []
    for k in range(1, len(idx)):
        prev = float(gaps[k - 1])
        nxt = float(gaps[k]) if k < len(gaps) else TEMPO_IOI_CAP_S
        i = idx[k]
        row = base[k - 1]
        if i - n < 0 or i + n + 1 > len(z) or not np.isfinite(row[list(ROBUST_MODE_FEATURES)]).all():
            rows.append(np.full(len(TEMPO_FEATURE_NAMES), np.nan))
            continue
        sc = planner_scale(float(intensities[k]), prev, nxt, unit_duration_s)
        prof = (z[i + np.array(TEMPO_PROFILE_OFFSETS)] - head) / sc
        ext = np.r_[(row[[1, 3, 5]] - head), row[[7, 9]]] / sc
        rows.append(np.r_[prof, ext, math.log(max(prev, 1e-3)), math.log(max(nxt, 1e-3))])
    return np.array(rows).reshape(-1, len(TEMPO_FEATURE_NAMES))


@dataclass(frozen=True)
class TempoModeClassifier:
    """RBF-SVM over ``tempo_features`` rows of one grip, trained on planned strokes."""

    grip: str
    classes: tuple[str, ...]
    unit_duration_s: float
    model: object   # a fitted scikit-learn Pipeline
    n_train: int

    def predict(self, features: np.ndarray) -> np.ndarray:
        """features : (N, 23) tempo_features rows -> (N,) mode names."""
        return np.asarray(self.model.predict(np.atleast_2d(np.asarray(features, dtype=float))))


def _unit_duration(library: GestureLibrary, grip: str) -> float:
    return float(np.mean([u.pre_s + u.post_s for u in library.units_for(grip=grip)]))


def _training_hand(rng: np.random.Generator, modes: list[str], n: int) -> list[tuple[float, str, float]]:
    """(time s, mode, intensity) of one hand: runs of 2-7 strokes at a drawn tempo (log-uniform
    over TEMPO_IOI_RANGE_S, repeating a pattern of 1-3 TEMPO_PATTERN_FACTORS), a dynamic (one
    of the six markings, or anywhere between: hairpins), one mode or a mixture."""
    lo, hi = TEMPO_IOI_RANGE_S
    t, out = 0.5, []
    while len(out) < n:
        run = int(rng.integers(2, 8))
        base = float(np.exp(rng.uniform(math.log(lo), math.log(hi))))
        pattern = [base * float(f) for f in rng.choice(TEMPO_PATTERN_FACTORS, size=int(rng.integers(1, 4)))]
        inten = float(rng.integers(0, 6)) / 5.0 if rng.random() < 0.7 else float(rng.uniform(0.0, 1.0))
        steady = rng.random() < 0.5
        mode = str(rng.choice(modes))
        for _ in range(run):
            out.append((t, mode if steady else str(rng.choice(modes)), inten))
            t += max(0.1, pattern[len(out) % len(pattern)])
    return out[:n]


def training_timelines(library: GestureLibrary, grip: str, *, seed: int = 0,
                       scores: int = TEMPO_TRAIN_SCORES, strokes: int = TEMPO_TRAIN_STROKES) -> list:
    """The seeded synthetic scores the tempo-aware recognisers are trained on: ``scores``
    Timelines of ``grip``, each with ``strokes`` strokes per hand (see ``_training_hand``;
    one 29-inch drum, one location per score, cycling through LOCATIONS; the odd-numbered
    scores of a grip in TRAINING_SEAT_M seated).  Pure function of
    the library's modes for ``grip``, ``seed`` and the sizes."""
    from percscore.types import HANDS, LOCATIONS, Drum, Stroke, Timeline, intensity_dynamic

    modes = sorted({u.mode for u in library.units_for(grip=grip)}, key=MODES.index)
    if not modes:
        raise ValueError(f"the library has no {grip} units")
    drum = Drum(id="A", size_in=29, pitch="F2", frequency_hz=87.307)
    rng = np.random.default_rng([int(seed), GRIPS.index(grip)])
    out = []
    for j in range(scores):
        loc = LOCATIONS[j % len(LOCATIONS)]
        events = sorted((t, h, m, i) for h in HANDS for (t, m, i) in _training_hand(rng, modes, strokes))
        ss = tuple(Stroke(index=k, time_s=t, bar=1, beat=1.0, hand=h, grip=grip, mode=m, location=loc, drum="A",
                          dynamic=intensity_dynamic(i), intensity=i, duration_s=0.5, tempo_bpm=120.0)
                   for k, (t, h, m, i) in enumerate(events))
        out.append(Timeline(title=f"synthetic {grip} {int(seed)}/{j}", composer="", grip=grip,
                            seed=int(rng.integers(2**31)), meter=(4, 4), tempo_bpm=120.0, drums=(drum,),
                            strokes=ss, duration_s=ss[-1].time_s + 1.0,
                            performer_seat_m=TRAINING_SEAT_M.get(grip) if j % 2 else None))
    return out


def planned_training_set(library: GestureLibrary, grip: str, *, seed: int = 0,
                         scores: int = TEMPO_TRAIN_SCORES,
                         strokes: int = TEMPO_TRAIN_STROKES) -> tuple[np.ndarray, np.ndarray]:
    """(X (N, 23) tempo_features, y (N,) modes) of strokes the planner makes from ``library``
    for the seeded synthetic scores of ``training_timelines``."""
    from percscore.gestures.plan import make_plan

    dur = _unit_duration(library, grip)
    X, y = [], []
    for tl in training_timelines(library, grip, seed=seed, scores=scores, strokes=strokes):
        traj = make_plan(tl, library).trajectory
        Xs, ys = trajectory_tempo_rows(tl, traj, dur)
        X.extend(Xs)
        y.extend(ys)
    return np.array(X).reshape(-1, len(TEMPO_FEATURE_NAMES)), np.array(y)


def _planned_rows(timeline, traj, features) -> tuple[list[np.ndarray], list[str]]:
    """Feature rows and scored modes of a planned TipTrajectory's strokes (each hand's first
    stroke and undefined rows left out): ``features(height, impact_times, strokes)`` gives
    one row per stroke after the first."""
    strokes = {s.index: s for s in timeline.strokes}
    X, y = [], []
    for h in range(len(traj.hands)):
        sel = np.flatnonzero(np.asarray(traj.impact_hand) == h)
        if len(sel) < 2:
            continue
        ss = [strokes[int(traj.impact_stroke[k])] for k in sel]
        F = features(traj.tip[h, :, 2], np.asarray(traj.impact_t)[sel], ss)
        for row, s in zip(F, ss[1:]):
            if np.isfinite(row).all():
                X.append(row)
                y.append(s.mode)
    return X, y


def trajectory_tempo_rows(timeline, traj, unit_duration_s: float) -> tuple[list[np.ndarray], list[str]]:
    """tempo_features rows and scored modes of a planned TipTrajectory's strokes (each hand's
    first stroke and undefined rows left out), at the planned impact times."""
    return _planned_rows(timeline, traj, lambda z, t, ss: tempo_features(
        z, t, [s.time_s for s in ss], [s.intensity for s in ss], unit_duration_s=unit_duration_s,
        rate_hz=traj.rate_hz))


_TEMPO_CACHE: dict[tuple, TempoModeClassifier] = {}


def _library_key(library: GestureLibrary) -> str:
    import hashlib

    h = hashlib.sha256()
    for t in library.takes:
        h.update("|".join(t.label).encode())
        h.update(np.ascontiguousarray(t.pos, dtype=np.float64).tobytes())
    return h.hexdigest()


def fit_tempo_mode_classifier(library: GestureLibrary, grip: str, *, seed: int = 0) -> TempoModeClassifier:
    """Train the tempo-aware recogniser of ``grip`` on ``planned_training_set`` (cached per
    library content, grip and seed for the life of the process: ~4 s per grip here)."""
    key = (_library_key(library), grip, int(seed))
    if key not in _TEMPO_CACHE:
        X, y = planned_training_set(library, grip, seed=seed)
        model = _svm().fit(X, y)
        _TEMPO_CACHE[key] = TempoModeClassifier(grip=grip, classes=tuple(sorted(set(y))),
                                                unit_duration_s=_unit_duration(library, grip), model=model,
                                                n_train=len(y))
    return _TEMPO_CACHE[key]


def planned_mode_recognition(timeline, traj, classifier) -> tuple[int, int]:
    """(recognised, counted) strokes of a planned trajectory: ``classifier`` is a
    TempoModeClassifier or a library ModeClassifier (then the 16 features are used)."""
    if isinstance(classifier, TempoModeClassifier):
        X, y = trajectory_tempo_rows(timeline, traj, classifier.unit_duration_s)
    else:
        X, y = _planned_rows(timeline, traj, lambda z, t, ss: stroke_features(z, t, rate_hz=traj.rate_hz))
    keep = [i for i, m in enumerate(y) if m in classifier.classes]
    if not keep:
        return 0, 0
    pred = classifier.predict(np.array([X[i] for i in keep]))
    return int(sum(p == y[i] for p, i in zip(pred, keep))), len(keep)


# --- the figures of measured-references.md §1 -------------------------------------------
CAPTURE_METRICS = ("duration_s", "rom_m", "v_in", "v_out", "peak_phase", "h_before_m", "h_after_m")
# How long after an impact the leave speed is looked for (s): past the contact and the
# rebound's fastest instant, before the tip turns over at the top.
LEAVE_WINDOW_S = 0.10


def capture_metrics(height: np.ndarray, impact_times: Sequence[float], *, rate_hz: float = RATE_HZ,
                    t0: float = 0.0) -> np.ndarray:
    """(K-1, 7) the figures of the reference capture's table (CAPTURE_METRICS) for every
    stroke of one hand after its first: impact-to-impact duration (s), range of motion of
    the preparation (m), peak downward speed in it and peak upward speed within
    LEAVE_WINDOW_S after the impact (m/s, central differences), the phase of its highest
    point (0 = previous impact, 1 = this one), and the heights CAPTURE_NEAR_S before and
    after the impact above the impact's own height (m).  Rows that leave the series are NaN.

    height : (T,) m at ``rate_hz`` from ``t0`` s; impact_times : (K,) s."""
    from percscore.gestures.constants import CAPTURE_NEAR_S

    z = np.asarray(height, dtype=float)
    v = np.gradient(z) * rate_hz
    idx = [int(round((float(t) - t0) * rate_hz)) for t in impact_times]
    k40 = int(round(CAPTURE_NEAR_S * rate_hz))
    kl = int(round(LEAVE_WINDOW_S * rate_hz))
    rows = []
    for a, b in zip(idx[:-1], idx[1:]):
        if a < 0 or b + max(k40, kl) >= len(z) or b - a < 2 * k40:
            rows.append(np.full(len(CAPTURE_METRICS), np.nan))
            continue
        g = z[a: b + 1]
        rows.append(np.array([(b - a) / rate_hz, float(np.ptp(g)), float(-v[a + 1: b + 1].min()),
                              float(v[b: b + kl + 1].max()), int(np.argmax(g)) / (b - a),
                              z[b - k40] - z[b], z[b + k40] - z[b]]))
    return np.array(rows).reshape(-1, len(CAPTURE_METRICS))
