"""The physics targets measured on seeded held-out scores (``percscore evaluate --generated``).

Entry point::

    evaluate_generated(n, seed, out_dir, *, say=None) -> dict   # writes scores/, impacts/, heldout.json

The scores come from :mod:`percscore.evaluation.generate` (each clean under ``percscore
check``); each is written to ``out_dir/scores/NAME.pscore``, compiled, planned and
simulated with the hybrid controller and the ID-only baseline.  Per score and controller
the document (``percscore.heldout/1``) gives

* ``precision`` / ``recall``: impacts on the written drum's membrane against all impacts /
  against the scored strokes (``metrics.counts``, the same as ``percscore evaluate``);
* ``off_membrane``: impacts on a hoop or a bowl, except hoop hits of a stroke written at
  the rim (``surface`` and ``location`` of the impacts), and their breakdown (the hoop's
  contacts by a shaft, ``hoop_by_shaft``: the impacts' ``part``);
* ``timing_abs_ms``: median and 99th percentile of |simulated onset - scored time| over
  the correct impacts;
* ``tip_rms_mm``: per playing mode, the mean over that mode's strokes of the RMS tip error
  over each stroke's gesture unit (``metrics.stroke_rms_mm``, FIG 5.5);
* ``passes``: how many passes the default ``simulate`` ran (the first, the timing
  correction's, its repair's; the distribution counts the scores with at most
  PASSES_AT_MOST, i.e. at most one correction pass);

and each target of the physics stage with ``met``.  A score that cannot be compiled,
planned or simulated is a row with ``status: "failed"`` and the message.  Then the
distribution over scores (median and worst of each figure, the score that gave the worst)
and the worst score overall (failures first, then the most targets not met, then the
largest hybrid tip RMS) and the worst of those the hybrid controller played to the end.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Callable

import numpy as np

from percscore.errors import PercscoreError
from percscore.evaluation import metrics
from percscore.physics import control_constants as K
from percscore.types import MODES, Performance

SCHEMA = "percscore.heldout/1"
CONTROLS = ("hybrid", "id")

# The physics stage's targets (docs/physics.md, "Measured"): name -> (figure, how, bound).
# ``how``: "eq" the figure must equal the bound, "le" at most, "lt" below.
TARGETS: dict[str, tuple[str, str, float]] = {
    "precision": ("precision", "eq", 1.0),
    "recall": ("recall", "eq", 1.0),
    "off_membrane": ("off-membrane impacts (hoop unless rim written, bowl)", "eq", 0.0),
    # (the timing correction stops at a pass that meets these two: one source)
    "timing_median_ms": ("|timing error| median (ms)", "le", 1e3 * K.TIMING_MEDIAN_TARGET_S),
    "timing_p99_ms": ("|timing error| p99 (ms)", "le", 1e3 * K.TIMING_P99_TARGET_S),
    "tip_rms_max_mm": ("hybrid tip RMS, worst mode (mm)", "le", 5.0),
    "hybrid_over_id": ("hybrid ÷ ID tip RMS, worst mode", "lt", 1.0),
}
# Which end of each figure is the worst.
_WORST_IS_LOW = {"precision", "recall"}
# The hybrid's passes (the first, the timing correction's and its repair's), against the
# issue's "at most one correction pass": a figure, not one of the TARGETS (what a score
# meeting every target means stays as it was).
PASSES_LABEL = "passes of the default simulate (hybrid)"
PASSES_AT_MOST = 2


def _met(how: str, value: float | None, bound: float) -> bool:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return False
    if how == "eq":
        return abs(value - bound) <= 1e-12
    if how == "le":
        return value <= bound
    return value < bound


def control_row(perf: Performance, plan) -> dict:
    """The figures of one performance (see the module docstring)."""
    strokes = {s.index: s for s in perf.timeline.strokes}
    good, n_imp, n_str = metrics.counts(perf)
    hoop = sum(i.surface == "hoop" for i in perf.impacts)
    hoop_rim = sum(i.surface == "hoop" and i.stroke is not None and strokes[i.stroke].location == "rim"
                   for i in perf.impacts)
    hoop_shaft = sum(i.surface == "hoop" and i.part == "shaft" for i in perf.impacts)
    bowl = sum(i.surface == "bowl" for i in perf.impacts)
    wrong_drum = sum(i.stroke is not None and i.surface == "membrane" and i.drum != strokes[i.stroke].drum
                     for i in perf.impacts)
    te = np.abs(metrics.timing_errors_ms(perf))
    rms: dict[str, list[float]] = {}
    for _, mode, v in metrics.stroke_rms_mm(perf, plan):
        rms.setdefault(mode, []).append(v)
    return {
        "strokes": n_str, "impacts": n_imp, "correct": good, "missing": len(perf.missing),
        "stray": len(perf.strays()),
        "hoop": hoop, "hoop_by_shaft": hoop_shaft, "hoop_on_rim_strokes": hoop_rim, "bowl": bowl,
        "wrong_drum": wrong_drum,
        "off_membrane": hoop - hoop_rim + bowl,
        "precision": good / n_imp if n_imp else None,
        "recall": good / n_str if n_str else None,
        "timing_abs_ms": {"median": float(np.median(te)) if te.size else None,
                          "p99": float(np.percentile(te, 99)) if te.size else None, "n": int(te.size)},
        "tip_rms_mm": {m: float(np.mean(rms[m])) for m in MODES if m in rms},
        "tip_rms_strokes": {m: len(rms[m]) for m in MODES if m in rms},
    }


def score_figures(row: dict) -> dict[str, float | None]:
    """The per-score figures the targets are read on (None where not measured)."""
    h, i = row.get("hybrid"), row.get("id")
    out: dict[str, float | None] = {k: None for k in TARGETS}
    out["passes"] = float(h["passes"]) if h and "passes" in h else None
    if h:
        out["precision"], out["recall"] = h["precision"], h["recall"]
        out["off_membrane"] = float(h["off_membrane"])
        out["timing_median_ms"] = h["timing_abs_ms"]["median"]
        out["timing_p99_ms"] = h["timing_abs_ms"]["p99"]
        out["tip_rms_max_mm"] = max(h["tip_rms_mm"].values()) if h["tip_rms_mm"] else None
        if i and h["tip_rms_mm"] and all(m in i["tip_rms_mm"] for m in h["tip_rms_mm"]):
            out["hybrid_over_id"] = max(h["tip_rms_mm"][m] / i["tip_rms_mm"][m] for m in h["tip_rms_mm"])
    for m in MODES:
        hm = h["tip_rms_mm"].get(m) if h else None
        im = i["tip_rms_mm"].get(m) if i else None
        out[f"tip_rms_mm.{m}.hybrid"] = hm
        out[f"tip_rms_mm.{m}.id"] = im
        out[f"tip_rms_mm.{m}.hybrid_over_id"] = hm / im if hm is not None and im else None
    return out


# Per-mode figures carry the tip RMS targets too (over the scores that play the mode).
MODE_TARGETS: dict[str, tuple[str, str, float]] = {}
for _m in MODES:
    MODE_TARGETS[f"tip_rms_mm.{_m}.hybrid"] = (f"tip RMS {_m}, hybrid (mm)", "le", 5.0)
    MODE_TARGETS[f"tip_rms_mm.{_m}.id"] = (f"tip RMS {_m}, ID only (mm)", "", math.nan)
    MODE_TARGETS[f"tip_rms_mm.{_m}.hybrid_over_id"] = (f"tip RMS {_m}, hybrid ÷ ID", "lt", 1.0)


def _failure(stage: str, e: BaseException) -> dict:
    if isinstance(e, PercscoreError):
        first = e.diagnostics[0] if e.diagnostics else None
        return {"stage": stage, "message": first.format().splitlines()[0] if first else str(e),
                "hint": first.hint if first else None}
    return {"stage": stage, "message": f"internal error: {type(e).__name__}: {e}", "hint": None}


def _score_row(name: str, path: Path, out: Path) -> dict:
    """Compile, plan and simulate one score with each controller; a stage that fails is
    recorded (the other controller is still simulated).  Each performance's impacts go to
    ``out/impacts/NAME.CONTROL.json`` (``percscore.impacts/1``)."""
    from percscore import pipeline
    from percscore.io import atomic_write_text, canonical_json

    row: dict = {"score": name, "file": f"scores/{path.name}", "status": "ok", "failure": None, "failures": []}
    try:
        tl = pipeline.compile_file(path)
    except Exception as e:  # noqa: BLE001 - a failure is a finding, not the end of the run
        row["failures"].append(_failure("compile", e))
    else:
        row.update({"grip": tl.grip, "seated": tl.performer_seat_m is not None, "setup": tl.setup,
                    "meter": f"{tl.meter[0]}/{tl.meter[1]}", "tempo_bpm": float(tl.tempo_bpm),
                    "drums": len(tl.drums), "strokes": len(tl.strokes),
                    "music_s": float(tl.strokes[-1].time_s) if tl.strokes else 0.0,
                    "modes": sorted({s.mode for s in tl.strokes}),
                    "roll_strokes": sum(1 for s in tl.strokes if s.roll_id is not None)})
        try:
            plan, traj = pipeline.plan(tl)
        except Exception as e:  # noqa: BLE001
            row["failures"].append(_failure("plan", e))
        else:
            for c in CONTROLS:
                try:
                    perf, passes = pipeline.simulate_counted(tl, traj, control=c)
                except Exception as e:  # noqa: BLE001
                    row["failures"].append(_failure(f"simulate-{c}", e))
                    continue
                row[c] = control_row(perf, plan)
                row[c]["passes"] = passes
                row[c]["impacts_file"] = f"impacts/{name}.{c}.json"
                atomic_write_text(out / row[c]["impacts_file"], canonical_json(perf.impacts_json()))
    for f in row["failures"]:
        # name the score as the report does (relative to the report folder), so the report
        # is the same wherever it is written
        f["message"] = f["message"].replace(str(path), row["file"])
    if row["failures"]:
        row["status"] = "failed"
        row["failure"] = row["failures"][0]
    figs = score_figures(row)
    row["figures"] = figs
    row["targets"] = {k: (row["status"] == "ok") and _met(how, figs[k], bound)
                      for k, (_, how, bound) in TARGETS.items()}
    row["targets_met"] = sum(row["targets"].values())
    row["met_all"] = row["targets_met"] == len(TARGETS)
    return row


def distribution(rows: list[dict]) -> dict:
    """Median and worst over scores of each figure, with the worst score's name."""
    keys = list(rows[0]["figures"]) if rows else []
    out = {}
    for k in keys:
        vals = [(r["figures"][k], r["score"]) for r in rows if r["figures"].get(k) is not None]
        d: dict = {"n": len(vals)}
        if vals:
            low = k in _WORST_IS_LOW
            worst = min(vals) if low else max(vals)
            d.update(median=float(np.median([v for v, _ in vals])), worst=float(worst[0]), worst_score=worst[1])
        if k in TARGETS:
            label, how, bound = TARGETS[k]
            d.update(label=label, target={"eq": "=", "le": "≤", "lt": "<"}[how] + f" {bound:g}",
                     scores_met=sum(r["targets"][k] for r in rows), scores=len(rows))
            d["met"] = bool(rows) and d["scores_met"] == len(rows)
        elif k == "passes":
            d.update(label=PASSES_LABEL, target=f"≤ {PASSES_AT_MOST}",
                     scores_met=sum(v <= PASSES_AT_MOST for v, _ in vals), scores=len(vals))
            d["met"] = bool(vals) and d["scores_met"] == len(vals)
        elif k in MODE_TARGETS:
            label, how, bound = MODE_TARGETS[k]
            d["label"] = label
            if how:
                # over the simulated scores that play this mode
                d.update(target={"le": "≤", "lt": "<"}[how] + f" {bound:g}",
                         scores_met=sum(_met(how, v, bound) for v, _ in vals), scores=len(vals))
                d["met"] = bool(vals) and d["scores_met"] == len(vals)
        out[k] = d
    return out


def worst_score(rows: list[dict]) -> dict | None:
    """Failures first, then the most targets not met, then the largest hybrid tip RMS."""
    rows = list(rows)
    if not rows:
        return None

    def badness(r):
        tip = r["figures"].get("tip_rms_max_mm")
        return (r["status"] != "ok", len(TARGETS) - r["targets_met"], tip if tip is not None else math.inf)

    r = max(rows, key=badness)
    return {"score": r["score"], "status": r["status"], "failure": r["failure"],
            "targets_not_met": sorted(k for k, v in r["targets"].items() if not v),
            "figures": {k: r["figures"][k] for k in TARGETS}}


def document(seed: int, gen, rows: list[dict], *, complete: bool) -> dict:
    return {
        "schema": SCHEMA, "seed": seed, "n": len(gen.scores), "complete": complete,
        "evaluated": len(rows),
        "generator": {"candidates": len(gen.scores) + len(gen.rejections), "rejected": len(gen.rejections),
                      "rejections": [{"score": gen.scores[x.index][0], "attempt": x.attempt, "message": x.message}
                                     for x in gen.rejections]},
        "targets": {k: {"label": label, "how": how, "bound": bound} for k, (label, how, bound) in TARGETS.items()},
        "scores": rows,
        "failed": sum(r["status"] != "ok" for r in rows),
        "met_all": sum(r["met_all"] for r in rows),
        "distribution": distribution(rows),
        "worst_score": worst_score(rows),
        # the worst of the scores the hybrid controller played to the end
        "worst_simulated_score": worst_score(r for r in rows if "hybrid" in r),
    }


def evaluate_generated(n: int, seed: int, out_dir: str | Path, *,
                       say: Callable[[str], None] | None = None) -> dict:
    """Generate ``n`` scores of ``seed``, simulate each with both controllers, write
    ``out_dir/scores/*.pscore`` and ``out_dir/heldout.json`` (rewritten after every score,
    ``complete: false`` until the last), and return the document."""
    from percscore.evaluation.generate import generate
    from percscore.io import atomic_write_text, canonical_json

    out = Path(out_dir)
    (out / "scores").mkdir(parents=True, exist_ok=True)
    (out / "impacts").mkdir(parents=True, exist_ok=True)
    gen = generate(n, seed)
    if say:
        say(f"generated {len(gen.scores)} scores of seed {seed} ({len(gen.rejections)} candidates refused by check)")
    paths = []
    for name, text in gen.scores:
        p = out / "scores" / f"{name}.pscore"
        atomic_write_text(p, text)
        paths.append(p)
    rows: list[dict] = []
    for k, ((name, text), p) in enumerate(zip(gen.scores, paths)):
        t0 = time.perf_counter()
        row = _score_row(name, p, out)
        rows.append(row)
        if say:
            say(f"[{k + 1}/{len(paths)}] {name}: {_summary(row)} ({time.perf_counter() - t0:.0f} s)")
        atomic_write_text(out / "heldout.json", canonical_json(document(seed, gen, rows, complete=False)))
    doc = document(seed, gen, rows, complete=True)
    atomic_write_text(out / "heldout.json", canonical_json(doc))
    return doc


def _summary(row: dict) -> str:
    if row["status"] != "ok":
        f = row["failure"]
        return f"FAILED at {f['stage']}: {f['message']}"
    fg = row["figures"]
    return (f"{row['targets_met']}/{len(TARGETS)} targets; precision {fg['precision']:.2f} recall "
            f"{fg['recall']:.2f}, timing p99 {_fmt(fg['timing_p99_ms'])} ms, tip RMS worst mode "
            f"{_fmt(fg['tip_rms_max_mm'])} mm")


def _fmt(x, digits: int = 3) -> str:
    return "n/a" if x is None else f"{x:.{digits}g}"


def table(doc: dict) -> str:
    """The distribution as a plain-text table: figure, target, median, worst (score), met."""
    lines = [f"{doc['evaluated']} held-out scores of seed {doc['seed']}: {doc['met_all']} meet every target, "
             f"{doc['failed']} failed; the generator redrew {doc['generator']['rejected']} candidates refused by check"]
    rows = []
    for k, d in doc["distribution"].items():
        if d["n"] == 0 and k not in TARGETS:  # a mode no simulated score plays
            continue
        label = d.get("label") or k
        target = d.get("target", "")
        met = ("met" if d["met"] else f"not met: {d['scores_met']} of {d['scores']} scores meet it") if "met" in d else ""
        med = _fmt(d.get("median"))
        worst = f"{_fmt(d.get('worst'))} ({d['worst_score']})" if d.get("worst_score") else "n/a"
        rows.append((label, target, med, worst, met))
    w = [max(len(r[j]) for r in rows + [("figure", "target", "median", "worst (score)", "")]) for j in range(5)]
    head = ("figure", "target", "median", "worst (score)", "")
    for r in [head] + rows:
        lines.append("  ".join(c.ljust(w[j]) for j, c in enumerate(r)).rstrip())
    for r in doc["scores"]:
        if r["status"] != "ok":
            lines.append(f"failed: {r['score']} at {r['failure']['stage']}: {r['failure']['message']}")
    for key, what in (("worst_score", "worst score"), ("worst_simulated_score", "worst simulated score")):
        ws = doc.get(key)
        if ws:
            lines.append(f"{what}: {ws['score']} ({ws['status']}; not met: {', '.join(ws['targets_not_met']) or 'none'})")
    return "\n".join(lines)


__all__ = ["SCHEMA", "TARGETS", "control_row", "distribution", "evaluate_generated", "table", "worst_score"]
