"""``percscore bench``: measure every stage on fixed scenarios, as ratios, with peak memory."""

from __future__ import annotations

import argparse
import sys

NAME = "bench"
ORDER = 90
HELP = "benchmark every stage on fixed scenarios (speed as ratios, peak memory)"
DESCRIPTION = """\
Run fixed scenarios through each stage and report figures that mean something on a noisy
machine: `percscore check` of a 2 000-stroke score (wall s), the preview's latency from an
edit of that score to its problems on screen (target <= 150 ms, and the CPU time of its
check), compile throughput (strokes/s, 10 000-stroke score), physics (simulated s per wall s
for a 60 s two-arm exercise, and ours ÷ bare mj_step on the same model), sound (audio s
per wall s on four drums, and ÷ the bare filter bank), video (fps at 1280x720 with
encoding, and ÷ a bare clear + readback + encode loop), end to end (60 s exercise to MP4
with sound, real-time factor), live OSC timing (8 s of the exercise sent over loopback
in real time: jitter of sent − scheduled, ms), the process's peak memory, and the peak
memory of a 10-minute piece: rendered whole in a fresh process (target < 1 GiB), and
estimated from 30 s and 90 s renders, as before.

The full run takes about five minutes on two cores (three of them the 10-minute render);
--quick shrinks every scenario (seconds)."""
EPILOG = """\
examples:
  percscore bench
  percscore bench --json > bench.json
  percscore bench --quick --json
"""

# (key, label, format, per-CPU-second key, its format) of the summary table, in pipeline order.
_ROWS = (
    ("check_best_s", "check", "{:.3f} s", None, None),
    ("preview_edit_to_diagnostics_s", "preview: edit to problems", "{:.3f} s", None, None),
    ("preview_check_cpu_s", "preview: its check, CPU", "{:.3f} s", None, None),
    ("preview_edit_to_timeline_s", "preview: edit to timeline", "{:.3f} s", None, None),
    ("compile_strokes_per_s", "compile", "{:,.0f} strokes/s", "compile_cpu_strokes_per_s", "{:,.0f}"),
    ("physics_realtime_factor", "physics", "{:.2f}x real time", "physics_cpu_realtime_factor", "{:.2f}x"),
    ("physics_idle_estimate_realtime_factor", "physics, idle-machine estimate", "{:.2f}x real time", None, None),
    ("physics_one_pass_realtime_factor", "physics, one pass", "{:.2f}x real time", None, None),
    ("physics_vs_bare_ratio", "physics / bare mj_step", "{:.3f}", None, None),
    ("physics_vs_bare_schedule_ratio", "physics / bare, our steps", "{:.3f}", None, None),
    ("sound_realtime_factor", "sound", "{:.1f}x real time", "sound_cpu_realtime_factor", "{:.1f}x"),
    ("sound_vs_bare_ratio", "sound / bare filter bank", "{:.3f}", None, None),
    ("video_fps", "video", "{:.1f} fps", "video_cpu_fps", "{:.1f}"),
    ("video_vs_bare_ratio", "video / bare loop", "{:.3f}", None, None),
    ("end_to_end_realtime_factor", "end to end", "{:.2f}x real time", "end_to_end_cpu_realtime_factor", "{:.2f}x"),
    ("live_jitter_ms", "live OSC jitter (sd)", "{:.2f} ms", None, None),
    ("peak_memory_mb", "peak memory", "{:.0f} MiB", None, None),
    ("memory_10min_estimate_mb", "10-min piece (estimate)", "{:.0f} MiB", None, None),
    ("memory_piece_mb", "10-min piece (rendered)", "{:.0f} MiB", None, None),
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the full result as JSON on stdout")
    p.add_argument("--quick", action="store_true", help="tiny scenarios (seconds instead of minutes)")
    p.add_argument("-o", "--output", metavar="JSON", help="also write the JSON result to this file")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress lines on stderr")


def format_table(doc: dict) -> str:
    """The human-readable summary: one line per figure, with its target when it has one."""
    lines = []
    m = doc["machine"]
    lines.append(f"machine: {m['nproc']} cores, {m['cpu_model']}; python {m['python']}, mujoco {m['mujoco']}")
    if m.get("load_average_1min") is not None:
        lines.append(f"load average (1 min) at start/end: {m['load_average_1min']:.2f} / "
                     f"{m.get('load_average_1min_end', float('nan')):.2f}  (other work on the machine)")
    sc = doc["scenarios"]
    lines.append(f"scenarios: check and preview {sc['check_strokes']} strokes, compile {sc['compile_strokes']}; "
                 f"{sc['physics_s']:g} s exercise on {sc['drums']} drums; "
                 f"{sc['video_s']:g} s of video at {sc['video_size']}; {sc['end_to_end_s']:g} s end to end"
                 + ("  (--quick)" if doc["quick"] else ""))
    if doc["quick"]:
        lines.append("  (tiny scenarios: the figures show the bench works, not how fast percscore is;"
                     " targets apply to the full run)")
    for key, label, fmt, cpu_key, cpu_fmt in _ROWS:
        if key not in doc:
            continue
        if doc[key] is None:
            lines.append(f"  {label:<26} not measured (see the errors below)")
            continue
        text = fmt.format(doc[key])
        if cpu_key and doc.get(cpu_key):
            text += f" [per CPU s: {cpu_fmt.format(doc[cpu_key])}]"
        t = doc.get("targets", {}).get(key)
        if t and not doc["quick"]:  # targets are for the full scenarios
            text += f"   (target {t['op']} {t['value']:g}: {'met' if t['met'] else 'NOT met'})"
        lines.append(f"  {label:<26} {text}")
    for name, message in doc.get("errors", {}).items():
        lines.append(f"error in the {name} scenario:")
        lines.extend("    " + ln for ln in message.splitlines())
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from percscore.bench import run_benchmarks
    from percscore.io import atomic_write_text, canonical_json

    def log(msg: str) -> None:
        if not args.quiet:
            print(f"bench: {msg}", file=sys.stderr, flush=True)

    doc = run_benchmarks(quick=args.quick, log=log)
    text = canonical_json(doc)
    if args.output:
        atomic_write_text(args.output, text)
    if args.json:
        sys.stdout.write(text)
    else:
        print(format_table(doc))
    if doc["errors"]:
        print(f"percscore bench: {len(doc['errors'])} scenario(s) could not be measured: "
              f"{', '.join(doc['errors'])}", file=sys.stderr)
        return 1
    return 0
