"""``percscore video``: draw a saved performance (.npz) as MP4 with its sound, a GIF or a still."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from percscore.cli.argtypes import float_in, int_in, video_size
from percscore.cli.inputs import load_performance
from percscore.errors import Diagnostic, PercscoreError

NAME = "video"
ORDER = 36
HELP = "draw a saved performance (.npz) as an MP4 with sound, a GIF, or a still PNG"
DESCRIPTION = """\
Redraw a performance saved by 'percscore render --perf' (no re-simulation): the
percussionist and mallets as shaded solids, the drums, mallet-tip trails of the last
second, impact markers coloured by location class (or playing mode) with a legend, and an
overlay with the title, bar:beat, tempo and dynamic.

The default output is an MP4 (H.264 video, AAC audio from --audio) that plays in any
player. --gif writes an animated GIF instead (no sound); --still T writes the frame at
T seconds as a PNG. Files are written atomically; the same input gives the same bytes."""
EPILOG = """\
examples:
  percscore video perf.npz --audio take.wav -o take.mp4
  percscore video perf.npz --audio take.wav -o take.mp4 --camera top --size 1920x1080 --fps 60
  percscore video perf.npz -o frame.png --still 3.2 --camera side
  percscore video perf.npz -o loop.gif --gif --size 480x270 --fps 15
  percscore video perf.npz -o modes.mp4 --color-by mode
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("performance", metavar="PERF", help="saved performance (.npz, from 'render --perf')")
    p.add_argument("-o", "--output", metavar="OUT",
                   help="output file (.mp4, .gif with --gif, .png with --still); default PERF's name")
    p.add_argument("--audio", metavar="WAV", help="sound track (.wav/.flac) that 'render' or 'synth' made from this "
                   "performance; the picture waits out the pre-roll written in its comment (see docs/sound.md)")
    p.add_argument("--camera", choices=("front", "side", "top", "orbit"), default="front",
                   help="camera preset (default front)")
    p.add_argument("--size", type=video_size, default=(1280, 720), metavar="WxH", help="frame size (default 1280x720)")
    p.add_argument("--fps", type=int_in(1, 240, "the frame rate"), default=30, help="frame rate (default 30)")
    p.add_argument("--still", type=float_in(0.0, None, "the time", example=" in seconds such as 3.2"), metavar="T", help="write only the frame at T seconds, as PNG")
    p.add_argument("--gif", action="store_true", help="write an animated GIF (no sound) instead of MP4")
    p.add_argument("--color-by", choices=("location", "mode"), default="location",
                   help="colour impact markers by location class (default) or playing mode")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")


def _load_audio(path: str):
    import numpy as np
    import soundfile as sf

    from percscore.types import Audio

    if not Path(path).is_file():
        raise PercscoreError(Diagnostic(path, 0, 0, "no such audio file"))
    try:
        data, rate = sf.read(path, dtype="float64", always_2d=True)
    except (RuntimeError, sf.LibsndfileError) as e:
        raise PercscoreError(Diagnostic(path, 0, 0, f"cannot read audio ({e})")) from None
    if data.shape[1] == 1:
        data = np.repeat(data, 2, axis=1)
    elif data.shape[1] != 2:
        raise PercscoreError(Diagnostic(path, 0, 0, f"expected mono or stereo audio, got {data.shape[1]} channels"))
    if rate not in (8000, 11025, 16000, 22050, 24000, 32000, 44100, 48000, 64000, 88200, 96000):
        raise PercscoreError(Diagnostic(path, 0, 0, f"sample rate {rate} Hz cannot be stored as AAC; "
                                                    "use 44100 or 48000 Hz"))
    return Audio(samples=data, sample_rate=int(rate))


def _output(args: argparse.Namespace) -> Path:
    want = ".png" if args.still is not None else ".gif" if args.gif else ".mp4"
    if args.output is None:
        return Path(Path(args.performance).stem + want)
    out = Path(args.output)
    if out.suffix.lower() != want:
        raise PercscoreError(Diagnostic(args.output, 0, 0, f"output must end in {want} "
                                        + ("with --still" if want == ".png" else "with --gif" if want == ".gif"
                                           else "(use --gif for .gif, --still for .png)")))
    return out


def run(args: argparse.Namespace) -> int:
    from percscore.progress import stage_bars

    out = _output(args)
    perf = load_performance(args.performance)
    w, h = args.size
    from percscore import video

    if args.still is not None:
        end = float(perf.t[-1]) if len(perf.t) else 0.0
        if args.still > end + 1e-9:
            raise PercscoreError(Diagnostic(args.performance, 0, 0,
                                            f"--still {args.still:g} s is past the performance's end ({end:.2f} s)"))
        video.render_still(perf, args.still, out, width=w, height=h, camera=args.camera, color_by=args.color_by)
    else:
        audio = _load_audio(args.audio) if args.audio else None
        if audio is not None and args.gif:
            print("percscore video: note: a GIF has no sound; --audio only sets its length", file=sys.stderr)
        lead = 0.0
        if audio is not None:
            from percscore.sound.writer import read_pre_roll_s

            lead = read_pre_roll_s(args.audio)
        with stage_bars(not args.quiet) as bar:
            video.render_video(perf, out, audio=audio, width=w, height=h, fps=args.fps, camera=args.camera,
                               progress=bar("video"), color_by=args.color_by, lead_s=lead)
    if not args.quiet:
        print(f"wrote {out}", file=sys.stderr)
    return 0
