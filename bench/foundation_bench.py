#!/usr/bin/env python3
"""Foundation benchmarks (issue 2), printed as tables.

1. Reading a 10-million-point binary PLY (float xyz + uchar rgb, ~150 MB):
   openplace's reader against Open3D's read_point_cloud, side by side in this
   run, one read per fresh process, median of 3; peak RSS of each process.
2. Synthetic scans: time of `openplace synth` at 1, 3 and 10 million points.

Run with `make bench` (installs python3-open3d) or
  /usr/bin/python3 bench/foundation_bench.py --build build
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

OPEN3D_READ = r"""
import json, resource, sys, time
import open3d as o3d
best = 1e300
for _ in range(int(sys.argv[2])):
    t0 = time.perf_counter()
    pc = o3d.io.read_point_cloud(sys.argv[1])
    best = min(best, time.perf_counter() - t0)
    n = len(pc.points)
print(json.dumps({"seconds": best, "points": n,
                  "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))
"""


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--build", default="build")
    parser.add_argument("--points", type=int, default=10_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workdir", default=None, help="where to keep the test files (default: a temp dir)")
    parser.add_argument("--skip-synth", action="store_true")
    args = parser.parse_args()
    io_bench = os.path.join(args.build, "bench", "openplace_io_bench")
    openplace = os.path.join(args.build, "openplace")
    work = args.workdir or tempfile.mkdtemp(prefix="openplace_bench_")
    os.makedirs(work, exist_ok=True)
    ply = os.path.join(work, f"random_{args.points}.ply")
    if not os.path.exists(ply):
        subprocess.run([io_bench, "write", ply, str(args.points)], check=True)
    size_mb = os.path.getsize(ply) / 1e6
    def median_of_fresh_processes(cmd):
        # One read per process, so that neither side profits from memory a
        # previous read left mapped; the median of `repeats` processes.
        runs = [json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
                for _ in range(args.repeats)]
        runs.sort(key=lambda r: r["seconds"])
        return runs[len(runs) // 2]

    ours = median_of_fresh_processes([io_bench, "read", ply, "1"])
    try:
        peer = median_of_fresh_processes([sys.executable, "-c", OPEN3D_READ, ply, "1"])
    except (subprocess.CalledProcessError, json.JSONDecodeError) as e:
        peer = None
        print(f"note: Open3D not measured ({e}); install python3-open3d", file=sys.stderr)

    print(f"\n## Reading a {args.points:,}-point binary PLY ({size_mb:.0f} MB): median of {args.repeats} fresh processes, one read each")
    print("| reader | seconds | Mpoints/s | peak RSS MB | peak RSS / points in memory |")
    print("|---|---|---|---|---|")
    pts_mb = ours["points_bytes"] / 1e6
    print(f"| openplace ReadPly | {ours['seconds']:.3f} | {ours['points'] / ours['seconds'] / 1e6:.1f} | "
          f"{ours['peak_rss_bytes'] / 1e6:.0f} | {ours['peak_rss_bytes'] / ours['points_bytes']:.2f} |")
    if peer:
        print(f"| Open3D read_point_cloud | {peer['seconds']:.3f} | {peer['points'] / peer['seconds'] / 1e6:.1f} | "
              f"{peer['peak_rss_bytes'] / 1e6:.0f} | {peer['peak_rss_bytes'] / ours['points_bytes']:.2f} |")
        print(f"\nspeed-up over Open3D: {peer['seconds'] / ours['seconds']:.1f}x (target >= 10x); "
              f"points in memory {pts_mb:.0f} MB")

    if args.skip_synth:
        return
    print("\n## openplace synth (scanner sampling, 2 floors, 12 rooms per floor), wall time")
    print("| points | seconds | Mpoints/s |")
    print("|---|---|---|")
    for n in (1_000_000, 3_000_000, 10_000_000):
        out = os.path.join(work, f"synth_{n}")
        t0 = time.perf_counter()
        subprocess.run([openplace, "synth", "--quiet", "--seed", "4", "--floors", "2", "--rooms-per-floor", "12",
                        "--points", str(n), "--out", out], check=True)
        s = time.perf_counter() - t0
        print(f"| {n:,} | {s:.2f} | {n / s / 1e6:.2f} |")


if __name__ == "__main__":
    main()
