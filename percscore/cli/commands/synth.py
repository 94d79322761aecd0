"""``percscore synth``: re-synthesize the sound of a saved performance (no re-simulation)."""

from __future__ import annotations

import argparse

from percscore.cli.argtypes import int_in, loudness
from percscore.cli.inputs import load_performance

NAME = "synth"
ORDER = 35
HELP = "re-synthesize audio from a saved performance (.npz) without re-simulating"
DESCRIPTION = """\
Read a performance saved by 'percscore render --perf' or 'percscore simulate --perf' and
synthesize its drums again (modal timpani synthesis driven by the saved contact forces),
so sound settings — room, sample rate — can be tried without running the simulation.
The output format follows OUT's extension: .wav or .flac, 24-bit PCM. The file is written
atomically; the same performance and settings give the same bytes."""
EPILOG = """\
examples:
  percscore synth perf.npz -o take.wav
  percscore synth perf.npz -o take.flac --room hall
  percscore synth perf.npz -o take-96k.wav --rate 96000 --room studio
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("performance", metavar="PERF", help="saved performance (.npz, from --perf)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output audio file (.wav or .flac)")
    p.add_argument("--room", choices=("dry", "studio", "hall"), default="dry", help="room acoustics (default dry)")
    p.add_argument("--listener", choices=("audience", "player"), default="audience",
                   help="stereo image seen from the hall (default) or from the player's place")
    p.add_argument("--loudness", type=loudness, default=-23.0, metavar="LUFS",
                   help="loudness of the file: one gain to this integrated loudness (EBU R128, LUFS; "
                        "default -23), lowered if the true peak would pass -1 dBTP; 'off': raw levels")
    p.add_argument("--rate", type=int_in(8000, 384000, "the sample rate"), default=48000, help="sample rate in Hz (default 48000)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from percscore.progress import stage_bars
    from percscore.pipeline import synthesize
    from percscore.sound import write_audio
    from percscore.sound.writer import audio_format

    audio_format(args.output)  # refuse a bad extension before doing any work
    perf = load_performance(args.performance)
    with stage_bars(not args.quiet) as bar:
        audio = synthesize(perf, sample_rate=args.rate, room=args.room, progress=bar("sound"), listener=args.listener)
    from percscore.cli.commands.render import listening_audio
    from percscore.sound import listen

    audio = listening_audio(audio, args.loudness, args.performance)
    lead = listen.pre_roll_s(perf, args.rate)
    write_audio(args.output, listen.with_pre_roll(audio, lead), pre_roll_s=lead)
    return 0
