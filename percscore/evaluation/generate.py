"""Seeded held-out scores: short, playable ``.pscore`` exercises written as a composer would.

Entry points::

    generate_scores(n, seed) -> list[(name, text)]
    generate(n, seed) -> Generated        # the same scores, plus what the checker refused

Each score is a few bars (about 5–15 s of music) for one to four drums: tempo 40–208 (a
metronome's marks, of the meter's beat), 4/4, 3/4 or 6/8, French or German grip, a
standing player or a seated one (German: every other pair of scores; French: one pair in
five), every playing mode and impact location, dynamics pp–ff with hairpins, rolls,
drum changes and cross-sticking (the right hand on a drum to the left of the one the left
hand plays next, or the reverse order).

What is *stratified* by the score's number ``i`` (so that a few dozen scores cover it
whatever the seed): the number of drums (``1 + i % 4``), the grip, the meter, the seated
player and the tempo (a golden-ratio sequence over 40–208, offset by the seed).
Everything else is drawn from score ``i``'s own random stream (NumPy's PCG64 seeded with
``[seed, i]``), so the first ``k`` scores of ``generate(n, seed)`` do not depend on ``n``.

Every score is clean under ``percscore check --strict`` (no error, no warning: hand rate,
travel speed).  A candidate the checker refuses is redrawn from the same stream; the
refusals are counted in :attr:`Generated.rejections`.  The reasoning behind these choices
is docs/decisions/0100-held-out-score-generator.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction as F

import numpy as np

from percscore import instrument
from percscore.gestures.playability import MOVE_WARN_MPS, move_peak_speed, move_window
from percscore.types import MODES, Drum

GRIPS = ("french", "german")
METERS = ("4/4", "3/4", "6/8")
DYNAMICS = ("pp", "p", "mp", "mf", "f", "ff")
MODE_SYMBOL = {"legato": "", "tenuto": "-", "accent": ">", "vertical-accent": "^", "staccato": ".",
               "piston": "*"}
LOCATION_LETTER = {"one-third": "o", "center": "c", "rim": "r"}
# Tempo marks: Maelzel's metronome spans 40–208 beats a minute.
TEMPO_RANGE = (40, 208)
# Music per score (s): long enough for a few bars at any tempo, short enough that both
# controllers' simulations of a few dozen scores stay affordable.
DURATION_RANGE_S = (5.0, 12.0)
MAX_BARS = 12
# Shortest inter-onset intervals written (s): alternating hands 0.07 s (16ths at quarter =
# 208 are 0.072 s), one hand 0.1 s (10 strokes/s, under the checker's ~15/s per hand).
MIN_ALTERNATING_IOI_S = 0.07
MIN_SAME_HAND_IOI_S = 0.1
# Rolls: 8–16 strokes a second for the pair of hands (a timpani roll's usual span).
ROLL_RATES = (8, 10, 12, 14, 16)
# A drum size set for each count: a 4-drum set is the standard 32/29/26/23".
SIZES = (32, 29, 26, 23)
# Performer: an adult range around the default 1.75 m / 70 kg; a stool 0.50–0.62 m (the
# German example sits at 0.54 m).
HEIGHT_RANGE_M = (1.60, 1.90)
BMI_RANGE = (20.0, 26.0)
SEAT_RANGE_M = (0.50, 0.62)
# A seated French player's stool is drawn from a stream of its own ([seed, i, this]), not
# from score i's, so that seating French players left every other draw of those scores
# (their music, drums, performer) as it was: only their performer line gains the seat.
FRENCH_SEAT_STREAM = 0x5EA7
# The golden ratio's fractional part: i * PHI mod 1 spreads the tempi of any prefix evenly.
PHI_FRAC = (math.sqrt(5.0) - 1.0) / 2.0
MAX_ATTEMPTS = 200
# A hand changes drum only with at least this much time since its previous stroke (s): a
# player lifts, travels (up to ~0.7 m across a four-drum arc) and prepares; at the
# checker's ~3 m/s that is 0.25 s, and the gesture planner wants its preparation besides.
MIN_MOVE_S = 0.3

_NAMES = ("C", "C#", "D", "Eb", "E", "F", "F#", "G", "Ab", "A", "Bb", "B")


@dataclass(frozen=True)
class Rejection:
    """A candidate the checker refused: score number, attempt, the first diagnostic."""

    index: int
    attempt: int
    message: str


@dataclass(frozen=True)
class Generated:
    scores: tuple[tuple[str, str], ...]       # (name, text)
    rejections: tuple[Rejection, ...]
    attempts: tuple[int, ...]                 # candidates drawn per score (1 = first accepted)


@dataclass(frozen=True)
class _Stratum:
    index: int
    n_drums: int
    grip: str
    meter: str
    seated: bool
    tempo: int


def stratum(index: int, seed: int) -> _Stratum:
    """The stratified header choices of score ``index``."""
    grip = GRIPS[(index + index // 4) % 2]
    offset = float(np.random.default_rng([seed, 0x7E3]).random())
    u = (offset + index * PHI_FRAC) % 1.0
    tempo = int(round(TEMPO_RANGE[0] + (TEMPO_RANGE[1] - TEMPO_RANGE[0]) * u))
    return _Stratum(index=index, n_drums=1 + index % 4, grip=grip, meter=METERS[(index // 8) % 3],
                    seated=seated(index, grip), tempo=tempo)


def seated(index: int, grip: str) -> bool:
    """Whether score ``index`` of this grip is played seated: German scores in pairs, every
    other pair; French ones in every fifth pair from the fourth (scores 7, 16, 26, 37, ...:
    four in 40, on 4, 1, 3 and 2 drums, as the pairs' period of 5 runs across the drum
    count's of 4), so the first seven scores of every seed are those of a generator that
    seated German players only."""
    if grip == "german":
        return (index // 2) % 2 == 0
    return (index // 2) % 5 == 3


def _pitches(size: int) -> list[str]:
    lo, hi = (instrument.midi_number(p) for p in instrument.DRUM_RANGES[size])
    return [f"{_NAMES[m % 12]}{m // 12 - 1}" for m in range(lo, hi + 1)]


def _token(mode: str | None, hand: str, value: str | None, location: str | None = None,
           drum: str | None = None, dynamic: str | None = None) -> str:
    t = (MODE_SYMBOL[mode] if mode else "") + hand + (value or "")
    if location:
        t += LOCATION_LETTER[location]
    if drum:
        t += "@" + drum
    if dynamic:
        t += "!" + dynamic
    return t


# note value tokens by length in quarter notes
_VALUE = {F(4): "1", F(3): "2.", F(2): "2", F(3, 2): "4.", F(1): "4", F(3, 4): "8.", F(1, 2): "8",
          F(1, 4): "16", F(1, 8): "32"}


class _Writer:
    """Draws one candidate score's text from ``rng`` for a stratum."""

    def __init__(self, st: _Stratum, seed: int, rng: np.random.Generator) -> None:
        self.st, self.seed, self.rng = st, seed, rng
        self.lines: list[str] = []
        self.value: str | None = None      # the note value in force (carries forward)
        self.q = F(0)                      # position (quarters)
        self.last: dict[str, tuple[float, str, str] | None] = {"R": None, "L": None}  # hand -> (t, drum, location)
        self.location = "one-third"        # the location in force

    def pick(self, seq, p=None):
        return seq[int(self.rng.choice(len(seq), p=p))]

    def header(self) -> None:
        st, rng = self.st, self.rng
        sizes = sorted((int(s) for s in rng.choice(SIZES, size=st.n_drums, replace=False)), reverse=True)
        self.drums = []
        for s in sizes:
            pitch = self.pick(_pitches(s))
            self.drums.append(Drum(id=f"d{s}", size_in=s, pitch=pitch, frequency_hz=instrument.pitch_frequency(pitch)))
        self.setup = self.pick(("low-left", "low-right"))
        places = instrument.place_drums(self.drums, self.setup)
        self.places = {p.drum.id: p for p in places}
        # drum ids from the player's left to right (x is the player's right)
        self.left_to_right = [p.drum.id for p in sorted(places, key=lambda p: p.center[0])]
        num, den = (int(x) for x in st.meter.split("/"))
        self.beat_q = F(3, 2) if den == 8 else F(1)
        self.beats = num // 3 if den == 8 else num
        self.sec_per_q = 60.0 / (st.tempo * float(self.beat_q))
        bar_s = float(self.beats * self.beat_q) * self.sec_per_q
        target = float(rng.uniform(*DURATION_RANGE_S))
        self.bars = int(np.clip(round(target / bar_s), 1, MAX_BARS))
        height = float(rng.uniform(*HEIGHT_RANGE_M))
        mass = float(rng.uniform(*BMI_RANGE)) * height ** 2
        tempo = f"4.={st.tempo}" if den == 8 else f"{st.tempo}"
        perf = f"performer height {height:.2f} mass {mass:.0f}"
        if st.seated:
            seat_rng = rng if st.grip == "german" else np.random.default_rng([self.seed, st.index, FRENCH_SEAT_STREAM])
            perf += f" seat {float(seat_rng.uniform(*SEAT_RANGE_M)):.2f}"
        name = self.name()
        self.lines += [f"# Held-out score {st.index} of seed {self.seed} (percscore.evaluation.generate).",
                       f'title "{name}"', f"grip {st.grip}", f"tempo {tempo}", f"meter {st.meter}"]
        self.lines += [f"drum {d.id} {d.size_in}in {d.pitch}" for d in self.drums]
        self.lines += [f"setup {self.setup}", perf, f"seed {int(rng.integers(0, 10_000))}", ""]

    def name(self) -> str:
        st = self.st
        pose = "seated" if st.seated else "standing"
        return (f"s{self.seed}-{st.index:03d}-{st.grip}-{pose}-{st.n_drums}dr-"
                f"{st.meter.replace('/', '_')}-t{st.tempo}")

    # -- music ------------------------------------------------------------------------
    def subdivisions(self) -> list[F]:
        """Note values (quarters) that fill a beat evenly and that the hands can play."""
        opts = [self.beat_q, F(1, 2), F(1, 4)]   # quarters (dotted in 6/8), 8ths, 16ths
        return [v for v in opts if float(v) * self.sec_per_q >= MIN_ALTERNATING_IOI_S]

    def music(self) -> None:
        rng = self.rng
        dyn = self.pick(DYNAMICS)
        mode0 = MODES[self.st.index % len(MODES)]
        self.lines.append(f"{dyn}")
        self.lines.append(f"mode {mode0}")
        self.drum = self.pick(self.left_to_right)
        self.lines.append(f"drum {self.drum}")
        self.dyn_i = DYNAMICS.index(dyn)
        total_beats = self.bars * self.beats
        beat = 0
        for bar in range(self.bars):
            out: list[str] = []
            if bar and rng.random() < 0.35:
                out.append(f"mode {self.pick(MODES)}")
            if bar and len(self.left_to_right) > 1 and rng.random() < 0.3:
                self.drum = self.pick([d for d in self.left_to_right if d != self.drum])
                out.append(f"drum {self.drum}")
            if rng.random() < 0.2:
                self.location = self.pick(("one-third", "center", "rim"), p=(0.5, 0.25, 0.25))
                out.append(f"location {self.location}")
            left = total_beats - beat
            r = rng.random()
            if r < 0.3 and left >= 2:
                up = self.dyn_i < 5 and (self.dyn_i == 0 or rng.random() < 0.5)
                tgt = int(rng.integers(self.dyn_i + 1, 6)) if up else int(rng.integers(0, self.dyn_i))
                span = int(rng.integers(2, min(left, 2 * self.beats) + 1))
                out.append(f"{'cresc' if up else 'dim'} to {DYNAMICS[tgt]} over {span} beats")
                self.dyn_i = tgt
            elif r < 0.5:
                self.dyn_i = int(rng.integers(0, 6))
                out.append(DYNAMICS[self.dyn_i])
            b = 0
            while b < self.beats:
                n = min(self.beats - b, int(rng.integers(1, 3)))
                out.append(self.cell(n))
                b += n
            beat += self.beats
            self.lines.append(" ".join(x for x in out if x) + " |")

    def cell(self, nbeats: int) -> str:
        """``nbeats`` beats of music: a run, a long note, a roll or a rest."""
        rng = self.rng
        length = self.beat_q * nbeats
        kind = self.pick(("run", "long", "roll", "rest"), p=(0.62, 0.16, 0.16, 0.06))
        if kind == "roll" and length in _VALUE:
            return self.roll(length)
        if kind == "rest" and length in _VALUE:
            return self.rest(length)
        if kind == "long" and length in _VALUE:
            return self.stroke(self.pick("RL"), length)
        subs = self.subdivisions()
        v = self.pick(subs)
        count = int(length / v)
        pattern = self.pick(("alternate", "double", "one-hand"), p=(0.7, 0.15, 0.15))
        if pattern == "one-hand" and float(v) * self.sec_per_q < MIN_SAME_HAND_IOI_S:
            pattern = "alternate"
        if pattern == "double" and 2 * float(v) * self.sec_per_q < MIN_SAME_HAND_IOI_S:
            pattern = "alternate"
        h0 = self.pick("RL")
        other = "L" if h0 == "R" else "R"
        if pattern == "alternate":
            hands = [h0 if k % 2 == 0 else other for k in range(count)]
        elif pattern == "double":
            hands = [h0 if (k // 2) % 2 == 0 else other for k in range(count)]
        else:
            hands = [h0] * count
        drums = self.drums_for(hands)
        accent = self.pick(MODES) if rng.random() < 0.35 else None
        group = max(1, int(self.beat_q / v))   # the accent falls on each beat
        toks = []
        for k, (h, d) in enumerate(zip(hands, drums)):
            mode = accent if (accent and k % group == 0) else None
            loc = None
            if rng.random() < 0.06:
                loc = self.pick(("center", "rim"))
            dyn = self.pick(("pp", "ff")) if rng.random() < 0.03 else None
            toks.append(self.stroke(h, v, mode=mode, location=loc, drum=d, dynamic=dyn))
        return " ".join(toks)

    def drums_for(self, hands: list[str]) -> list[str | None]:
        """Drums of a run (None: the drum in force).  With two or more drums: stay, move
        the whole run to another drum halfway, split the hands over two neighbouring drums
        (each on its own side), or cross them (the right hand on the left drum)."""
        if len(self.left_to_right) < 2 or len(hands) < 2:
            return [None] * len(hands)
        how = self.pick(("stay", "move", "split", "cross"), p=(0.35, 0.2, 0.2, 0.25))
        if how == "stay" or len(set(hands)) < 2 and how in ("split", "cross"):
            return [None] * len(hands)
        if how == "move":
            new = self.pick([d for d in self.left_to_right if d != self.drum])
            half = len(hands) // 2
            return [None] * half + [new] * (len(hands) - half)
        j = int(self.rng.integers(0, len(self.left_to_right) - 1))
        left, right = self.left_to_right[j], self.left_to_right[j + 1]
        if how == "split":
            side = {"L": left, "R": right}
        else:
            side = {"R": left, "L": right}
        return [side[h] for h in hands]

    def roll(self, length: F) -> str:
        rate = self.pick(ROLL_RATES)
        h = self.pick("RL")
        other = "L" if h == "R" else "R"
        want = self.pick(self.left_to_right) if len(self.left_to_right) > 1 and self.rng.random() < 0.3 else self.drum
        t0, loc = self.t(), self.location
        for d in (want, self.spot(h)[0]):
            if self.can_move(h, t0, d, loc) and self.can_move(other, t0 + 1.0 / rate, d, loc):
                break
        else:
            return self.stroke(h, length)   # no roll here: the hands cannot both get there
        t1 = t0 + float(length) * self.sec_per_q
        self.last[h] = (t1 - 2.0 / rate, d, loc)
        self.last[other] = (t1 - 1.0 / rate, d, loc)
        self.q += length
        self.value = None     # a roll's value is its own; write the next stroke's
        tok = _token(None, h, _VALUE[length], drum=d if d != self.drum else None)
        return f"roll {tok} at {rate}/s"

    # -- time and where the hands strike --------------------------------------------------
    def t(self) -> float:
        return float(self.q) * self.sec_per_q

    def spot(self, hand: str) -> tuple[str, str]:
        """(drum, location) of the hand's previous stroke (the ones in force before any)."""
        prev = self.last[hand]
        return (prev[1], prev[2]) if prev else (self.drum, self.location)

    def can_move(self, hand: str, t: float, drum: str, location: str) -> bool:
        """Whether ``hand`` may strike (``drum``, ``location``) at ``t``.  A change of drum
        needs MIN_MOVE_S since the hand's previous stroke; any change of strike point must
        stay under the playability rule's warning speed (``MOVE_WARN_MPS``, the peak carry
        over the hand's free time), so ``check --strict`` finds nothing to say."""
        prev = self.last[hand]
        if prev is None or (prev[1], prev[2]) == (drum, location):
            return True
        dt = t - prev[0]
        if prev[1] != drum and dt < MIN_MOVE_S:
            return False
        a = instrument.strike_point(self.places[prev[1]], prev[2], hand)
        b = instrument.strike_point(self.places[drum], location, hand)
        return move_peak_speed(float(np.linalg.norm(b - a)), *move_window(prev[0], t)) <= MOVE_WARN_MPS

    def rest(self, length: F) -> str:
        self.q += length
        self.value = None
        return "z" + _VALUE[length]

    def stroke(self, hand: str, value: F, *, mode=None, location=None, drum=None, dynamic=None) -> str:
        t = self.t()
        d, loc = drum or self.drum, location or self.location
        if not self.can_move(hand, t, d, loc):
            # keep what can be reached: the drum with the hand's previous location, else
            # where the hand struck last
            d, loc = (d, self.spot(hand)[1]) if self.can_move(hand, t, d, self.spot(hand)[1]) else self.spot(hand)
        self.last[hand] = (t, d, loc)
        self.q += value
        vt = _VALUE[value]
        written = vt if vt != self.value else None
        self.value = vt
        return _token(mode, hand, written, loc if loc != self.location else None, d if d != self.drum else None,
                      dynamic)

    def text(self) -> str:
        self.header()
        self.music()
        return "\n".join(self.lines) + "\n"


def _first_problem(text: str, name: str) -> str | None:
    """The first error or warning ``percscore check`` reports for ``text``, else None."""
    from percscore import dsl

    diags = dsl.check_text(text, f"{name}.pscore")
    return diags[0].format().splitlines()[0] if diags else None


def generate(n: int, seed: int) -> Generated:
    """``n`` held-out scores of ``seed``, each clean under ``percscore check --strict``."""
    if n < 0:
        raise ValueError("n must be >= 0")
    scores, rejections, attempts = [], [], []
    for i in range(n):
        st = stratum(i, seed)
        rng = np.random.default_rng([seed, i])
        for attempt in range(1, MAX_ATTEMPTS + 1):
            w = _Writer(st, seed, rng)
            text = w.text()
            problem = _first_problem(text, w.name())
            if problem is None:
                scores.append((w.name(), text))
                attempts.append(attempt)
                break
            rejections.append(Rejection(index=i, attempt=attempt, message=problem))
        else:  # pragma: no cover - the writer's limits keep refusals rare
            raise RuntimeError(f"score {i} of seed {seed}: no candidate passed check in {MAX_ATTEMPTS} draws")
    return Generated(scores=tuple(scores), rejections=tuple(rejections), attempts=tuple(attempts))


def generate_scores(n: int, seed: int) -> list[tuple[str, str]]:
    """``n`` held-out ``(name, text)`` scores of ``seed``: the same (n, seed), the same bytes."""
    return list(generate(n, seed).scores)


__all__ = ["Generated", "Rejection", "generate", "generate_scores", "stratum"]
