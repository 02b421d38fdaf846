#!/usr/bin/env python3
"""Density sweep (issue 14): does segmentation hold at every scan density?

Synthetic 2-floor buildings are scanned at several densities, with both
samplings and several noise levels; each scan is segmented and scored
against its truth. Printed per (sampling, noise, points): mean F1@0.5 and
mIoU over the buildings, and the mean and worst difference of each
building's numbers from the same building at the reference density (3M
points by default). Target: every difference within 0.02.

  /usr/bin/python3 bench/density_sweep.py --build build \
      [--seeds 301-310] [--sizes 1,3,10,30] [--samplings scanner,uniform] \
      [--noises 0.002,0.005,0.01] [--reference 3] [--jobs 1]

Scans are written to a temporary folder and deleted after scoring (a 30M
scan is 690 MB), so the sweep needs about 1 GB of disk. It takes about
25 minutes for the full grid on 2 cores.
"""
import argparse
import concurrent.futures
import json
import os
import shutil
import subprocess
import sys
import tempfile


def parse_seeds(text):
    seeds = []
    for part in text.split(","):
        if "-" in part:
            lo, hi = part.split("-")
            seeds.extend(range(int(lo), int(hi) + 1))
        else:
            seeds.append(int(part))
    return seeds


def run_case(openplace, work, seed, millions, sampling, noise, floors):
    name = f"s{seed}_{millions}M_{sampling}_{noise}"
    scan_dir = os.path.join(work, name)
    seg_dir = os.path.join(work, name + "_seg")
    try:
        subprocess.run([openplace, "synth", "--quiet", "--seed", str(seed), "--floors", str(floors),
                        "--points", str(int(millions * 1_000_000)), "--sampling", sampling, "--noise-m", str(noise),
                        "--out", scan_dir], check=True)
        seg = subprocess.run([openplace, "segment", os.path.join(scan_dir, "scan.ply"), "--out", seg_dir],
                             check=True, capture_output=True, text=True)
        result = subprocess.run([openplace, "eval", "segment", "--json", "--pred", os.path.join(seg_dir, "rooms.json"),
                                 "--truth", os.path.join(scan_dir, "truth.json")],
                                check=True, capture_output=True, text=True)
        overall = json.loads(result.stdout)["overall"]
        warned = "border map" in seg.stderr  # empty, or built from the slices nearest to Eq. 1's range
        return overall["f1_50"], overall["miou"], warned
    finally:
        shutil.rmtree(scan_dir, ignore_errors=True)
        shutil.rmtree(seg_dir, ignore_errors=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default="build")
    parser.add_argument("--seeds", default="301-310")
    parser.add_argument("--floors", type=int, default=2)
    parser.add_argument("--sizes", default="1,3,10,30", help="millions of points")
    parser.add_argument("--samplings", default="scanner,uniform")
    parser.add_argument("--noises", default="0.002,0.005,0.01")
    parser.add_argument("--reference", type=float, default=3, help="millions of points of the reference scan")
    parser.add_argument("--jobs", type=int, default=1, help="scans processed at once")
    parser.add_argument("--workdir", default=None)
    args = parser.parse_args()
    openplace = os.path.abspath(os.path.join(args.build, "openplace"))
    seeds = parse_seeds(args.seeds)
    sizes = sorted({float(s) for s in args.sizes.split(",")} | {args.reference})
    samplings = args.samplings.split(",")
    noises = [float(n) for n in args.noises.split(",")]
    work = args.workdir or tempfile.mkdtemp(prefix="openplace_density_")
    cases = [(seed, m, s, n) for s in samplings for n in noises for m in sizes for seed in seeds]
    results = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(run_case, openplace, work, seed, m, s, n, args.floors): (seed, m, s, n)
                   for seed, m, s, n in cases}
        for done, future in enumerate(concurrent.futures.as_completed(futures), 1):
            results[futures[future]] = future.result()
            if sys.stderr.isatty():
                print(f"\r{done}/{len(cases)} scans", end="", file=sys.stderr, flush=True)
    if sys.stderr.isatty():
        print(file=sys.stderr)
    shutil.rmtree(work, ignore_errors=True)

    fmt = lambda m: f"{m:g}M"
    print(f"\n## Segmentation against scan density: {len(seeds)} synthetic {args.floors}-floor buildings "
          f"(seeds {args.seeds}); differences from the same building at {fmt(args.reference)} points")
    print("| sampling | noise m | points | F1@.5 | mIoU | mean dF1 | worst dF1 | mean dmIoU | worst dmIoU | border-map fallbacks |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    worst = 0.0
    for s in samplings:
        for n in noises:
            for m in sizes:
                rows = [results[(seed, m, s, n)] for seed in seeds]
                refs = [results[(seed, args.reference, s, n)] for seed in seeds]
                d_f1 = [r[0] - q[0] for r, q in zip(rows, refs)]
                d_miou = [r[1] - q[1] for r, q in zip(rows, refs)]
                mean = lambda xs: sum(xs) / len(xs)
                worst_f1 = max(d_f1, key=abs)
                worst_miou = max(d_miou, key=abs)
                if m != args.reference:
                    worst = max(worst, abs(mean(d_f1)), abs(mean(d_miou)))
                print(f"| {s} | {n:g} | {fmt(m)} | {mean([r[0] for r in rows]):.3f} | {mean([r[1] for r in rows]):.3f} | "
                      f"{mean(d_f1):+.3f} | {worst_f1:+.3f} | {mean(d_miou):+.3f} | {worst_miou:+.3f} | "
                      f"{sum(r[2] for r in rows)} |")
    print(f"\nlargest mean difference from {fmt(args.reference)}: {worst:.3f} (target <= 0.02)")


if __name__ == "__main__":
    main()
