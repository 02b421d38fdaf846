#!/usr/bin/env python3
"""Segmentation speed, printed as tables.

For 2-floor synthetic scans of 1, 3, 10 and 30 million points: the wall time
of `openplace segment` from reading the file to writing rooms.json, and its
peak RSS against the size of the points in memory; Open3D's read_point_cloud
of the same 10-million-point file, measured in this run, for the ratio.

  /usr/bin/python3 bench/segment_speed.py --build build [--sizes 1,3,10,30]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

OPEN3D_READ = r"""
import json, sys, time
import open3d as o3d
t0 = time.perf_counter()
pc = o3d.io.read_point_cloud(sys.argv[1])
print(json.dumps({"seconds": time.perf_counter() - t0, "points": len(pc.points)}))
"""

BYTES_PER_POINT = 12 + 3 + 4 + 4  # xyz float, rgb, label, instance


def run_measured(cmd):
    """Runs cmd; returns (wall seconds, peak RSS bytes of the child)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    seconds = time.perf_counter() - t0
    if status != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}")
    return seconds, usage.ru_maxrss * 1024


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--build", default="build")
    parser.add_argument("--sizes", default="1,3,10,30", help="millions of points")
    parser.add_argument("--workdir", default=None)
    parser.add_argument("--repeats", type=int, default=5,
                        help="runs of each measurement; the median is printed (this VM spreads by 0.3 s run to run)")
    parser.add_argument("--segment-arg", action="append", default=[], metavar="ARG",
                        help="extra argument of every `openplace segment` run (e.g. --segment-arg=--no-open-plan-split)")
    args = parser.parse_args()
    openplace = os.path.join(args.build, "openplace")
    work = args.workdir or tempfile.mkdtemp(prefix="openplace_segspeed_")
    rows = []
    spread = {}
    ten = None
    for m in [int(s) for s in args.sizes.split(",")]:
        n = m * 1_000_000
        scan_dir = os.path.join(work, f"scan_{m}M")
        scan = os.path.join(scan_dir, "scan.ply")
        if not os.path.exists(scan):
            subprocess.run([openplace, "synth", "--quiet", "--seed", "4", "--floors", "2", "--rooms-per-floor", "12",
                            "--points", str(n), "--out", scan_dir], check=True)
        runs = [run_measured([openplace, "segment", "--quiet", scan, "--out", os.path.join(work, f"seg_{m}M"),
                              *args.segment_arg]) for _ in range(args.repeats)]
        runs.sort()
        seconds, rss = runs[len(runs) // 2]
        rows.append((n, seconds, rss))
        spread[n] = (runs[0][0], runs[-1][0])
        if m == 10:
            ten = scan
    print(f"\n## openplace segment on 2-floor synthetic scans (median of {args.repeats} runs, read to rooms.json)")
    print("| points | seconds | runs | Mpoints/s | peak RSS MB | RSS / points in memory |")
    print("|---|---|---|---|---|---|")
    for n, s, rss in rows:
        lo, hi = spread[n]
        print(f"| {n:,} | {s:.2f} | {lo:.2f}-{hi:.2f} | {n / s / 1e6:.1f} | {rss / 1e6:.0f} | "
              f"{rss / (n * BYTES_PER_POINT):.2f} |")
    if len(rows) >= 2:
        (n0, s0, _), (n1, s1, _) = rows[0], rows[-1]
        print(f"\ntime per million points: {s0 / (n0 / 1e6):.3f} s at {n0:,}, {s1 / (n1 / 1e6):.3f} s at {n1:,}")
    if ten:
        try:
            reads = sorted(json.loads(subprocess.run([sys.executable, "-c", OPEN3D_READ, ten], check=True,
                                                     capture_output=True, text=True).stdout)["seconds"]
                           for _ in range(args.repeats))
            peer = {"seconds": reads[len(reads) // 2]}
            s10 = [s for n, s, _ in rows if n == 10_000_000][0]
            print(f"\nOpen3D read_point_cloud of the same 10M-point file (median of {args.repeats}): "
                  f"{peer['seconds']:.2f} s (runs {reads[0]:.2f}-{reads[-1]:.2f}); "
                  f"openplace segment (read + segment + write) / Open3D read = {s10 / peer['seconds']:.2f} (target <= 0.25)")
        except (subprocess.CalledProcessError, json.JSONDecodeError, IndexError) as e:
            print(f"note: Open3D not measured ({e}); install python3-open3d", file=sys.stderr)


if __name__ == "__main__":
    main()
