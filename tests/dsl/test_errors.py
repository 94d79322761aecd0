"""Bad input ends in positioned errors (FILE:LINE:COL, message, caret), never a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from percscore import dsl
from percscore.errors import PercscoreError

HEAD = "drum A 29in F2\n"

# (name, score text, line, col, words the message must contain)
BAD = [
    ("empty", "", 1, 1, "no strokes"),
    ("only-comment", "# nothing here\n", 1, 1, "no strokes"),
    ("mode-typo", "mode stacato\nR4 L R L |", 1, 6, "unknown playing mode 'stacato'; did you mean 'staccato'?"),
    ("location-typo", "location rimm\nR1 |", 1, 10, "did you mean 'rim'?"),
    ("dynamic-typo", "dynamic mff\nR1 |", 1, 9, "unknown dynamic 'mff'"),
    ("grip-typo", "grip frnch\nR1 |", 1, 6, "did you mean 'french'?"),
    ("underfull-bar", "R4 L R |", 1, 8, "bar 1 has 3 beats but the meter 4/4 needs 4"),
    ("half-beat-short", "R4 L R L |\nR4 L R L8 |", 2, 11, "bar 2 has 3½ beats but the meter 4/4 needs 4"),
    ("overfull-bar", "meter 3/4\nR4 L R L |", 2, 10, "bar 1 has 4 beats but the meter 3/4 needs 3"),
    ("unclosed-last-bar", "R4 L R L | R2", 1, 12, "the last bar (bar 2) has 2 beats"),
    ("empty-bar", "R1 | |", 1, 6, "bar 2 is empty"),
    ("unclosed-brace", "repeat 2 {\n  R4 L R L |\n", 1, 10, "this '{' is never closed"),
    ("stray-brace", "R4 L R L } |", 1, 10, "this '}' closes no block"),
    ("unknown-drum", HEAD + "R4@B L R L |", 2, 1, "unknown drum 'B'"),
    ("unknown-drum-directive", HEAD + "drum Aa R1 |", 2, 6, "unknown drum 'Aa'; did you mean 'A'?"),
    ("no-drums-declared", "R4@X L R L |", 1, 1, "the score declares no drums"),
    ("bad-size", "drum A 30in F2\nR1 |", 1, 8, "there is no 30in timpano"),
    ("out-of-range", "drum A 29in F3\nR1 |", 1, 13, "F3 is outside the 29in drum's range F2–C3"),
    ("not-a-pitch", "drum A 29in H2\nR1 |", 1, 13, "'H2' is not a pitch"),
    ("duplicate-drum", "drum A 29in F2\ndrum A 26in C3\nR1 |", 2, 1, "drum 'A' is declared twice"),
    ("five-drums", "drum A 29in F2 drum B 26in C3 drum C 23in D3 drum D 32in D2 drum E 29in G2\nR1 |", 1, 61, "5 drums declared"),
    ("tempo-zero", "tempo 0\nR1 |", 1, 7, "tempo 0 is outside 10–400"),
    ("tempo-10000", "tempo 10000\nR1 |", 1, 7, "tempo 10000 is outside"),
    ("tempo-not-a-number", "tempo abc\nR1 |", 1, 7, "expected a tempo"),
    ("negative-repeat", "repeat -3 { R1 | }", 1, 8, "repeat count -3 must be at least 1"),
    ("zero-repeat", "repeat 0 { R1 | }", 1, 8, "must be at least 1"),
    ("huge-repeat", "repeat 1000000000 { R1 | }", 1, 8, "repeat count 1000000000 is more than"),
    ("nested-explosion", "repeat 1000 { repeat 1000 { R16 } }", 1, 8, "expands to 1000000 strokes"),
    ("pattern-explosion", "pattern a { repeat 1000 { R16 } }\npattern b { repeat 1000 { a } }\nb", 3, 1, "expands to 1000000 strokes"),
    ("self-pattern", "pattern loop { R4 loop }\nloop", 1, 19, "pattern 'loop' uses itself"),
    ("bad-note-value", "R5 L R L |", 1, 1, "'5' is not a note value"),
    ("bad-location-letter", "R4x L R L |", 1, 1, "unknown location 'x'"),
    ("dot-without-value", "R. L R L |", 1, 1, "a dot must follow a note value"),
    ("not-a-stroke", "R4cc L R L |", 1, 1, "'R4cc' is not a stroke"),
    ("unknown-word", "R4 L R L | fff R1 |", 1, 12, "unknown name 'fff'; did you mean 'ff'?"),
    ("mode-as-word", "staccato R1 |", 1, 1, "'staccato' is a playing mode, not a stroke"),
    ("stroke-dynamic", "R4!fff L R L |", 1, 1, "unknown dynamic 'fff'"),
    ("meter-mid-bar", "R4 meter 3/4 L R |", 1, 10, "a meter change must come at the start of a bar"),
    ("bad-meter", "meter 4/5\nR1 |", 1, 7, "'4/5' is not a meter"),
    ("accel-slower", "tempo 100 accel to 80 over 2 bars\nR1 | R1 |", 1, 20, "does not speed up"),
    ("rit-faster", "tempo 100 rit to 120 over 2 bars\nR1 |", 1, 18, "does not slow down"),
    ("cresc-softer", "f cresc to p over 1 bar R1 |", 1, 12, "is not louder than f"),
    ("ramp-zero-span", "accel to 120 over 0 bars R1 |", 1, 19, "more than 0 bars"),
    ("roll-speed", "roll R1 at 400/s |", 1, 1, "roll speed 400/s is outside"),
    ("roll-speed-note", "roll R1 at 5 |", 1, 12, "'5' is not a roll speed"),
    ("bad-setup", "setup low-middle\nR1 |", 1, 7, "unknown setup 'low-middle'"),
    ("bad-height", "performer height 180\nR1 |", 1, 1, "performer height 180 m is outside"),
    ("bad-seat", "performer seat 55\nR1 |", 1, 1, "performer seat 55 m is outside"),
    ("seat-word", "performer seated\nR1 |", 1, 11, "expected"),
    ("negative-seed", "seed -1\nR1 |", 1, 6, "seed -1 must be between"),
    ("title-in-block", "repeat 2 { title \"x\" R1 | }", 1, 12, "belongs in the header"),
    ("pattern-in-block", "repeat 2 { pattern p { R1 } R1 | }", 1, 12, "patterns are defined at the top level"),
    ("pattern-named-dynamic", "pattern mf { R1 }\nR1 |", 1, 1, "'mf' cannot name a pattern"),
    ("sticking-not-hand", "sticking X\nR1 |", 1, 10, "sticking takes a hand"),
    ("missing-library", 'library "nope.json"\nR1 |', 1, 9, "gesture library not found"),
    ("bad-character", "R4 L R L | ?", 1, 12, "unexpected character '?'"),
    ("mode-number", "mode 4\nR1 |", 1, 6, "expected a playing mode"),
    ("missing-include", 'include "nope.pscore"\nR1 |', 1, 9, "no such file:"),
    ("deep-blocks", "repeat 1 { " * 60 + "R1 |" + " }" * 60, 1, 11 * 48 + 10, "blocks nested more than 48 deep"),
    ("deep-patterns", "".join(f"pattern p{i} {{ p{i + 1} }}\n" for i in range(200)) + "pattern p200 { R1 | }\np0",
     202, 1, "nested more than 96 deep"),
    ("unclosed-quote", 'title "abc\nR1 |', 1, 7, "this text has no closing quote"),
    ("detached-drum", "drum A 29in F2\nR4 @A L R L |", 2, 4, "'@drum' must follow a stroke directly"),
    ("include-in-block", 'repeat 2 { include "x.pscore" R1 | }', 1, 20, "include belongs at the top level"),
    ("tuplet-zero", "tuplet 0:2 { R8 } R1 |", 1, 8, "must have positive numbers"),
]


def _errors(path: Path) -> list:
    diags = dsl.check_file(path)
    return [d for d in diags if d.severity == "error"]


@pytest.mark.parametrize("name,text,line,col,words", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_a_positioned_error(name, text, line, col, words, write_score):
    path = write_score(text, f"{name}.pscore")
    errors = _errors(path)
    assert errors, "expected an error"
    hit = [d for d in errors if words in d.message]
    assert hit, f"no error says {words!r}: {[d.message for d in errors]}"
    d = hit[0]
    assert (d.line, d.col) == (line, col), d.format()
    text_out = d.format()
    assert d.file.endswith(path.name)
    assert text_out.startswith(f"{d.file}:{line}:{col}: error: ")
    # The caret sits under the column named (long lines are shown shortened).
    lines = text_out.split("\n")
    if len(d.source_line or "") <= 200:
        assert lines[2].index("^") - 4 == col - 1
    with pytest.raises(PercscoreError) as ei:
        dsl.compile_file(path)
    assert any(words in x.message for x in ei.value.diagnostics)


def test_several_errors_in_one_run(write_score):
    path = write_score("mode stacato\nR4 L R |\nlocation middle\nR1 |\ndrum Q\n")
    msgs = [d.message for d in _errors(path)]
    assert len(msgs) == 4, msgs
    assert [d.line for d in _errors(path)] == [1, 2, 3, 5]


def test_several_syntax_errors_without_a_cascade(write_score):
    path = write_score("tempo R1 L R L |\nmode 4\nR4 L R L |\nmeter x R1 |\n")
    errors = _errors(path)
    assert [(d.line, d.col) for d in errors] == [(1, 7), (2, 6), (4, 7)]


def test_include_cycle(write_score, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_score('include "b.pscore"\nR1 |', "a.pscore")
    write_score('include "a.pscore"\n', "b.pscore")
    errors = _errors(Path("a.pscore"))
    assert len(errors) == 1
    d = errors[0]
    assert d.file == "b.pscore" and (d.line, d.col) == (1, 9)
    assert "include cycle" in d.message and "a.pscore -> b.pscore -> a.pscore" in d.hint


def test_self_include(write_score):
    p = write_score('include "self.pscore"\nR1 |', "self.pscore")
    assert "include cycle" in _errors(p)[0].message


def test_error_in_included_file_names_that_file(write_score):
    write_score("pattern grp { R4 L R L }\nmode stacato\n", "parts/p.pscore")
    main = write_score('include "parts/p.pscore"\ngrp |', "main.pscore")
    d = _errors(main)[0]
    assert d.file.endswith("parts/p.pscore") and (d.line, d.col) == (2, 6)
    assert d.source_line == "mode stacato"


def test_missing_file():
    diags = dsl.check_file("no/such/score.pscore")
    assert len(diags) == 1 and "no such file" in diags[0].message
    with pytest.raises(PercscoreError):
        dsl.compile_file("no/such/score.pscore")


def test_folder_is_not_a_score(tmp_path):
    assert "is not a regular file (it is a folder)" in dsl.check_file(tmp_path)[0].message


def test_binary_garbage_is_rejected_with_its_position(tmp_path):
    p = tmp_path / "garbage.pscore"
    p.write_bytes(b"R4 L R L |\nR4 \xff\xfe\x00 L |")
    d = dsl.check_file(p)[0]
    assert "not a text file" in d.message and (d.line, d.col) == (2, 4)


def test_nul_bytes_are_rejected(tmp_path):
    p = tmp_path / "nul.pscore"
    p.write_bytes(b"R4\x00")
    assert "not a text file" in dsl.check_file(p)[0].message


def test_huge_file_rejected_by_its_size(tmp_path):
    p = tmp_path / "huge.pscore"
    with open(p, "wb") as f:  # a sparse 50 MB file: nothing is written, size is set
        f.truncate(50 * 1024 * 1024)
    d = dsl.check_file(p)[0]
    assert "larger than 1 MB" in d.message and "under 1 MB" in d.message


def test_long_single_line_is_positioned_and_short(write_score):
    p = write_score("R4 L R L | " * 500 + "R4x |")
    d = [x for x in dsl.check_file(p) if x.severity == "error"][0]
    assert d.line == 1 and d.col == 11 * 500 + 1
    assert max(len(line) for line in d.format().split("\n")) < 260


def test_check_text_never_raises_and_lists_warnings():
    diags = dsl.check_text("tempo 120 meter 1/4\nR32 R R R R R R R |", "fast.pscore")  # 16 a second
    assert diags and all(d.severity == "warning" for d in diags)
    assert "right hand strikes" in diags[0].message
    # faster than a hand can repeat (37.5 ms apart): an error, as compile and the planner say
    diags = dsl.check_text("tempo 200 meter 1/4\nR32 R R R R R R R |", "fast.pscore")
    assert [d.severity for d in diags] == ["error"] and "strikes again 38 ms" in diags[0].message


def test_a_library_that_is_not_an_archive_is_refused_where_it_is_named(tmp_path):
    """``check`` refuses what planning would: a gesture library is an .npz archive, and a
    text file named as one is an error at the library statement, not later in the planner."""
    (tmp_path / "notes.lib").write_text("R4 L R L |\n")
    score = tmp_path / "s.pscore"
    score.write_text('library "notes.lib"\nR4 L R L |\n')
    (d,) = dsl.check_file(score)
    assert (d.line, d.col) == (1, 9)
    assert d.message == "'notes.lib' is not a gesture library (not an .npz archive)"
    assert "percscore library import" in d.hint
