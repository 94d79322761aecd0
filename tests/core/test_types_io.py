import json

import numpy as np
import pytest

from percscore.errors import Diagnostic, PercscoreError
from percscore.io import atomic_path, atomic_write_text, canonical_json
from percscore.types import (
    Audio, Drum, GeomInfo, Impact, Performance, Stroke, Timeline, TipTrajectory, dynamic_intensity,
    intensity_dynamic,
)


def small_timeline():
    s = Stroke(index=0, time_s=0.5, bar=1, beat=2.0, hand="L", grip="german", mode="vertical-accent",
               location="rim", drum="g", dynamic="ff", intensity=1.0, duration_s=0.5, tempo_bpm=120.0,
               tuplet=(3, 2), roll_id=4, line=3, col=7, offset_q=1.0, written_q=1 / 3)
    return Timeline(title="t", composer="c", grip="german", seed=7, meter=(3, 4), tempo_bpm=120.0,
                    drums=(Drum("g", 29, "G2", 98.0),), strokes=(s,), duration_s=1.5)


def test_timeline_json_round_trip():
    tl = small_timeline()
    assert Timeline.from_json(tl.to_json()) == tl


def test_dynamics_scale():
    assert dynamic_intensity("pp") == 0 and dynamic_intensity("ff") == 1
    assert intensity_dynamic(0.75) == "f" and intensity_dynamic(0.61) == "mf" and intensity_dynamic(-3) == "pp"


def test_performance_npz_round_trip(tmp_path):
    F, G = 5, 2
    perf = Performance(
        timeline=small_timeline(), control="hybrid", t=np.arange(F) / 250.0,
        geoms=(GeomInfo("a", "sphere", (0.1, 0, 0), (1, 0, 0, 1), "body"),
               GeomInfo("b", "capsule", (0.02, 0.1, 0), (0, 1, 0, 1), "mallet")),
        geom_pos=np.random.default_rng(0).normal(size=(F, G, 3)), geom_mat=np.tile(np.eye(3), (F, G, 1, 1)),
        hands=("R", "L"), tip=np.zeros((2, F, 3)), tip_target=np.ones((2, F, 3)), wrist=np.zeros((2, F, 3)),
        elbow=np.zeros((2, F, 3)),
        impacts=(Impact(stroke=0, hand="L", drum="g", surface="membrane", time_s=0.5, score_time_s=0.5,
                        location="rim", r_over_R=0.9, theta_rad=-1.0, normal_velocity_mps=2.0, peak_force_n=40.0,
                        impulse_ns=0.1, contact_ms=4.0, force_n=np.array([1.0, 5.0, 2.0]), force_rate_hz=2000.0),),
        missing=(),
    )
    p = tmp_path / "perf.npz"
    perf.save(p)
    back = Performance.load(p)
    assert back.timeline == perf.timeline
    assert back.impacts[0] == perf.impacts[0]
    np.testing.assert_array_equal(back.impacts[0].force_n, [1.0, 5.0, 2.0])
    np.testing.assert_allclose(back.geom_pos, perf.geom_pos, rtol=1e-6)
    # deterministic bytes
    p2 = tmp_path / "perf2.npz"
    perf.save(p2)
    assert p.read_bytes() == p2.read_bytes()
    doc = back.impacts_json()
    assert doc["schema"] == "percscore.impacts/1" and doc["impacts"][0]["stroke"] == 0


def test_shape_checks_reject_malformed_stage_objects():
    with pytest.raises(ValueError, match="tip has shape"):
        TipTrajectory(t=np.zeros(4), hands=("R",), tip=np.zeros((1, 5, 3)), vel=np.zeros((1, 4, 3)),
                      impact_t=np.zeros(0), impact_hand=np.zeros(0, int), impact_stroke=np.zeros(0, int),
                      impact_point=np.zeros((0, 3)))
    with pytest.raises(ValueError):
        Audio(samples=np.zeros(10), sample_rate=48000)


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.wav"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            assert tmp.suffix == ".wav"
            tmp.write_bytes(b"half")
            raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []
    atomic_write_text(target, "ok")
    assert target.read_text() == "ok" and len(list(tmp_path.iterdir())) == 1


def test_canonical_json_is_stable():
    a = canonical_json({"b": 0.1 + 0.2, "a": [-0.0, float("nan")]})
    assert a == canonical_json({"a": [0.0, float("nan")], "b": 0.30000000000000004})
    assert json.loads(a) == {"a": [0.0, None], "b": 0.3}


def test_diagnostic_format_has_position_line_and_caret():
    d = Diagnostic(file="x.pscore", line=2, col=4, message="unknown playing mode 'stacato'",
                   hint="did you mean 'staccato'?", source_line="R8 stacato R8", end_col=11)
    text = d.format()
    lines = text.splitlines()
    assert lines[0] == "x.pscore:2:4: error: unknown playing mode 'stacato'"
    assert lines[2].index("^") == lines[1].index("stacato")
    assert lines[2].count("~") == 6
    assert str(PercscoreError(d)) == text


def test_atomic_write_gives_ordinary_permissions(tmp_path):
    import os
    import stat

    target = tmp_path / "out.json"
    atomic_write_text(target, "{}")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask
