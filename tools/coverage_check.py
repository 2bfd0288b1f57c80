"""Line coverage per module of the vlmm package, against the floor of :data:`FLOOR` (``make coverage``).

Reads the JSON report of ``coverage json`` and prints one row per module,
lowest first; exits 1 naming every module below the floor.
"""
import json
import sys
from pathlib import Path

FLOOR = 85.0


def rows(report):
    """(module path, percent covered, statements, missing) for every file of the package in ``report``."""
    out = []
    for path, data in report["files"].items():
        rel = Path(path).as_posix()
        rel = rel[rel.index("vlmm/"):] if "vlmm/" in rel else rel
        s = data["summary"]
        out.append((rel, float(s["percent_covered"]), int(s["num_statements"]), int(s["missing_lines"])))
    return sorted(out, key=lambda r: (r[1], r[0]))


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        raise SystemExit("usage: python tools/coverage_check.py COVERAGE.json")
    path = Path(argv[0])
    try:
        report = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise SystemExit(f"{path}: not a coverage JSON report ({exc}); run `make coverage`") from None
    table = rows(report)
    print(f"{'module':48s} {'covered':>8s} {'lines':>6s} {'missing':>8s}")
    for rel, pct, n, miss in table:
        flag = "" if pct >= FLOOR else f"   below {FLOOR:g}%"
        print(f"{rel:48s} {pct:7.1f}% {n:6d} {miss:8d}{flag}")
    low = [rel for rel, pct, _, _ in table if pct < FLOOR]
    total = report["totals"]["percent_covered"]
    print(f"\nall: {total:.1f}%; {len(low)} of {len(table)} modules below {FLOOR:g}%")
    return 1 if low else 0


if __name__ == "__main__":
    sys.exit(main())
