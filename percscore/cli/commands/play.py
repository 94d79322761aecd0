"""``percscore play``: perform a score live, sending OSC events at the instants of the impacts."""

from __future__ import annotations

import argparse
import signal
import socket
import threading
import sys
from pathlib import Path

from percscore.cli.inputs import add_input_options, load_performance
from percscore.errors import Diagnostic, PercscoreError
from percscore.io import check_regular_file

NAME = "play"
ORDER = 35
HELP = "play a score live: OSC messages at each impact (and the sound, when a device exists)"
DESCRIPTION = """\
Compile and simulate the score (or load a saved performance, .npz from 'percscore simulate
--perf' / 'render --perf'), then play it paced to the wall clock. Each simulated impact is
sent the moment it happens as an OSC message

  /percscore/impact  drum(s) hand(s) stroke(i) score_time(f) velocity(f) r_over_R(f) angle(f) peak_force(f)

to HOST:PORT (UDP), so Pure Data, SuperCollider or Max can play the percussionist live
(thesis §5.3.1; docs/live.md has receiving patches). --tip-rate adds /percscore/tip
(hand time x y z) at that rate; /percscore/start and /percscore/stop frame each pass,
and /percscore/drum (id size_in pitch frequency) announces each drum at its start.
A damped drum (damp, dead strokes) sends /percscore/damp (drum hand kind time decay) when
its ring starts to stop; the damping hand's touch on the head is no impact.

The synthesized sound plays on the default output device when the optional 'sounddevice'
package and a device are available; otherwise percscore says so and sends events only.
At the end the latency (sent − scheduled) and jitter of the impact messages are reported."""
EPILOG = """\
examples:
  percscore play examples/validation-legato.pscore --osc 127.0.0.1:9000
  percscore play examples/two-drums.pscore --osc 127.0.0.1:57120 --no-audio --loop
  percscore play perf.npz --osc 192.168.1.20:9000 --tip-rate 30 --loop 3 --report latency.json
"""


def _osc_target(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not host:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT such as 127.0.0.1:9000, got {text!r}")
    try:
        p = int(port)
    except ValueError:
        raise argparse.ArgumentTypeError(f"port must be a number, got {port!r}") from None
    if not 1 <= p <= 65535:
        raise argparse.ArgumentTypeError(f"port must be between 1 and 65535, got {p}")
    return host.strip("[]"), p  # [::1]:9000 -> ::1


def _tip_rate(text: str) -> float:
    from percscore.live.constants import MAX_TIP_RATE_HZ

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a rate in Hz, got {text!r}") from None
    if not 0 <= v <= MAX_TIP_RATE_HZ:
        raise argparse.ArgumentTypeError(f"tip rate must be between 0 (off) and {MAX_TIP_RATE_HZ:g} Hz")
    return v


def _passes(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of passes, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError("the number of passes must be at least 1 (omit it to loop until Ctrl-C)")
    return v


def add_arguments(p: argparse.ArgumentParser) -> None:
    from percscore.live.constants import DEFAULT_TIP_RATE_HZ

    p.add_argument("file", metavar="FILE", help="a .pscore score, or a saved performance (.npz)")
    p.add_argument("--osc", type=_osc_target, metavar="HOST:PORT",
                   help="send OSC messages to HOST:PORT over UDP (default: send nothing, only print)")
    p.add_argument("--audio", action=argparse.BooleanOptionalAction, default=None,
                   help="play the sound on the default output device (default: when one is available)")
    p.add_argument("--loop", nargs="?", type=_passes, const=0, default=1, metavar="N",
                   help="play N passes, or until Ctrl-C when N is omitted")
    p.add_argument("--tip-rate", type=_tip_rate, nargs="?", const=DEFAULT_TIP_RATE_HZ, default=0.0, metavar="HZ",
                   help=f"also send /percscore/tip at HZ (default off; {DEFAULT_TIP_RATE_HZ:g} Hz when HZ is omitted)")
    p.add_argument("--control", choices=("hybrid", "id"), default="hybrid", help="controller for the simulation")
    p.add_argument("--room", choices=("dry", "studio", "hall"), default="dry", help="room acoustics of the sound")
    p.add_argument("--no-realtime", dest="realtime", action="store_false",
                   help="do not ask the OS for real-time scheduling of the sending thread")
    p.add_argument("--report", metavar="JSON", help="write the latency/jitter report to JSON")
    p.add_argument("--quiet", "-q", action="store_true", help="print neither progress nor the impacts")
    add_input_options(p)


def _load(path: str, control: str, quiet: bool):
    from percscore import pipeline
    from percscore.progress import stage_bars
    if not Path(path).exists():
        raise PercscoreError(Diagnostic(path, 0, 0, "no such file"))
    check_regular_file(path)  # a folder, device or FIFO: refused from its stat, never opened
    if path.lower().endswith(".npz"):
        return load_performance(path)
    timeline = pipeline.compile_file(path)
    _, trajectory = pipeline.plan(timeline)
    with stage_bars(not quiet) as bar:
        return pipeline.simulate(timeline, trajectory, control=control, progress=bar("physics"))


def run(args: argparse.Namespace) -> int:
    from percscore import pipeline
    from percscore.io import atomic_write_text, canonical_json
    from percscore.live import play
    from percscore.live.audio import probe

    if args.osc:
        try:
            socket.getaddrinfo(args.osc[0], args.osc[1], type=socket.SOCK_DGRAM)
        except socket.gaierror as e:
            raise PercscoreError(Diagnostic("--osc", 0, 0, f"cannot resolve host {args.osc[0]!r} ({e.strerror})"))
    performance = _load(args.file, args.control, args.quiet)

    audio = None
    if args.audio is False:
        audio_note = "audio: off (--no-audio)"
    else:
        ok, audio_note = probe()
        if ok:
            from percscore.progress import stage_bars

            with stage_bars(not args.quiet) as bar:
                audio = pipeline.synthesize(performance, room=args.room, progress=bar("sound"))
    if audio is None and (args.audio or not args.quiet):
        print(audio_note, file=sys.stderr)
    if args.osc is None and not args.quiet:
        print("no --osc given: printing the impacts, sending nothing", file=sys.stderr)

    def show(ev, at) -> None:
        if ev.kind == "impact":
            drum, hand, stroke, score_t, vel, r, theta, force = ev.args
            print(f"{ev.offset_s:8.3f} s  stroke {stroke:4d}  {hand}  {drum:<4}  {vel:5.2f} m/s  "
                  f"r/R {r:4.2f}  {force:6.1f} N", flush=True)
        elif ev.kind == "damp":
            drum, hand, kind, _, decay = ev.args
            print(f"{ev.offset_s:8.3f} s  {kind:<11} {hand or '-'}  {drum:<4}  ring down in {decay:.2f} s", flush=True)

    passes = args.loop
    if not args.quiet:
        target = f"{args.osc[0]}:{args.osc[1]}" if args.osc else "nowhere"
        forever = " (Ctrl-C stops)" if passes == 0 else ""
        print(f"playing {performance.timeline.title or args.file!r}: {sum(not i.muffle for i in performance.impacts)} impacts "
              f"to {target}{forever}", file=sys.stderr)
    # Ctrl-C ends playback cleanly (the report is still printed); a second Ctrl-C interrupts.
    stop = threading.Event()

    def on_sigint(signum, frame) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        report = play(performance, osc=args.osc, audio=audio, passes=passes, tip_rate_hz=args.tip_rate,
                      realtime=args.realtime, stop=stop, on_event=None if args.quiet else show)
    finally:
        signal.signal(signal.SIGINT, previous)
    summary = report.summary()
    if audio is not None and report.audio_status.startswith("no audio"):
        print(report.audio_status, file=sys.stderr)  # the device was there, but would not open
    if audio is None:
        summary["audio"] = audio_note
    if args.report:
        atomic_write_text(args.report, canonical_json(summary))
    if not args.quiet:
        lat = report.latency
        print(f"sent {report.impacts_sent} impacts in {report.passes} pass(es); latency median "
              f"{lat.median_ms:.2f} ms, p99 {lat.p99_ms:.2f} ms, max {lat.max_ms:.2f} ms; jitter (sd) "
              f"{lat.jitter_ms:.2f} ms; {lat.late} late (> 1 ms); scheduling: {report.scheduling}", file=sys.stderr)
    if report.send_errors:
        print(f"warning: {report.send_errors} messages could not be sent", file=sys.stderr)
    return 0
