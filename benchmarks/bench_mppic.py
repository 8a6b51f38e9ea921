"""MP-PIC throughput at 1e5, 1e6 and 4e6 parcels on the closed bubbling bed.

    python3 benchmarks/bench_mppic.py [--threads N] [--arch cpu|gpu] [--steps N] [--sizes 1e5 1e6 4e6]

Whole steps (gas solve at relative tolerance 1e-8 included), warm-up excluded, median of 3;
prints the table, one ``ns_per_parcel_step@N=<float>`` line per size and last
``ns_per_parcel_step=<float>`` for the largest size.
"""
import argparse
import os
import platform
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from reactor_designer.bench import bench  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--arch", default="cpu")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sizes", nargs="+", type=float, default=[1e5, 1e6, 4e6])
    a = ap.parse_args()
    print(f"# machine: {platform.node()} {platform.machine()}, {os.cpu_count()} cores, threads={a.threads}, arch={a.arch}")
    rows = bench([int(n) for n in a.sizes], arch=a.arch, threads=a.threads, steps=a.steps, warmup=a.warmup,
                 repeats=a.repeats, echo=print)
    for r in rows:
        print(f"ns_per_parcel_step@{r['parcels']}={r['ns_per_parcel_step']:.6g}")
    print(f"ns_per_parcel_step={rows[-1]['ns_per_parcel_step']:.6g}")


if __name__ == "__main__":
    main()
