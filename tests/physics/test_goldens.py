"""Every example, played by the simulated percussionist (hybrid controller, default
settings, as ``percscore simulate`` plays it), against its physics golden under
tests/goldens/physics/: per impact its onset time, drum, surface and the stroke it is
linked to, the strokes with no impact, and the hybrid tip RMS per playing mode (the
``tip_rms_mm`` figure of ``percscore evaluate``'s reports).

Tolerances (the physics stage's golden contract): onset times within 0.5 ms, the same
impacts (count, drum, surface, stroke) and the same missing strokes, tip RMS within
0.5 mm per mode.  Goldens are rounded (times to 0.01 ms, RMS to 0.001 mm) so they diff
cleanly and only move when the performance does.

Regenerate after a deliberate change of the physics with
``pytest tests/physics/test_goldens.py --update-goldens`` and review the diff.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from percscore import pipeline
from percscore.cli.main import main
from percscore.evaluation.heldout import control_row

pytestmark = pytest.mark.slow   # about 20 s of simulation (decision 0165)

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
GOLDENS = ROOT / "tests" / "goldens" / "physics"
EXAMPLE_FILES = sorted(EXAMPLES.glob("*.pscore"))

SCHEMA = "percscore.physics-golden/1"
TIME_TOL_MS = 0.5      # onset time of each impact
RMS_TOL_MM = 0.5       # hybrid tip RMS of each mode
REGENERATE = "if intended, run pytest tests/physics/test_goldens.py --update-goldens and review the diff"


def _impact(i: dict) -> dict:
    out = {"time_ms": round(i["time_s"] * 1000.0, 2), "drum": i["drum"], "surface": i["surface"],
           "stroke": i["stroke"]}
    if i.get("muffle"):
        out["muffle"] = True
    return out


def golden_document(path: Path, impacts: dict, tip_rms_mm: dict[str, float]) -> dict:
    """The golden's content from an impacts document (``percscore.impacts/1``) and the tip
    RMS per mode."""
    return {"schema": SCHEMA, "score": path.relative_to(ROOT).as_posix(), "control": "hybrid",
            "tip_rms_mm": {m: round(v, 3) for m, v in tip_rms_mm.items()},
            "missing": list(impacts["missing"]),
            "impacts": [_impact(i) for i in impacts["impacts"]]}


def golden_text(doc: dict) -> str:
    """Stable text, one impact a line (small files, readable diffs)."""
    head = {k: v for k, v in doc.items() if k != "impacts"}
    lines = ["{"] + [f"  {json.dumps(k)}: {json.dumps(v, sort_keys=True)}," for k, v in head.items()]
    rows = [f"    {json.dumps(i, sort_keys=True)}" for i in doc["impacts"]]
    lines += ['  "impacts": [', ",\n".join(rows), "  ]", "}"] if rows else ['  "impacts": []', "}"]
    return "\n".join(lines) + "\n"


def differences(got: dict, want: dict) -> list[str]:
    """What differs beyond the tolerances (empty when the performance matches)."""
    out = []
    if got["missing"] != want["missing"]:
        out.append(f"missing strokes {got['missing']} (golden {want['missing']})")
    if set(got["tip_rms_mm"]) != set(want["tip_rms_mm"]):
        out.append(f"modes {sorted(got['tip_rms_mm'])} (golden {sorted(want['tip_rms_mm'])})")
    for m in sorted(set(got["tip_rms_mm"]) & set(want["tip_rms_mm"])):
        g, w = got["tip_rms_mm"][m], want["tip_rms_mm"][m]
        if abs(g - w) > RMS_TOL_MM:
            out.append(f"tip RMS {m} {g:.3f} mm (golden {w:.3f} mm, tolerance {RMS_TOL_MM} mm)")
    gi, wi = got["impacts"], want["impacts"]
    if len(gi) != len(wi):
        out.append(f"{len(gi)} impacts (golden {len(wi)})")
    for k, (g, w) in enumerate(zip(gi, wi)):
        same = {key: g.get(key) == w.get(key) for key in ("drum", "surface", "stroke", "muffle")}
        if not all(same.values()) or abs(g["time_ms"] - w["time_ms"]) > TIME_TOL_MS:
            out.append(f"impact {k}: {g} (golden {w})")
        if len(out) >= 8:
            out.append("...")
            break
    return out


def simulated_document(path: Path) -> dict:
    # compile from the repository so the golden names the score as a user types it
    old = os.getcwd()
    os.chdir(ROOT)
    try:
        tl = pipeline.compile_file(path.relative_to(ROOT))
        plan, traj = pipeline.plan(tl)
        perf = pipeline.simulate(tl, traj, control="hybrid")
    finally:
        os.chdir(old)
    return golden_document(path, perf.impacts_json(), control_row(perf, plan)["tip_rms_mm"])


def test_there_are_examples_to_play():
    assert len(EXAMPLE_FILES) >= 8


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.stem)
def test_example_plays_as_its_golden(path: Path, update_goldens: bool):
    doc = simulated_document(path)
    golden = GOLDENS / f"{path.stem}.json"
    text = golden_text(doc)
    assert json.loads(text) == doc
    if update_goldens:
        GOLDENS.mkdir(parents=True, exist_ok=True)
        golden.write_text(text, encoding="utf-8")
        return
    assert golden.exists(), f"no physics golden for {path.name}; run pytest --update-goldens"
    want = json.loads(golden.read_text(encoding="utf-8"))
    assert want["schema"] == SCHEMA and want["score"] == doc["score"]
    diff = differences(doc, want)
    assert not diff, f"{path.name} plays differently from its physics golden:\n  " + "\n  ".join(diff) + f"\n{REGENERATE}"


def test_simulate_cli_impacts_match_the_golden(tmp_path, capsys):
    """The impacts file ``percscore simulate --impacts`` writes is what the goldens hold
    (the shortest example, through the console entry)."""
    path = EXAMPLES / "validation-legato.pscore"
    out = tmp_path / "impacts.json"
    assert main(["simulate", str(path), "--impacts", str(out), "-q"]) == 0
    assert "13/13 strokes struck" in capsys.readouterr().err
    got = json.loads(out.read_text())
    want = json.loads((GOLDENS / f"{path.stem}.json").read_text(encoding="utf-8"))
    doc = golden_document(path, got, want["tip_rms_mm"])
    assert not differences(doc, want)


def test_every_physics_golden_has_an_example():
    stems = {p.stem for p in EXAMPLE_FILES}
    orphans = [g.name for g in GOLDENS.glob("*.json") if g.stem not in stems]
    assert not orphans, f"physics goldens without an example: {orphans}"
