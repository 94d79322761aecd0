"""Small Performances for live-playback tests, built directly from percscore.types.

(A module with its own name, not conftest.py: several test folders have a conftest.py and
``from conftest import ...`` would pick whichever was imported first.)
"""

from __future__ import annotations

import numpy as np

from percscore.types import Drum, GeomInfo, Impact, Performance, Stroke, Timeline


def make_performance(impact_times: list[float], *, hands: str = "RL", stray: tuple[int, ...] = (),
                     frame_rate_hz: float = 250.0, tail_s: float = 0.3,
                     onset_delay_s: float = 0.0004) -> Performance:
    """A small Performance with impacts at the given times (s), hands alternating.

    Built directly from percscore.types so the scheduler can be tested without physics;
    the tip moves on a known path (x = t, y = hand index, z = 1) so tip messages are checkable.
    """
    drum = Drum(id="D1", size_in=29, pitch="G2", frequency_hz=98.0)
    strokes = []
    impacts = []
    for k, t in enumerate(impact_times):
        hand = hands[k % len(hands)]
        strokes.append(Stroke(index=k, time_s=t, bar=1, beat=1.0 + k, hand=hand, grip="french", mode="legato",
                              location="one-third", drum="D1", dynamic="mf", intensity=0.6, duration_s=0.5,
                              tempo_bpm=120.0))
        impacts.append(Impact(stroke=None if k in stray else k, hand=hand, drum="D1", surface="membrane",
                              time_s=t + onset_delay_s, score_time_s=None if k in stray else t, location="one-third",
                              r_over_R=0.66 + 0.001 * k, theta_rad=1.5, normal_velocity_mps=2.0 + 0.1 * k,
                              peak_force_n=40.0 + k, impulse_ns=0.1, contact_ms=4.0))
    duration = (max(impact_times) if impact_times else 0.0) + tail_s
    tl = Timeline(title="live test", composer="", grip="french", seed=0, meter=(4, 4), tempo_bpm=120.0,
                  drums=(drum,), strokes=tuple(strokes), duration_s=duration)
    F = int(round(duration * frame_rate_hz)) + 1
    t = np.arange(F) / frame_rate_hz
    H = 2
    tip = np.zeros((H, F, 3))
    tip[:, :, 0] = t
    tip[1, :, 1] = 1.0
    tip[:, :, 2] = 1.0
    g = (GeomInfo(name="floor", kind="plane", size=(1.0, 1.0, 0.1), rgba=(1, 1, 1, 1), group="floor"),)
    return Performance(timeline=tl, control="hybrid", t=t, geoms=g, geom_pos=np.zeros((F, 1, 3)),
                       geom_mat=np.tile(np.eye(3), (F, 1, 1, 1)), hands=("R", "L"), tip=tip,
                       tip_target=tip.copy(), wrist=tip.copy(), elbow=tip.copy(), impacts=tuple(impacts),
                       frame_rate_hz=frame_rate_hz)
