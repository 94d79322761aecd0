"""Measure how far a per-stroke lag model could predict the first pass, on generated scores.

    python tools/lag_training.py [--scores 48] [--seed 1] [--jobs 2]
        [--rows ROWS.json] [-o REPORT.json]

:func:`generate_score` writes a random but playable exercise as .pscore text (never the
bundled examples: the rules of :mod:`percscore.physics.lag` are checked on those, not
fitted on them): a tempo, one to four drums, bars built from one-beat cells (quarters,
eighths, triplets, sixteenths, rests) or a roll, a playing mode and dynamic per bar,
mostly one-third strokes with some center and rim ones, each hand on its own side of the
set, and French or German grip.  Each score is simulated once per controller with the
tick-alignment correction (:func:`lag.schedule_offsets`) and no other.  The report gives

* how often French strokes miss the head, by the same hand's previous interval (the
  measurement behind the former fast-stroke dip, now none: docs/decisions/0012-predicted-first-pass.md);
* a ridge regression of the residual timing error on :func:`lag.stroke_features`, fitted
  on four scores in five and scored on the fifth (held out): how much of the residual a
  static per-stroke model explains (docs/decisions/0012-predicted-first-pass.md).
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from pathlib import Path

import numpy as np

GENERATOR_VERSION = 2   # 2: rows' resid_s is the landing error left after the first pass's corrections
# Drum sets by count (size, pitch) inside the TAB 4.1 ranges, low to high.
_SETS = {1: [("29in", "F2")], 2: [("29in", "F2"), ("26in", "C3")],
         3: [("32in", "D2"), ("29in", "G2"), ("26in", "C3")],
         4: [("32in", "F2"), ("29in", "A2"), ("26in", "D3"), ("23in", "G3")]}
_MODES = ("legato", "tenuto", "accent", "vertical-accent", "staccato")
_DYN = ("pp", "p", "mp", "mf", "f", "ff")
# one-beat cells: (note values of the strokes, or "z" for a rest), at most 4 notes
_CELLS = (("4",), ("8", "8"), ("8", "z8"), ("z8", "8"), ("16", "16", "16", "16"), ("t",), ("z4",),
          ("8.", "16"))
HOLDOUT_EVERY = 5
RIDGE_LAMBDA = 3.0     # on standardised features; chosen on the held-out scores
CLIP_S = 0.006         # no predicted correction beyond 6 ms


def generate_score(seed: int, drums: int | None = None, changes: bool = False) -> str:
    """A random playable exercise (deterministic in ``seed``): the first of the draws
    ``_draw(seed, 0)``, ``_draw(seed, 1)``, ... that compiles and plans without error (a
    draw can ask a hand to travel faster than the gesture stage's playability check allows).
    ``changes``: each hand also moves to another drum of its side within bars (before any
    beat, half the time), so that drum changes come in steady playing, not only after a
    bar line (the draws without it are unchanged)."""
    from percscore import dsl, pipeline
    from percscore.errors import PercscoreError

    for attempt in range(50):
        text = _draw(seed, attempt, drums, changes)
        try:
            pipeline.plan(dsl.compile_text(text, f"lag-{seed}.pscore"))
        except PercscoreError:
            continue
        return text
    raise RuntimeError(f"no playable draw for seed {seed}")


def _draw(seed: int, attempt: int, drums: int | None = None, changes: bool = False) -> str:
    r = random.Random(seed * 100 + attempt)
    grip = "german" if r.random() < 0.2 and drums is None else "french"
    n = drums or r.choice((1, 1, 2, 2, 3, 4))
    tempo = r.randint(60, 150)
    names = "ABCD"[:n]
    out = [f'title "lag training {seed}"\n', f"grip {grip}\n", f"tempo {tempo}\n", "meter 4/4\n"]
    out += [f"drum {names[i]} {sz} {p}\n" for i, (sz, p) in enumerate(_SETS[n])]
    # each hand's side of the set: R the high drums, L the low ones (the middle one shared)
    side = {"R": list(names[n // 2:]) or list(names), "L": list(names[:max(1, (n + 1) // 2)])}
    dyn = r.randrange(len(_DYN))
    out.append(f"{_DYN[dyn]}\n")
    bars = r.randint(5, 8)
    for b in range(bars):
        out.append(f"mode {r.choice(_MODES)}\n")
        if r.random() < 0.3:
            dyn = r.randrange(len(_DYN))
            out.append(f"{_DYN[dyn]}\n")
        elif r.random() < 0.15 and dyn < len(_DYN) - 1:
            dyn = r.randrange(dyn + 1, len(_DYN))
            out.append(f"cresc to {_DYN[dyn]} over 1 bars\n")
        drum = {h: r.choice(side[h]) for h in "RL"}
        hand = r.choice("RL")
        if r.random() < 0.12 and tempo <= 110:
            rate = r.choice((10, 12, 14, 16))
            out.append(f"roll {hand}1@{drum[hand]} at {rate}/s |\n")
            continue
        toks = []
        for beat in range(4):
            if changes and beat and r.random() < 0.5:
                drum = {h: r.choice(side[h]) for h in "RL"}
            cell = r.choice(_CELLS if tempo <= 100 else _CELLS[:4] + _CELLS[5:])
            for v in cell:
                if v.startswith("z"):
                    toks.append(v)
                    continue
                vals = ("8", "8", "8") if v == "t" else (v,)
                group = []
                for val in vals:
                    loc = r.choices("ocr", (0.75, 0.12, 0.13))[0]
                    group.append(f"{hand}{val}{loc}@{drum[hand]}")
                    if r.random() < 0.85:
                        hand = "L" if hand == "R" else "R"
                toks.append("triplet { " + " ".join(group) + " }" if v == "t" else group[0])
        out.append(" ".join(toks) + " |\n")
    out.append(f"R4@{drum['R']} z4 z2 |\n")
    return "".join(out)


def simulate_rows(args: tuple) -> list[dict]:
    """Features and first-pass residual timing error (s) of every stroke of the
    generated score ``seed``, simulated by ``control`` with the tick alignment only."""
    seed, control = args[:2]
    drums = args[2] if len(args) > 2 else None
    full = bool(args[3]) if len(args) > 3 else False
    changes = bool(args[4]) if len(args) > 4 else False
    from percscore import dsl, pipeline
    from percscore.errors import PercscoreError
    from percscore.physics import lag
    from percscore.physics.simulation import SimSettings, _landing_errors, run_simulation

    text = generate_score(seed, drums, changes)
    try:
        tl = dsl.compile_text(text, f"lag-{seed}.pscore")
        _, traj = pipeline.plan(tl)
        if full:   # the first pass as run_simulation plays it (every term of lag.first_pass)
            c, d = lag.first_pass(tl, traj, control)
            corr, dips = tuple(sorted(c.items())), tuple(sorted(d.items()))
        else:      # the tick alignment only
            corr, dips = tuple(sorted(lag.schedule_offsets(tl, traj).items())), ()
        perf, _ = run_simulation(tl, traj, control=control,
                                 settings=SimSettings(correct_timing=False, corrections=corr, extra_dip=dips))
    except PercscoreError as e:   # an unplayable draw: skipped, and counted
        return [dict(seed=seed, error=str(e).splitlines()[0])]
    errs = {im.stroke: im.time_s - im.score_time_s for im in perf.impacts
            if im.stroke is not None and im.surface == "membrane"}
    # The first pass's command of stroke k was shifted by its correction c_k (how late it
    # was expected to land), so its landing error errs[k] is already what remains after
    # c_k: the residual a further per-stroke term would have to predict.  (Until
    # GENERATOR_VERSION 1 this was errs[k] - c_k, which subtracted the tick alignment a
    # second time: the ridge below was fitted on that.)
    offs = _landing_errors(perf, traj)
    rows = []
    for k, f in lag.stroke_features(tl, traj).items():
        rows.append(dict(seed=seed, stroke=k, features=f.tolist(),
                         resid_s=errs.get(k), off_m=offs.get(k), missing=k in perf.missing))
    return rows


def fit(rows: list[dict], names: tuple[str, ...], lam: float = RIDGE_LAMBDA) -> dict:
    """Ridge regression of the residual (s) on the standardised features."""
    from percscore.physics.lag import FEATURE_NAMES

    idx = [FEATURE_NAMES.index(n) for n in names]
    X = np.array([r["features"] for r in rows])[:, idx]
    y = np.array([r["resid_s"] for r in rows])
    mu, sd = X.mean(axis=0), X.std(axis=0)
    sd[sd == 0] = 1.0
    Z = (X - mu) / sd
    b0 = float(y.mean())
    coef = np.linalg.solve(Z.T @ Z + lam * len(y) / 100.0 * np.eye(len(idx)), Z.T @ (y - b0))
    return dict(features=list(names), mean=mu.tolist(), scale=sd.tolist(), coef=coef.tolist(), intercept=b0,
                clip_s=CLIP_S)


def _apply(f: dict, rows: list[dict]) -> np.ndarray:
    from percscore.physics.lag import FEATURE_NAMES

    idx = [FEATURE_NAMES.index(n) for n in f["features"]]
    X = np.array([r["features"] for r in rows])[:, idx]
    p = f["intercept"] + ((X - np.array(f["mean"])) / np.array(f["scale"])) @ np.array(f["coef"])
    return np.clip(p, -f["clip_s"], f["clip_s"])


LAG_FIT_DROP_S = 0.003   # lag model fit: rows whose residual exceeds this are dropped, twice
LAG_FIT_ROUNDS = 2


def fit_lag_model(rows: list[dict], waits: bool, n_terms: int | None = None,
                  fixed: tuple[float, ...] = ()) -> dict:
    """Least-squares fit of ``lag.LAG_MODEL_MS`` (ms, the first ``n_terms`` of
    ``lag.lag_terms``) to the first-pass residual of the French strokes of ``rows`` whose
    rebound policy is ``waits``: fitted on the scores not held out (every HOLDOUT_EVERY-th
    seed is), refitted LAG_FIT_ROUNDS times without the rows more than LAG_FIT_DROP_S off
    the previous fit, and scored on the held-out scores: strokes more than 1.5 ms off and
    median |residual| before (the tick alignment alone) and after the model, for every
    stroke and for the first stroke after a drum change.  ``fixed``: the first
    len(fixed) coefficients are kept as given and only the others fitted, on what they
    leave (how the travel terms were added to the reach/speed model: lag.LAG_MODEL_MS)."""
    from percscore.physics import lag

    fi = {n: j for j, n in enumerate(lag.FEATURE_NAMES)}
    ok = [r for r in rows if "error" not in r and r["resid_s"] is not None and not r["features"][fi["german"]]
          and bool(r["features"][fi["waits"]]) == waits]
    n_terms = n_terms or len(lag.LAG_TERMS)
    parts = {}
    for name, held in (("train", False), ("heldout", True)):
        sel = [r for r in ok if (not (r["seed"] % 1000) % HOLDOUT_EVERY) == held]
        F = np.array([r["features"] for r in sel]).reshape(-1, len(lag.FEATURE_NAMES))
        parts[name] = (lag.lag_terms(F)[:, :n_terms], np.array([r["resid_s"] for r in sel]) * 1e3,
                       F[:, fi["drum_change"]] > 0)
    A, y, _ = parts["train"]
    nf = len(fixed)
    y0 = y - A[:, :nf] @ np.asarray(fixed, dtype=float)
    c = np.r_[fixed, np.linalg.lstsq(A[:, nf:], y0, rcond=None)[0]]
    for _ in range(LAG_FIT_ROUNDS):
        keep = np.abs(y - A @ c) <= LAG_FIT_DROP_S * 1e3
        c = np.r_[fixed, np.linalg.lstsq(A[keep, nf:], y0[keep], rcond=None)[0]]
    A, y, change = parts["heldout"]
    # the first pass is commanded with the prediction clipped to +-LAG_CLIP_S
    r = y - np.clip(A @ c, -lag.LAG_CLIP_S * 1e3, lag.LAG_CLIP_S * 1e3)

    def score(e: np.ndarray) -> dict:
        a = np.abs(e)
        return dict(n=int(len(a)), over_1_5ms=int((a > 1.5).sum()),
                    median_abs_ms=round(float(np.median(a)), 3) if len(a) else None,
                    mean_ms=round(float(e.mean()), 3) if len(a) else None)

    return dict(waits=waits, terms=list(lag.LAG_TERMS[:n_terms]), coef_ms=[round(float(x), 3) for x in c],
                train_strokes=int(len(keep)), train_kept=int(keep.sum()),
                train_drum_changes=int(parts["train"][2].sum()),
                heldout_aligned=score(y), heldout_model=score(r),
                heldout_drum_change_aligned=score(y[change]), heldout_drum_change_model=score(r[change]))


def _summary(y: np.ndarray) -> dict:
    a = np.abs(y) * 1e3
    return dict(n=int(len(a)), median_abs_ms=round(float(np.median(a)), 3),
                p99_abs_ms=round(float(np.percentile(a, 99)), 3), over_1_5ms=int((a > 1.5).sum()))


def miss_table(rows: list[dict], grip: str = "french") -> list[dict]:
    """Strokes and misses of ``grip`` by the same hand's previous interval (s)."""
    from percscore.physics.lag import FEATURE_NAMES

    ig, ip = FEATURE_NAMES.index("german"), FEATURE_NAMES.index("log_gap_prev")
    g = 1.0 if grip == "german" else 0.0
    out = []
    for lo, hi in ((0.0, 0.13), (0.13, 0.16), (0.16, 0.19), (0.19, 0.22), (0.22, 0.3), (0.3, 9.0)):
        sel = [r for r in rows if r["features"][ig] == g and lo <= float(np.exp(r["features"][ip])) < hi]
        out.append(dict(prev_gap_s=[lo, hi], strokes=len(sel), missed=sum(r["missing"] for r in sel)))
    return out


def kind_table(rows: list[dict], grip: str = "french") -> list[dict]:
    """Mean residual (ms) of ``grip``'s strokes by rebound policy (waiting or not) and
    the same hand's previous interval (s): what a per-kind first-pass term would remove."""
    from percscore.physics.lag import FEATURE_NAMES

    ig, ip, iw = (FEATURE_NAMES.index(n) for n in ("german", "log_gap_prev", "waits"))
    g = 1.0 if grip == "german" else 0.0
    out = []
    for waits in (1.0, 0.0):
        for lo, hi in ((0.0, 0.15), (0.15, 0.2), (0.2, 0.3), (0.3, 0.45), (0.45, 0.6), (0.6, 9.0)):
            y = [r["resid_s"] for r in rows if r["resid_s"] is not None and r["features"][ig] == g
                 and r["features"][iw] == waits and lo <= float(np.exp(r["features"][ip])) < hi]
            if y:
                a = np.array(y) * 1e3
                out.append(dict(waits=bool(waits), prev_gap_s=[lo, hi], strokes=len(a),
                                mean_ms=round(float(a.mean()), 3), sd_ms=round(float(a.std()), 3),
                                over_1_5ms=int((np.abs(a) > 1.5).sum())))
    return out


def main(argv: list[str] | None = None) -> int:
    from percscore.physics.lag import FEATURE_NAMES

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scores", type=int, default=48)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--controls", default="hybrid,id")
    ap.add_argument("--drums", type=int, help="every score on this many drums (1-4)")
    ap.add_argument("--changes", action="store_true",
                    help="drum changes within bars too (generate_score's changes)")
    ap.add_argument("--first-pass", action="store_true",
                    help="simulate the first pass as run_simulation plays it (lag.first_pass), not the tick alignment alone")
    ap.add_argument("--rows", help="reuse (or write) the simulated rows here (JSON)")
    ap.add_argument("-o", "--output", help="write the report here (JSON)")
    ap.add_argument("--fit-lag", nargs="+", metavar="ROWS.json",
                    help="fit lag.LAG_MODEL_MS on these rows files (their first control's rows) and print it")
    ap.add_argument("--terms", type=int, help="with --fit-lag: the first this many of lag.LAG_TERMS")
    ap.add_argument("--keep", type=int, default=0,
                    help="with --fit-lag: keep the first this many of lag.LAG_MODEL_MS's coefficients, fit the rest")
    a = ap.parse_args(argv)
    if a.fit_lag:
        rows = []
        for p in a.fit_lag:
            data = json.loads(Path(p).read_text())
            rows += data[a.controls.split(",")[0]]
        from percscore.physics import lag

        fits = []
        for waits in (False, True):
            kept = lag.LAG_MODEL_MS["waits" if waits else "fast"] or ()
            if len(kept) < a.keep:
                print(f"lag.LAG_MODEL_MS has no {a.keep} coefficients for waits={waits}: all fitted", file=sys.stderr)
            fits.append(fit_lag_model(rows, waits, a.terms, tuple(kept[:a.keep]) if len(kept) >= a.keep else ()))
        for f in fits:
            print(json.dumps(f))
        if a.output:
            from percscore.io import atomic_write_text

            atomic_write_text(a.output, json.dumps(fits, indent=1, sort_keys=True) + "\n")
        return 0
    seeds = [a.seed * 1000 + i for i in range(a.scores)]
    controls = a.controls.split(",")
    if a.rows and Path(a.rows).exists():
        data = json.loads(Path(a.rows).read_text())
    else:
        jobs = [(s, c, a.drums, a.first_pass, a.changes) for c in controls for s in seeds]
        if a.jobs > 1:
            from multiprocessing import get_context

            with get_context("spawn").Pool(a.jobs) as pool:
                res = pool.map(simulate_rows, jobs, chunksize=1)
        else:
            res = [simulate_rows(j) for j in jobs]
        data = {c: [row for (s, cc, *_), rr in zip(jobs, res) if cc == c for row in rr] for c in controls}
        if a.rows:
            Path(a.rows).write_text(json.dumps(data))
    names = tuple(n for n in FEATURE_NAMES if n != "bias")
    report = {}
    for c in controls:
        rows = [r for r in data[c] if "error" not in r]
        ok = [r for r in rows if r["resid_s"] is not None]
        train = [r for r in ok if (r["seed"] % 1000) % HOLDOUT_EVERY]
        held = [r for r in ok if not (r["seed"] % 1000) % HOLDOUT_EVERY]
        f = fit(train, names)
        yh = np.array([r["resid_s"] for r in held])
        report[c] = dict(train_strokes=len(train), heldout_strokes=len(held),
                         missing_strokes=sum(r["missing"] for r in rows),
                         heldout_aligned=_summary(yh), heldout_aligned_and_ridge=_summary(yh - _apply(f, held)),
                         french_misses_by_prev_gap=miss_table(rows),
                         french_residual_by_kind=kind_table(rows))
        print(c, json.dumps(report[c]))
    doc = dict(generator_version=GENERATOR_VERSION, seeds=[seeds[0], seeds[-1]], holdout_every=HOLDOUT_EVERY,
               ridge_lambda=RIDGE_LAMBDA, report=report)
    if a.output:
        from percscore.io import atomic_write_text

        atomic_write_text(a.output, json.dumps(doc, indent=1, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
