"""``percscore render``: score -> gestures -> physics -> sound (-> video), one or many files."""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from percscore.cli.argtypes import int_in, loudness, video_size
from percscore.cli.inputs import add_input_options
from percscore.errors import Diagnostic, PercscoreError
from percscore.interrupt import terminable_task, worker_signals
from percscore.io import check_regular_file

NAME = "render"
ORDER = 30
HELP = "render a score to audio (.wav/.flac) or video with sound (.mp4/.gif)"
DESCRIPTION = """\
Run the whole pipeline: compile the score, plan the gestures, simulate the percussionist
(MuJoCo), synthesize the drums, and — for .mp4/.gif — draw the performance with its sound.

With one score, OUT is a file whose extension picks the format. With several scores (or
when OUT is a folder ending in '/'), each score is rendered to OUT/<name>.<format> in
parallel processes (--jobs); a failing score is reported at the end and the others still
render (exit status 1 if any failed). Files are written atomically: an interrupted render
never leaves a half-written file."""
EPILOG = """\
examples:
  percscore render examples/validation-legato.pscore -o legato.wav
  percscore render examples/location-study.pscore -o study.mp4 --audio study.wav --camera top
  percscore render examples/two-drums.pscore -o x.flac --room hall --impacts x.json --perf x.npz
  percscore render examples/accel-decel-legato.pscore -o x.wav --midi humanised.mid
  percscore render examples/*.pscore -o out/ --format wav --jobs 2
"""

AUDIO_EXT = {".wav", ".flac"}
VIDEO_EXT = {".mp4", ".gif"}
FORMATS = ("wav", "flac", "mp4", "gif")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scores", nargs="+", metavar="FILE", help=".pscore file(s) to render")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="output file (.wav .flac .mp4 .gif), or a folder for several scores")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="format of each file when OUT is a folder (default: mp4)")
    p.add_argument("--audio", metavar="PATH", help="also keep the audio as PATH (.wav/.flac) when rendering video")
    p.add_argument("--control", choices=("hybrid", "id"), default="hybrid",
                   help="controller: hybrid IK+PD (default) or joint-space PD tracking (ID only)")
    p.add_argument("--rate", type=int_in(8000, 384000, "the sample rate"), default=48000, help="audio sample rate in Hz (default 48000)")
    p.add_argument("--room", choices=("dry", "studio", "hall"), default="dry", help="room acoustics (default dry)")
    p.add_argument("--listener", choices=("audience", "player"), default="audience",
                   help="stereo image seen from the hall (default) or from the player's place")
    p.add_argument("--loudness", type=loudness, default=-23.0, metavar="LUFS",
                   help="loudness of the file: one gain to this integrated loudness (EBU R128, LUFS; "
                        "default -23), lowered if the true peak would pass -1 dBTP; 'off': raw levels")
    p.add_argument("--impacts", metavar="JSON", help="also write the simulated impacts (percscore.impacts/1)")
    p.add_argument("--perf", metavar="NPZ", help="also write the performance (for 'percscore synth' / 'video')")
    p.add_argument("--midi", metavar="MID", help="also write a MIDI file at the simulated impact times")
    p.add_argument("--size", type=video_size, default=(1280, 720), metavar="WxH", help="video size (default 1280x720)")
    p.add_argument("--fps", type=int_in(1, 240, "the frame rate"), default=30, help="video frame rate (default 30)")
    p.add_argument("--camera", choices=("front", "side", "top", "orbit"), default="front",
                   help="camera preset (default front)")
    p.add_argument("--jobs", "-j", type=int_in(1, None, "the number of jobs"), default=1, help="parallel processes for several scores")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bars")
    add_input_options(p)


@dataclass(frozen=True)
class Job:
    score: str
    output: str
    audio: str | None
    impacts: str | None
    perf: str | None
    midi: str | None
    control: str
    rate: int
    room: str
    size: tuple[int, int]
    fps: int
    camera: str
    listener: str = "audience"
    loudness: float | None = -23.0


def listening_audio(audio, target, label: str):
    """``audio`` normalised to ``target`` LUFS (None: as it is); a note on stderr when the
    true peak, not the target, set the gain."""
    if target is None:
        return audio
    from percscore.sound import listen

    out, info = listen.normalize(audio, target)
    if info.peak_limited:
        print(f"{label}: note: loudness {info.lufs:.1f} LUFS, not {target:g}: one gain for the whole file, "
              f"lowered so the true peak stays at {listen.TRUE_PEAK_DBTP:g} dBTP (no limiter)", file=sys.stderr)
    return out


def render_one(job: Job, bar) -> None:
    """Render one score as ``job`` says.  ``bar(label) -> ProgressFn``."""
    from percscore import pipeline
    from percscore.io import atomic_write_text, canonical_json

    out = Path(job.output)
    ext = out.suffix.lower()
    if ext not in AUDIO_EXT | VIDEO_EXT:
        raise PercscoreError(Diagnostic(job.output, 0, 0, f"unknown output format {ext or '(none)'!r}; use .wav, .flac, .mp4 or .gif"))
    if job.audio and Path(job.audio).suffix.lower() not in AUDIO_EXT:
        raise PercscoreError(Diagnostic(job.audio, 0, 0, "--audio must end in .wav or .flac"))
    result = pipeline.perform(job.score, control=job.control, sample_rate=job.rate, room=job.room, bar=bar,
                              listener=job.listener)
    from percscore import sound
    from percscore.sound import listen

    # only the listening copy of the audio is kept: each copy of a 10-minute stereo file
    # is 230 MB, and the raw one held through the video stage put a real 600 s render's
    # peak above 1 GiB
    timeline, performance, audio = result.timeline, result.performance, result.audio
    del result
    audio = listening_audio(audio, job.loudness, job.score)
    lead = listen.pre_roll_s(performance, job.rate)
    audio = listen.with_pre_roll(audio, lead)

    if ext in AUDIO_EXT:
        sound.write_audio(out, audio, pre_roll_s=lead)
    else:
        from percscore import video

        w, h = job.size
        video.render_video(performance, out, audio=audio, width=w, height=h, fps=job.fps,
                           camera=job.camera, progress=bar("video"), lead_s=lead)
    if job.audio:
        sound.write_audio(job.audio, audio, pre_roll_s=lead)
    if job.impacts:
        atomic_write_text(job.impacts, canonical_json(performance.impacts_json()))
    if job.perf:
        performance.save(job.perf)
    if job.midi:
        from percscore import sheets

        sheets.write_midi(timeline, job.midi, impacts=performance.impacts)


def _batch_worker(job: Job) -> str | None:
    """Run in a worker process; return the formatted error, or None on success."""
    try:
        with terminable_task():  # SIGTERM while rendering: the part files go, then the worker
            render_one(job, lambda label: None)
        return None
    except PercscoreError as e:
        return e.format()
    except Exception as e:  # noqa: BLE001 - reported per score, the batch goes on
        return f"{job.score}: internal error: {type(e).__name__}: {e}"


def _end_workers(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the workers with SIGTERM, on which a rendering
    one removes its part files and exits (percscore.interrupt.terminable_task)."""
    pool.shutdown(wait=False, cancel_futures=True)
    workers = multiprocessing.active_children()
    for p in workers:
        p.terminate()
    for p in workers:
        p.join(timeout=10.0)


def run(args: argparse.Namespace) -> int:
    from percscore.progress import stage_bars

    common = dict(control=args.control, rate=args.rate, room=args.room, size=args.size, fps=args.fps,
                  camera=args.camera, listener=args.listener, loudness=args.loudness)
    out = args.output
    batch = len(args.scores) > 1 or out.endswith(("/", os.sep)) or Path(out).is_dir()
    for s in args.scores:
        if not Path(s).exists():
            raise PercscoreError(Diagnostic(s, 0, 0, "no such score file"))
        check_regular_file(s)  # a folder, device or FIFO: refused from its stat, never opened
    if not batch:
        job = Job(score=args.scores[0], output=out, audio=args.audio, impacts=args.impacts, perf=args.perf,
                  midi=args.midi, **common)
        with stage_bars(not args.quiet) as bar:
            render_one(job, bar)
        if not args.quiet:
            print(f"wrote {out}", file=sys.stderr)
        return 0

    if args.audio or args.impacts or args.perf or args.midi:
        print("percscore render: error: --audio, --impacts, --perf and --midi name one file; "
              "they cannot be used with several scores", file=sys.stderr)
        return 2
    fmt = args.format or "mp4"
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    stems = [Path(s).stem for s in args.scores]
    if len(set(stems)) != len(stems):
        print("percscore render: error: several scores share a file name; render them into different folders",
              file=sys.stderr)
        return 2
    jobs = [Job(score=s, output=str(folder / f"{Path(s).stem}.{fmt}"), audio=None, impacts=None, perf=None,
                midi=None, **common) for s in args.scores]
    failures: dict[str, str] = {}
    with stage_bars(not args.quiet) as bar:
        overall = bar(f"{len(jobs)} scores")
        done = 0
        pool = ProcessPoolExecutor(max_workers=min(args.jobs, len(jobs)), initializer=worker_signals)
        try:
            futures = {pool.submit(_batch_worker, j): j for j in jobs}
            for fut in as_completed(futures):
                err = fut.result()
                if err:
                    failures[futures[fut].score] = err
                done += 1
                overall(done / len(jobs))
        except BaseException:
            _end_workers(pool)  # Ctrl-C, SIGTERM, SIGHUP: stop now, not after the renders
            raise
        pool.shutdown()
    for score in args.scores:  # report in the order given, not completion order
        if score in failures:
            print(failures[score], file=sys.stderr)
    ok = len(jobs) - len(failures)
    print(f"rendered {ok} of {len(jobs)} scores into {folder}/" + (f"; {len(failures)} failed" if failures else ""),
          file=sys.stderr)
    return 1 if failures else 0
