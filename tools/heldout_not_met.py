"""Print the held-out CI slice's table of targets not met today, from a report.

    percscore evaluate --generated 6 --seed 5150 -o /tmp/s5150 -q
    python tools/heldout_not_met.py /tmp/s5150/heldout.json

``tests/evaluation/test_heldout_slice.py`` asserts every physics target on every score of
the slice and runs the cases not met today as strict xfails, read from its
``NOT_MET_TODAY`` table (score index -> target -> the measured figure).  After a change
to the physics stage that moves the slice, this prints that table from a fresh report so
it can replace the test's block; the bounds are the evaluation's own
(``percscore.evaluation.heldout.TARGETS``).  Read the diff before committing: a line that
goes is a target met, a line that comes is a target lost.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from percscore.evaluation.heldout import TARGETS


def not_met(report: dict) -> dict[int, dict[str, str]]:
    """score index -> {test target: figure} for the cases of ``report`` that miss a target."""
    bound = {k: b for k, (_, _, b) in TARGETS.items()}
    out: dict[int, dict[str, str]] = {}
    seed = report["seed"]
    for k, r in enumerate(report["scores"]):
        name = f"s{seed}-{k:03d}"
        if r["status"] != "ok":
            out[k] = {"precision": f"{name} did not simulate: {r['failure']}"}
            continue
        h, i = r["hybrid"], r["id"]
        e: dict[str, str] = {}
        if h["precision"] != bound["precision"]:
            bits = [f"{n} {what}" for n, what in ((h["off_membrane"], "off-membrane"), (h["stray"], "stray"),
                                                   (h["wrong_drum"], "on the wrong drum")) if n]
            e["precision"] = (f"precision {h['precision']:.3f} on {name} "
                              f"({', '.join(bits) or 'see the report'} in {h['impacts']} impacts)")
        if h["recall"] != bound["recall"]:
            missing = h["missing"] if isinstance(h["missing"], int) else len(h["missing"])
            e["recall"] = f"recall {h['recall']:.3f} on {name} ({missing} missing of {h['strokes']} strokes)"
        if h["off_membrane"] != bound["off_membrane"]:
            e["off_membrane"] = (f"{h['hoop'] - h['hoop_on_rim_strokes']} hoop, {h['bowl']} bowl impacts on {name} "
                                 "(rim not written)")
        t = h["timing_abs_ms"]
        if t["median"] is None or t["median"] > bound["timing_median_ms"]:
            e["timing_median"] = f"timing median {t['median']:.2f} ms on {name}"
        if t["p99"] is None or t["p99"] > bound["timing_p99_ms"]:
            e["timing_p99"] = f"timing p99 {t['p99']:.2f} ms on {name}"
        over = sorted(((v, m) for m, v in h["tip_rms_mm"].items() if not v <= bound["tip_rms_max_mm"]), reverse=True)
        if over:
            e["tip_rms"] = "tip RMS " + ", ".join(f"{m} {v:.2f}" for v, m in over) + f" mm on {name}"
        worse = [(m, v, i["tip_rms_mm"].get(m)) for m, v in h["tip_rms_mm"].items()
                 if not (i["tip_rms_mm"].get(m) is not None and v < i["tip_rms_mm"][m])]
        if worse:
            e["hybrid_below_id"] = ", ".join(f"{m} hybrid {v:.2f} vs ID {_mm(w)} mm" for m, v, w in worse) + f" on {name}"
        if e:
            out[k] = e
    return out


def _mm(v: float | None) -> str:
    return "-" if v is None else f"{v:.2f}"


def table_source(table: dict[int, dict[str, str]]) -> str:
    """The test file's block for ``table``."""
    lines = ["NOT_MET_TODAY: dict[int, dict[str, str]] = {"]
    for k, e in table.items():
        items = list(e.items())
        for j, (target, text) in enumerate(items):
            head = f"    {k}: {{" if j == 0 else "        "
            tail = "}," if j == len(items) - 1 else ","
            lines.append(f"{head}{json.dumps(target)}: {json.dumps(text, ensure_ascii=False)}{tail}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("report", help="heldout.json written by percscore evaluate --generated N --seed S -o DIR")
    a = ap.parse_args(argv)
    try:
        report = json.loads(Path(a.report).read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        print(f"{a.report}: error: cannot read the report: {e}", file=sys.stderr)
        return 1
    sys.stdout.write(table_source(not_met(report)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
