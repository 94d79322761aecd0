"""Contact episodes between mallets and drums, and their matching to scored strokes.

The recorder is fed one simulation step at a time while a mallet is near a drum (the
simulation switches to its fine timestep there), so each episode's normal-force series is
sampled at the simulation rate — the excitation the sound stage uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from percscore import instrument
from percscore.types import Impact, Stroke, Timeline

# An episode ends after this long without force (s): a felt ball that chatters on the head
# and touches again within 2 ms is the same stroke (the head's lowest mode has a period
# of > 4 ms, so the sound could not tell two excitations that close apart).
GAP_S = 0.002
# Matching window around a scored stroke (s): at most this far, and at most this fraction
# of the interval to the same hand's neighbouring strokes.
MATCH_WINDOW_S = 0.060
MATCH_WINDOW_FRACTION = 0.45


@dataclass
class _Episode:
    hand: str
    drum: str
    surface: str
    t0: float
    v_in: float
    forces: list[float] = field(default_factory=list)
    wxyz: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])   # sum of force x position, N m
    wsum: float = 0.0
    missing: int = 0
    depth: float = 0.0
    t_seen: float = 0.0    # s: the step that first recorded it (t0 is back-dated from there)
    shaft_n: float = 0.0   # N: the part of the normal forces summed in wsum the shaft carried

    @property
    def wpos(self) -> np.ndarray:
        """(3,) N m: the contact positions weighted by their normal force, summed."""
        return np.array(self.wxyz)


class ContactRecorder:
    """Accumulates contact episodes from consecutive fine steps."""

    def __init__(self, m: mujoco.MjModel, geom_drum: dict[int, tuple[str, str]],
                 mallet_hand: dict[int, str], head_geoms: dict[str, int]) -> None:
        self.m = m
        self.geom_drum = geom_drum
        self.mallet_hand = mallet_hand
        self.head_geoms = head_geoms
        self._felts = set(head_geoms.values())   # a mallet geom not among them is a shaft
        self.active: dict[tuple[str, str, str], _Episode] = {}
        self.done: list[_Episode] = []
        self._f6 = np.zeros(6)
        # the normal force is read from the pyramid's edge forces (see step); any other
        # cone goes through mj_contactForce
        self._pyramidal = int(m.opt.cone) == int(mujoco.mjtCone.mjCONE_PYRAMIDAL)
        self._v6 = np.zeros(6)
        self.max_depth = 0.0
        self.max_depth_where: tuple[str, str] | None = None
        self.max_depth_hand: str | None = None   # the hand whose mallet it was

    def step(self, d: mujoco.MjData, dt: float) -> None:
        """Record the contacts of the step just taken (their state is at d.time - dt).

        Called at every fine step while a contact is active or an episode is open (it runs
        at 10 kHz there), so it reads MuJoCo's contact arrays once, does the work only
        for the contacts with constraint rows (one or two), and sums in Python floats
        (the same IEEE operations as 3-element arrays, without their per-call cost); a
        contact's normal is read only when it opens an episode.  The normal force is the
        sum of the contact's pyramid-edge forces in ``efc_force``, added in order as
        ``mj_contactForce`` does for a pyramidal cone (the model's): the same bits,
        without a call per contact."""
        t = d.time - dt
        seen: dict[tuple[str, str, str], list] = {}
        n = d.ncon
        if n:
            con = d.contact
            # Most reported contacts are "near" ones (inside the detection gap, no
            # constraint row): skipped by a test on a Python list.  The fields of the
            # contacts are read whole (a few of them, as lists), not gathered per contact.
            efc = con.efc_address[:n].tolist()
            geoms = None
            geom_drum, mallet_hand = self.geom_drum, self.mallet_hand
            for i in range(n):
                a = efc[i]
                if a < 0:
                    continue
                if geoms is None:
                    geoms, dists, poss = con.geom[:n].tolist(), con.dist[:n].tolist(), con.pos[:n].tolist()
                    dims, force = con.dim[:n].tolist(), d.efc_force.tolist()
                g1, g2 = geoms[i]
                if g1 in geom_drum and g2 in mallet_hand:
                    drum_g, mal_g, sign = g1, g2, 1.0
                elif g2 in geom_drum and g1 in mallet_hand:
                    drum_g, mal_g, sign = g2, g1, -1.0
                else:
                    continue
                if self._pyramidal:
                    fn = 0.0
                    for f in force[a:a + 2 * (dims[i] - 1)]:
                        fn += f
                else:
                    mujoco.mj_contactForce(self.m, d, i, self._f6)
                    fn = float(self._f6[0])
                if fn <= 1e-9:
                    continue
                drum, surface = geom_drum[drum_g]
                key = (mallet_hand[mal_g], drum, surface)
                dist = dists[i]
                if -dist > self.max_depth:
                    self.max_depth, self.max_depth_where = -dist, (drum, surface)
                    self.max_depth_hand = mallet_hand[mal_g]
                px, py, pz = poss[i]
                fs = 0.0 if mal_g in self._felts else fn
                s = seen.get(key)
                if s is None:
                    # (the contact index and sign, for the normal if it opens an episode)
                    seen[key] = [fn, fn * px, fn * py, fn * pz, dist, i, sign, fs]
                else:
                    s[0] += fn
                    s[1] += fn * px
                    s[2] += fn * py
                    s[3] += fn * pz
                    s[7] += fs
        for key, (fn, wx, wy, wz, dist, i, sign, fs) in seen.items():
            ep = self.active.get(key)
            if ep is None:
                hand = key[0]
                # frame normal points geom1 -> geom2
                n_out = sign * d.contact.frame[i, :3]
                mujoco.mj_objectVelocity(self.m, d, mujoco.mjtObj.mjOBJ_GEOM, self.head_geoms[hand], self._v6, 0)
                v_in = float(-np.dot(self._v6[3:], n_out))
                # The surface was crossed during the previous step: back-date the onset by
                # the penetration over the approach speed (at most one step).
                back = min(dt, max(0.0, -dist) / max(v_in, 1e-3))
                ep = _Episode(hand=key[0], drum=key[1], surface=key[2], t0=t - back, v_in=v_in, t_seen=t)
                self.active[key] = ep
            if ep.missing:
                ep.forces.extend([0.0] * ep.missing)
                ep.missing = 0
            ep.forces.append(fn)
            w = ep.wxyz
            w[0] += wx
            w[1] += wy
            w[2] += wz
            ep.wsum += fn
            ep.shaft_n += fs
        if not self.active:
            return
        for key in list(self.active):
            if key not in seen:
                ep = self.active[key]
                ep.missing += 1
                if ep.missing * dt >= GAP_S:
                    self.done.append(self.active.pop(key))

    def finish(self) -> list[_Episode]:
        for ep in self.active.values():
            ep.missing = 0
        self.done.extend(self.active.values())
        self.active.clear()
        return sorted(self.done, key=lambda e: (e.t0, e.hand, e.drum))


def episodes_to_impacts(episodes: list[_Episode], placements: dict[str, instrument.DrumPlacement],
                        dt: float) -> list[Impact]:
    """Unmatched Impact records (stroke None) from closed episodes."""
    out = []
    for ep in episodes:
        f = np.array(ep.forces, dtype=np.float64)
        pos = ep.wpos / max(ep.wsum, 1e-12)
        r, th = instrument.polar_on_head(placements[ep.drum], pos)
        out.append(Impact(
            stroke=None, hand=ep.hand, drum=ep.drum, surface=ep.surface, time_s=float(ep.t0),
            score_time_s=None, location=None, r_over_R=float(r), theta_rad=float(th),
            normal_velocity_mps=float(ep.v_in), peak_force_n=float(f.max()), impulse_ns=float(f.sum() * dt),
            contact_ms=float(len(f) * dt * 1000.0), force_n=f, force_rate_hz=1.0 / dt,
            part="shaft" if ep.shaft_n > 0.5 * ep.wsum else "felt",
        ))
    return out


def match_impacts(impacts: list[Impact], timeline: Timeline) -> tuple[list[Impact], tuple[int, ...]]:
    """Link each scored stroke to the impact that realises it.

    For each stroke, the candidates are that hand's impacts within the matching window;
    the one on the scored drum's membrane is preferred, then the strongest.  An impact
    realises at most one stroke; the rest are strays (``stroke=None``).  Returns the
    impacts sorted by time and the strokes without an impact.
    """
    from dataclasses import replace

    impacts = _mark_muffles(impacts, timeline)
    by_hand: dict[str, list[Stroke]] = {}
    for s in timeline.strokes:
        by_hand.setdefault(s.hand, []).append(s)
    taken: dict[int, Stroke] = {}
    missing = []
    for hand, strokes in by_hand.items():
        strokes = sorted(strokes, key=lambda s: s.time_s)
        for k, s in enumerate(strokes):
            lo_gap = s.time_s - strokes[k - 1].time_s if k > 0 else math.inf
            hi_gap = strokes[k + 1].time_s - s.time_s if k + 1 < len(strokes) else math.inf
            before = min(MATCH_WINDOW_S, MATCH_WINDOW_FRACTION * lo_gap)
            after = min(MATCH_WINDOW_S, MATCH_WINDOW_FRACTION * hi_gap)
            cands = [i for i, im in enumerate(impacts)
                     if i not in taken and im.hand == hand and s.time_s - before <= im.time_s <= s.time_s + after
                     and not im.muffle]
            if not cands:
                missing.append(s.index)
                continue
            best = max(cands, key=lambda i: (impacts[i].drum == s.drum and impacts[i].surface == "membrane",
                                             impacts[i].peak_force_n))
            taken[best] = s
    out = []
    for i, im in enumerate(impacts):
        s = taken.get(i)
        if s is not None:
            im = replace(im, stroke=s.index, score_time_s=s.time_s, location=s.location)
        out.append(im)
    out.sort(key=lambda im: (im.time_s, im.hand))
    return out, tuple(sorted(missing))


# ===== muffling
# A dead stroke's own impact lands within a few ms of its scored time (the timing
# correction's tolerance); contacts from this long after the hold's start belong to it.
DEAD_OWN_S = 0.015

def _mark_muffles(impacts: list[Impact], timeline: Timeline) -> list[Impact]:
    """The contacts of a damping hand during its muffling gesture, marked ``muffle``: they
    are neither strokes nor strays."""
    from dataclasses import replace

    from percscore.gestures.muffle import dead_holds, hand_damps, window

    spans = [(m.hand, window(m)[0], window(m)[3]) for m in hand_damps(timeline)]
    # A dead stroke's hold: the contacts after the stroke's own (which the matching takes).
    spans += [(m.hand, w[0] + DEAD_OWN_S, w[3]) for m, w in dead_holds(timeline)]
    if not spans:
        return impacts
    return [replace(im, muffle=True) if any(h == im.hand and a <= im.time_s <= b for h, a, b in spans) else im
            for im in impacts]
