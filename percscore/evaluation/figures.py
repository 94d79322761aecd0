"""PNG figures of the evaluation report (matplotlib, Agg, no timestamps in the files)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from percscore import instrument
from percscore.evaluation import metrics
from percscore.evaluation.metrics import ScoreRun
from percscore.io import atomic_path

_META = {"Software": None}
COLORS = {"target": "0.2", "hybrid": "tab:blue", "id": "tab:red"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, metadata=_META)


def fig5_4(runs: list[ScoreRun], path: Path) -> None:
    """Heights of mallet tip, wrist and elbow: target vs hybrid vs ID (FIG 5.4 b, d, f),
    over the first 4 s of the first French score (else the first score)."""
    plt = _plt()
    run = next((r for r in runs if r.timeline.grip == "french"), runs[0])
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ax, what in zip(axes, ("tip", "wrist", "elbow")):
        p0 = run.perf["hybrid"]
        h = 0
        sel = p0.t <= min(4.0, p0.t[-1])
        if what == "tip":
            ax.plot(p0.t[sel], p0.tip_target[h, sel, 2], color=COLORS["target"], lw=1.2, label="target X_t")
        for c in ("id", "hybrid"):
            p = run.perf[c]
            ax.plot(p.t[sel], getattr(p, what)[h, sel, 2], color=COLORS[c], lw=1.0,
                    ls=":" if c == "id" else "-", label=f"{'ID only' if c == 'id' else 'IK + ID (hybrid)'}")
        ax.set_ylabel(f"{what} height (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title(f"{run.name}: {run.perf['hybrid'].hands[0]} hand (cf. thesis FIG 5.4)")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def fig5_5(doc: dict, path: Path) -> None:
    """Tip RMS error and its SD per playing mode, hybrid vs ID (FIG 5.5)."""
    plt = _plt()
    tip = doc["tip_rms_mm"]
    modes = list(tip)
    x = np.arange(len(modes))
    fig, ax = plt.subplots(figsize=(8, 4))
    for k, c in enumerate(("id", "hybrid")):
        vals = [tip[m][c] or 0.0 for m in modes]
        sds = [tip[m][f"{c}_sd"] or 0.0 for m in modes]
        ax.bar(x + (k - 0.5) * 0.38, vals, 0.36, yerr=sds, color=COLORS[c], alpha=0.8, capsize=3,
               label="ID only" if c == "id" else "IK + ID (hybrid)")
    ax.set_xticks(x, modes)
    ax.set_ylabel("mallet-tip RMS error (mm)")
    ax.set_title("Tip tracking error per playing mode (mean over strokes, bars: SD) — cf. FIG 5.5")
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def fig6_7(runs: list[ScoreRun], path: Path) -> None:
    """Impact positions on a unit membrane per location class, with the zones (FIG 6.7)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    t = np.linspace(0, 2 * math.pi, 200)
    ax.plot(np.cos(t), np.sin(t), color="0.3", lw=1.5)
    for lo, hi in instrument.LOCATION_ZONES.values():
        for r in (lo, hi):
            if 0 < r < 1:
                ax.plot(r * np.cos(t), r * np.sin(t), color="0.7", lw=0.8, ls="--")
    colors = {"one-third": "tab:blue", "center": "tab:green", "rim": "tab:orange"}
    place = {}
    for run in runs:
        for p in instrument.place_drums(run.timeline.drums, run.timeline.setup):
            place[(run.name, p.drum.id)] = p
        perf = run.perf["hybrid"]
        for rec, im in zip(metrics.location_records(perf), sorted(metrics.correct_impacts(perf).items())):
            p = place[(run.name, im[1].drum)]
            # rotate so the performer is at the bottom of every drum
            toward = math.atan2(-p.center[1], -p.center[0])
            a = rec["theta_rad"] - toward - math.pi / 2
            ax.scatter(rec["r_over_R"] * math.cos(a), rec["r_over_R"] * math.sin(a), s=10,
                       color=colors[rec["location"]], alpha=0.6)
    for loc, c in colors.items():
        ax.scatter([], [], color=c, label=loc)
    ax.set_aspect("equal")
    ax.set_xlim(-1.05, 1.05)
    ax.set_ylim(-1.05, 1.05)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("Impact locations, performer below (cf. FIG 6.7)", fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def write_all(runs: list[ScoreRun], doc: dict, out: Path) -> None:
    fig5_4(runs, out / "fig5_4_heights.png")
    fig5_5(doc, out / "fig5_5_rms.png")
    fig6_7(runs, out / "fig6_7_locations.png")
