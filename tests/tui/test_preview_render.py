"""Renders from the preview: a real (tiny) simulation and synthesis in the background, the
progress bar moving, a finished file on disk, the evaluation summary, and cancellation."""

from __future__ import annotations

import asyncio
from pathlib import Path

import soundfile
from .tui_helpers import RENDER_SCORE, render_finished, settle, wait_until
from textual.widgets import ProgressBar, Static

from percscore.tui.app import PreviewApp
from percscore.tui.dialogs import SummaryScreen
from percscore.tui.summary import summarize


def _record_progress(app) -> list[float]:
    """Every value the progress bar is set to from now on (watched, not polled: a busy
    render thread can delay the test's own steps by a second)."""
    seen: list[float] = []
    bar = app.query_one(ProgressBar)
    bar.watch(bar, "progress", lambda value: seen.append(float(value)), init=False)
    return seen


async def _wait_render(pilot, timeout: float = 90.0) -> None:
    """Until the render has ended and its result is on screen."""
    app = pilot.app

    if not await wait_until(pilot, lambda: render_finished(app), timeout, step=0.02):
        raise AssertionError("render did not finish")


def test_render_audio_shows_progress_then_a_file_and_the_summary(tmp_path: Path) -> None:
    score = tmp_path / "tiny.pscore"
    score.write_text(RENDER_SCORE, encoding="utf-8")
    wav = tmp_path / "tiny.wav"

    async def go() -> None:
        app = PreviewApp(score, check_debounce_s=0.05)
        async with app.run_test(size=(80, 24)) as pilot:
            await settle(pilot)
            assert app.errors == []
            await pilot.press("f3")  # no simulation yet: says so, opens nothing
            assert not isinstance(app.screen, SummaryScreen)
            seen = _record_progress(app)
            await pilot.press("f5")
            await _wait_render(pilot)
            assert app.render_error is None
            assert any(0.0 < v < 1.0 for v in seen), seen  # the bar moved while it ran
            assert seen == sorted(seen)  # and never went backwards
            info = soundfile.info(str(wav))
            assert info.frames > 0 and info.channels == 2
            assert info.duration >= app.timeline.duration_s
            assert not [p.name for p in tmp_path.iterdir() if ".part" in p.name]
            # the evaluation summary of that simulation
            await pilot.press("f3")
            await pilot.pause()
            assert isinstance(app.screen, SummaryScreen)
            text = str(app.screen.query_one("#summary-text", Static).render())
            s = summarize(app.performance)
            assert s.strokes == 3
            assert "scored strokes      3" in text
            assert f"impacts simulated   {s.impacts}  (matched {s.matched}, stray {s.stray})" in text
            await pilot.press("escape")
            await pilot.pause()
            assert not isinstance(app.screen, SummaryScreen)

    asyncio.run(go())


def test_cancelling_a_render_leaves_no_file(tmp_path: Path) -> None:
    # Long enough (640 strokes, 128 s of music) that the render is still running when Esc
    # arrives: a busy render thread can delay Pilot's key presses by seconds when the
    # suite's other worker loads the machine too, and 160 strokes (32 s of music, a few
    # seconds of physics) were seen to finish first under such load.  Cancelling stops
    # it within one progress report, so the test does not pay for the whole score.
    score = tmp_path / "tiny.pscore"
    score.write_text(RENDER_SCORE.replace("R8 L8 R4 |", "R8 L R L |" * 160), encoding="utf-8")

    async def go() -> None:
        app = PreviewApp(score, check_debounce_s=0.05)
        async with app.run_test(size=(80, 24)) as pilot:
            await settle(pilot)
            await pilot.press("f5")
            # cancel once the simulation has started
            await wait_until(pilot, lambda: app.query_one(ProgressBar).progress > 0.0, 60, step=0.01)
            await pilot.press("escape")
            await _wait_render(pilot)
            assert app.render_error == "cancelled"
            assert app.performance is None
        assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny.pscore"]

    asyncio.run(go())


def test_a_score_with_errors_is_not_rendered_and_the_error_is_named(tmp_path: Path) -> None:
    score = tmp_path / "bad.pscore"
    score.write_text('meter 2/4\nR4 Lq |\n', encoding="utf-8")

    async def go() -> None:
        app = PreviewApp(score, check_debounce_s=0.05)
        async with app.run_test(size=(80, 24)) as pilot:
            await settle(pilot)
            d = app.errors[0]
            await pilot.press("f5")
            await _wait_render(pilot)
            assert app.render_error is not None
            assert app.render_error.startswith(f"the score has errors at {d.line}:{d.col}")
        assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.pscore"]

    asyncio.run(go())
