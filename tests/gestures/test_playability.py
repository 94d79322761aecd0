"""`percscore check` and `percscore compile` judge playability alike: on written cases and
on a seeded set of generated scores (1-4 drums, several tempi, cross-drum moves) they
both reject with the same messages at the same positions, or both warn the same, or both
pass; warnings come in source order and move with the tempo only where their number
crosses its limit; whatever the rule accepts, the planner plans within the rule's speed."""

from __future__ import annotations

import os
import random
import re
import subprocess
import sys
from pathlib import Path

import pytest

from percscore import dsl
from percscore.cli.main import main
from percscore.errors import PercscoreError
from percscore.gestures import playability as P
from percscore.gestures.plan import make_plan

HEAD = re.compile(r"^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): (?P<sev>error|warning): (?P<msg>.*)$")
FOUR = "drum C 32in D2\ndrum D 29in F2\ndrum E 26in Bb2\ndrum F 23in D3\n"


def _blocks(stderr: str) -> list[tuple[str, str]]:
    """(severity, whole printed diagnostic: header, source line, caret, hint) in order."""
    out: list[list] = []
    for line in stderr.splitlines():
        m = HEAD.match(line)
        if m:
            out.append([m["sev"], [line]])
        elif out:
            out[-1][1].append(line)
    return [(sev, "\n".join(lines)) for sev, lines in out]


def _cli(capsys, *args: str) -> tuple[int, str]:
    rc = main(list(args))
    return rc, capsys.readouterr().err


def judge(capsys, path: Path, tmp_path: Path) -> tuple[str, list[str]]:
    """Run check and compile on a score; assert they agree; ("reject" | "warn" | "pass", blocks)."""
    out = tmp_path / (path.stem + ".json")
    rc_check, err_check = _cli(capsys, "check", str(path))
    rc_strict, _ = _cli(capsys, "check", "--strict", "--quiet", str(path))
    rc_compile, err_compile = _cli(capsys, "compile", str(path), "-o", str(out))
    check, comp = _blocks(err_check), _blocks(err_compile)
    assert "Traceback" not in err_check + err_compile and "internal error" not in err_compile
    positions = [tuple(int(x) for x in HEAD.match(b.splitlines()[0]).group("line", "col")) for _, b in check]
    assert positions == sorted(positions), err_check      # in source order
    errors = [b for s, b in check if s == "error"]
    warnings = [b for s, b in check if s == "warning"]
    if errors:
        assert rc_check == 1 and rc_compile == 1, (path.read_text(), err_check, err_compile)
        assert [b for s, b in comp] == errors        # compile prints exactly check's errors
        assert not out.exists()
        return "reject", errors
    assert rc_check == 0 and rc_compile == 0, (path.read_text(), err_check, err_compile)
    assert [b for s, b in comp if s == "warning"] == warnings and len(comp) == len(warnings)
    assert rc_strict == (1 if warnings else 0)
    return ("warn" if warnings else "pass"), warnings


def _score(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / f"{name}.pscore"
    p.write_text(text)
    return p


# --- written cases ---------------------------------------------------------------------------

CASES = {
    # the right hand crosses the whole four-drum set between two eighths
    "four-drum-cross": (FOUR + "tempo 160\nR8@C L@D R@F L@E R@C L@F R@C L@D |\n", "reject"),
    "two-drum-sixteenths": ("tempo 120\ndrum D 29in F2\ndrum F 23in D3\nR8@D L@D R@F L@F R@D L@D R@F L@F |\n"
                            "R16@D R@F R@D R@F L4 L L |\n", "reject"),
    "carry-warned": (FOUR + "tempo 100\nR4@C R@F z2 |\n", "warn"),
    # each hand on its own side (R4@C L@F would cross the hands over the whole set)
    "carry-fine": (FOUR + "tempo 60\nL4@C R@F L@D R@E |\n", "pass"),
    # cross-sticking between neighbouring drums, in both orders of the hands
    "neighbour-cross": (FOUR + "tempo 4.=40 meter 6/8\nR8@C L@D R@C L@D R@C L@D | z4. z4. | L8@F R@E L@F R@E L@F R@E |\n",
                        "pass"),
    # the right hand on the 32" drum at the left while the left hand plays the 23" at the
    # right, an eighth apart even at dotted quarter = 40: out of the arms' reach
    "crossed-over-the-set": (FOUR + "tempo 4.=40 meter 6/8\nR8@C L@F R@C L@F R@C L@F |\n", "reject"),
    "crossed-over-a-drum": (FOUR + "tempo 60\nL4@F R@D L@F R@D |\n", "reject"),
    # the left hand at the centre of the 23" drum at the far right: past its reach across
    # the body; at the one-third spot it plays
    "across-too-far": (FOUR + "tempo 60\nlocation center R4@F L@F R@F L@F |\n", "reject"),
    "across-within-reach": (FOUR + "tempo 60\nR4@F L@F R@F L@F |\n", "pass"),
    "same-hand-too-close": ("tempo 200 meter 1/4\nR32 R R R R R R R |\n", "reject"),
    "same-hand-fast": ("tempo 120 meter 1/4\nR32 R R R R R R R |\n", "warn"),
    "center-to-rim-fast": ("tempo 160\ndrum A 29in F2\nR16c R16r R16c R16r R4 L2 |\n", "reject"),
    # one stroke with two findings: a carry to the center and a fast run, both reported
    "center-and-rate": ("drum F 23in D3\ntempo 228 meter 2/4\nR16 R16c R16 R16 R16 R16 R16 R16 |\n", "warn"),
    "alternating-fine": ("tempo 120\ndrum A 29in F2 drum B 26in C3\nR8@A L@B R@A L@B R@A L@B R@A L@B |\n", "pass"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_check_and_compile_agree_on_written_cases(name, capsys, tmp_path):
    text, expected = CASES[name]
    verdict, blocks = judge(capsys, _score(tmp_path, name, text), tmp_path)
    assert verdict == expected, blocks
    if name == "center-and-rate":
        heads = [b.splitlines()[0] for b in blocks]
        assert [h.split(": warning: ")[0].rsplit(":", 2)[1:] for h in heads] == [["3", "5"], ["3", "5"], ["3", "10"]]
        assert "to the center of drum 'F'" in heads[0] and "strikes 15.2 times a second" in heads[1]
    if name == "four-drum-cross":
        # named: the hand, the stroke (position, bar and beat), the speed, the limit and its
        # source; the hint says what to change
        first = blocks[0].splitlines()
        assert first[0].startswith(f"{tmp_path / name}.pscore:6:10: error: hand R must move 1.43 m ")
        assert "from drum 'C' to drum 'F' in 0.37 s for this stroke (bar 1, beat 2)" in first[0]
        assert "peak 5.8 m/s, over the 5.0 m/s limit (the fastest downstrokes peak at 1.5-6.5 m/s)" in first[0]
        hint = first[-1]
        assert hint.startswith("    hint: give this stroke to hand L") and "slow down to about quarter = " in hint
        assert "3 places apart" in hint


def test_check_refuses_what_compile_refuses_as_a_user_runs_them(tmp_path):
    """Subprocesses, no --strict: the four-drum cross that check used to pass."""
    p = _score(tmp_path, "cross", FOUR + "tempo 160\nR8@C L@D R@F L@E R@C L@F R@C L@D |\n")
    env = {k: v for k, v in os.environ.items() if k != "PERCSCORE_DEBUG"}

    def run(*args):
        return subprocess.run([sys.executable, "-m", "percscore", *args], cwd=tmp_path, capture_output=True,
                              text=True, timeout=120, env=env)

    c, k = run("check", p.name), run("compile", p.name, "-o", "x.json")
    assert c.returncode == 1 and k.returncode == 1
    errors = [b for sev, b in _blocks(c.stderr) if sev == "error"]
    assert errors == [b for _, b in _blocks(k.stderr)] and len(errors) == 3   # R's two carries over the set
    assert "the hands cross 1.38 m" in errors[2]     # and R@C while L is on F: crossed over the set
    assert [sev for sev, _ in _blocks(c.stderr)] == ["error", "error", "error", "warning"]  # then L's F -> D
    assert not (tmp_path / "x.json").exists()


def test_a_pattern_is_reported_once_at_its_worst_use_and_findings_come_in_source_order(capsys, tmp_path):
    text = (FOUR + "pattern jump { R4@C R4@F }\n"     # line 5: each use asks for a carry
            "tempo 90 R4@C R@F z2 |\n"               # bar 1: a carry of 3.2 m/s, first in time
            "jump z2 |\n"                            # bar 2: the pattern at 90: 3.2 m/s
            "tempo 100 jump z2 |\n"                  # bar 3: at 100: 3.6 m/s, its worst use
            "tempo 40 jump z2 |\n")                  # bar 4: fine
    verdict, blocks = judge(capsys, _score(tmp_path, "pattern", text), tmp_path)
    assert verdict == "warn"
    heads = [HEAD.match(b.splitlines()[0]) for b in blocks]
    assert [(int(h["line"]), int(h["col"])) for h in heads] == [(5, 21), (6, 15)]   # source order
    assert "(bar 3, beat 2): peak 3.6 m/s" in heads[0]["msg"] and "(bar 1, beat 2): peak 3.2 m/s" in heads[1]["msg"]


def test_what_the_rule_accepts_the_planner_plans_at_the_rules_speeds():
    """The planner's carries are the rule's numbers, within its limit."""
    planned_scores = 0
    for seed in range(12):
        try:
            tl = dsl.compile_text(_generated(random.Random(seed)), f"g{seed}.pscore")
        except PercscoreError:
            continue
        planned_scores += 1
        rule = {(m.stroke, m.hand): m.peak_mps for m in P.moves(tl.strokes, tl.drums, tl.setup)}
        r = make_plan(tl)
        planned = {(d.stroke, d.hand): d.move_speed_mps for d in r.details if d.move_speed_mps > 0}
        assert planned.keys() == rule.keys()
        for key, v in planned.items():
            assert v == pytest.approx(rule[key], rel=1e-9) and v <= P.MOVE_MAX_MPS
    assert planned_scores >= 4


# --- generated scores ------------------------------------------------------------------------

DRUM_SET = (("C", 32, "D2"), ("D", 29, "F2"), ("E", 26, "Bb2"), ("F", 23, "D3"))


def _generated(rng: random.Random, tempo: float | None = None) -> str:
    """Two or three bars of 4/4 on 1-4 drums: eighths and sixteenths, both hands, moves."""
    n = rng.randint(1, 4)
    drums = rng.sample(DRUM_SET, n)
    lines = [f"drum {d} {s}in {p}" for d, s, p in drums]
    lines.append(f"setup {rng.choice(['low-left', 'low-right'])}")
    lines.append(f"tempo {tempo if tempo is not None else rng.choice([48, 60, 72, 90, 108, 132, 160, 200])}")
    ids = [d for d, _, _ in drums]
    for _ in range(rng.randint(2, 3)):
        toks, left = [], 16
        while left:
            v = rng.choice([v for v in (4, 8, 16) if 16 // v <= left])
            left -= 16 // v
            hand = rng.choice("RL")
            loc = rng.choice(["", "", "c", "r"])
            toks.append(f"{hand}{v}{loc}@{rng.choice(ids)}")
        lines.append(" ".join(toks) + " |")
    return "\n".join(lines) + "\n"


def test_generated_scores_check_and_compile_agree(capsys, tmp_path):
    verdicts = {}
    for seed in range(48):
        p = _score(tmp_path, f"gen{seed}", _generated(random.Random(1000 + seed)))
        verdicts[seed], _ = judge(capsys, p, tmp_path)
    counts = {v: list(verdicts.values()).count(v) for v in ("reject", "warn", "pass")}
    assert all(c >= 3 for c in counts.values()), counts   # the set covers every outcome


def _findings(text: str, name: str):
    """check's diagnostics as {(line, col, kind): (severity, number)}, in printed order."""
    diags = dsl.check_text(text, name)
    out = {}
    for d in diags:
        m = re.search(r"peak (\d+\.\d+) m/s|strikes (\d+\.\d+) times|again (\d+(?:\.\d+)?) ms"
                      r"|the hands cross (\d+\.\d+) m|it lies (\d+\.\d+) m to the player", d.message)
        assert m, d.message
        kind = "reach" if m[1] else "crossing" if m[4] or m[5] else "rate"
        number = float(m[1] or m[2] or m[4] or m[5] or 1000.0 / float(m[3]))
        out[(d.line, d.col, kind)] = (d.severity, number)
    assert [(d.line, d.col) for d in diags] == sorted((d.line, d.col) for d in diags)   # source order
    return out


def test_a_two_percent_tempo_change_flips_a_finding_only_where_its_number_crosses_its_limit():
    limits = {"warning": (P.MOVE_WARN_MPS, P.RATE_WARN_HZ), "error": (P.MOVE_MAX_MPS, 1 / P.MIN_IOI_S)}
    for seed in range(30):
        rng = random.Random(2000 + seed)
        tempo = rng.choice([60, 72, 90, 108, 132, 160])
        text = _generated(random.Random(2000 + seed), tempo=tempo)
        slow = _findings(text, "t.pscore")
        fast = _findings(text.replace(f"tempo {tempo}\n", f"tempo {tempo * 1.02:.4f}\n"), "t.pscore")
        # how far the hands cross depends on where they are, not on the tempo
        crossed = {k: v[1] for k, v in slow.items() if k[2] == "crossing"}
        assert crossed == {k: v[1] for k, v in fast.items() if k[2] == "crossing"}, seed
        slow = {k: v for k, v in slow.items() if k[2] != "crossing"}
        fast = {k: v for k, v in fast.items() if k[2] != "crossing"}
        # every number grows with the tempo, so nothing found at the slower tempo goes away
        for key, (sev, v) in slow.items():
            assert key in fast and fast[key][1] >= v, (seed, key)
        for key, (sev, v) in fast.items():
            rank = ("warning", "error")
            if key not in slow or rank.index(slow[key][0]) < rank.index(sev):
                limit = limits[sev][0 if key[2] == "reach" else 1]
                assert v > limit, (seed, key, v)          # it appears because it crossed
                if key in slow:
                    assert slow[key][1] <= limit          # ... from below
    # near the thresholds on purpose: a carry swept across 3 m/s in 1 % steps of tempo
    seen = []
    for i in range(-6, 7):
        bpm = 84 * 1.01 ** i   # 3 m/s at about quarter = 84
        f = _findings(FOUR + f"tempo {bpm:.4f}\nR4@C R@F z2 |\n", "sweep.pscore")
        seen.append(f.get((6, 6, "reach")))
    numbers = [x[1] for x in seen if x]
    assert numbers == sorted(numbers)
    present = [x is not None for x in seen]
    assert present == sorted(present) and 0 < sum(present) < len(present)   # appears once, stays
    assert all(x[1] > P.MOVE_WARN_MPS for x in seen if x)


def test_a_fast_passage_under_an_accelerando_warns_once_at_its_first_fast_stroke():
    """One hand's sixteenths cross 15 a second during an accelerando: one warning, at the
    stroke where the rate first passes 15, the same at tempi 2 % apart (source order)."""
    def fast_warnings(start):
        text = f"tempo {start:.3f} meter 4/4\naccel to 260 over 2 bars\n" + ("R16 " * 16 + "|\n") * 2
        return {k: v for k, v in _findings(text, "acc.pscore").items() if k[2] == "rate"}

    a, b = fast_warnings(200), fast_warnings(204)
    assert len(a) == 1 and len(b) == 1
    (ka, (sa, va)), = a.items()
    (kb, (sb, vb)), = b.items()
    assert sa == sb == "warning" and kb[1] <= ka[1]     # starts no later at the faster tempo
