"""The parameter-space fuzz at scale (issue 25): a larger fixed-seed sample than the property
test's (tests/test_fuzz.py) over all seven FMUs, on two worker processes, with the counts per
outcome per FMU and every failure listed. Outcomes: tests/fuzz.py.

    .venv/bin/python tests/bench/fuzz.py [--cases 150] [--seed 25] [--stop 0.02] [--workers 2]

FMUs from $FMU_DIR (default target/test-fmus, as tests/run.sh builds them). Exit status 1 when
any case failed.
"""

import argparse
import collections
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fmpy import read_model_description  # noqa: E402

import fuzz  # noqa: E402
from conftest import FMU_NAMES, fmu_dir  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=150, help="cases per FMU")
    ap.add_argument("--seed", type=int, default=25)
    ap.add_argument("--stop", type=float, default=0.02, help="longest stop time [s]")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=120.0, help="per case [s]")
    ap.add_argument("--only", nargs="*", help="FMU names (default: all)")
    args = ap.parse_args()
    names = args.only or FMU_NAMES
    jobs = []
    for i, name in enumerate(names):
        path = str(fmu_dir() / f"{name}.fmu")
        md = read_model_description(path)
        for k, params in enumerate(fuzz.cases(md, args.cases, args.seed * 1000 + i)):
            jobs.append((name, k, path, params))
    results = []
    lock = threading.Lock()
    queue = list(reversed(jobs))
    t0 = time.monotonic()

    def work():
        pool = fuzz.Pool(args.timeout)
        try:
            while True:
                with lock:
                    if not queue:
                        return
                    name, k, path, params = queue.pop()
                outcome, text, seconds = pool.run(path, params, args.stop)
                with lock:
                    results.append((name, k, params, outcome, text, seconds))
        finally:
            pool.close()

    threads = [threading.Thread(target=work) for _ in range(args.workers)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.monotonic() - t0
    counts = collections.defaultdict(collections.Counter)
    for name, k, params, outcome, text, seconds in results:
        counts[name][outcome] += 1
    outcomes = list(fuzz.GOOD) + list(fuzz.BAD)
    print(f"{len(results)} cases ({args.cases} per FMU, seed {args.seed}, stop <= {args.stop} s, "
          f"{args.workers} workers, {wall:.0f} s wall)")
    print(f"{'FMU':<22}" + "".join(f"{o:>16}" for o in outcomes))
    total = collections.Counter()
    for name in names:
        total.update(counts[name])
        print(f"{name:<22}" + "".join(f"{counts[name][o]:>16}" for o in outcomes))
    print(f"{'all':<22}" + "".join(f"{total[o]:>16}" for o in outcomes))
    failed = [r for r in results if r[3] in fuzz.BAD]
    for name, k, params, outcome, text, seconds in sorted(failed, key=lambda r: (r[0], r[1])):
        print(f"FAIL {name} case {k} {outcome}: {params}: {text[:400]}")
    slow = sorted(results, key=lambda r: -r[5])[:5]
    print("slowest:", ", ".join(f"{r[0]} case {r[1]} {r[5]:.1f} s" for r in slow))
    if "-v" in sys.argv:
        for r in results:
            print(r[0], r[1], r[3], r[2], r[4][:300])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
