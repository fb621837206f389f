"""How far two dumps of tests/bench/bitwise.py differ (prints figures, asserts nothing):

    python tests/bench/reldiff.py target/bitwise-before target/bitwise-after [case-prefix ...]

Per case: the number of rows, whether the solver counters (solver.*) are identical, and over
every other output column the largest difference relative to the column's scale (its largest
magnitude over the run, so that a value crossing zero does not count as a large change), with
the column and row where it occurs; and the largest pointwise relative difference
|new - old| / |old| over the entries at least 1e-3 of their column's scale.
"""

import sys
from pathlib import Path


def rows(path):
    lines = path.read_text().splitlines()
    head = lines[2].split(",")
    data = [[float.fromhex(v) if v not in ("", "nan") else float("nan") for v in l.split(",")]
            for l in lines[3:] if l and not l.startswith("#")]
    return head, data


def case(fa, fb):
    ha, a = rows(fa)
    hb, b = rows(fb)
    if ha != hb:
        return f"columns differ"
    n = min(len(a), len(b))
    counters_same = all(a[i][j] == b[i][j] or (a[i][j] != a[i][j] and b[i][j] != b[i][j])
                        for i in range(n) for j, h in enumerate(ha) if h.startswith("solver."))
    worst, where, point = 0.0, "", 0.0
    for j, h in enumerate(ha):
        if h.startswith("solver.") or h == "time":
            continue
        col = [abs(r[j]) for r in a if r[j] == r[j]]
        scale = max(col, default=0.0)
        if scale == 0.0:
            continue
        for i in range(n):
            x, y = a[i][j], b[i][j]
            if x != x or y != y:
                continue
            d = abs(x - y)
            if d / scale > worst:
                worst, where = d / scale, f"{h} row {i}"
            if abs(x) >= 1e-3 * scale:
                point = max(point, d / abs(x))
    rows_note = f"{n} rows" if len(a) == len(b) else f"{len(a)} vs {len(b)} rows"
    counters = "counters identical" if counters_same else "counters differ"
    return (f"{rows_note}, {counters}, largest {worst:.1e} of scale ({where}), "
            f"pointwise {point:.1e}")


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    a, b = Path(sys.argv[1]), Path(sys.argv[2])
    prefixes = sys.argv[3:]
    for fa in sorted(a.glob("*.txt")):
        if prefixes and not any(fa.stem.startswith(p) for p in prefixes):
            continue
        fb = b / fa.name
        if not fb.exists():
            print(f"{fa.stem}: missing")
            continue
        if fa.read_text() == fb.read_text():
            print(f"{fa.stem}: identical")
            continue
        print(f"{fa.stem}: {case(fa, fb)}")


if __name__ == "__main__":
    main()
