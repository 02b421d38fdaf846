#!/usr/bin/env python3
"""Doors that `openplace segment` finds in scans, against the truth's doors (docs/SEGMENTATION.md section 3d).

    python3 bench/door_accuracy.py SCANDIR [SCANDIR ...] [--build build] [--work DIR] [--within 0.5]

Each SCANDIR holds scan.ply and truth.json (what `openplace synth` writes, also from an imported plan with
`synth --layout`). Every scan is segmented once into the work directory (reused when rooms.json is there).
A truth door is found when a detected door lies within --within metres of it; a detected door is right when
a truth door (or open connection) lies that near. Prints one markdown table: doors between rooms, and all
doors with those to the outside. Standard library only.
"""
import argparse
import json
import math
import os
import subprocess


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scans", nargs="+")
    parser.add_argument("--build", default="build")
    parser.add_argument("--work", default=os.path.join(os.environ.get("TMPDIR", "/tmp"), "openplace-doors"))
    parser.add_argument("--within", type=float, default=0.5)
    args = parser.parse_args()
    op = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), args.build, "openplace")
    counts = {k: [0, 0, 0, 0] for k in ("between rooms", "all, with the outside")}  # truth, found, detected, right
    for scan in args.scans:
        out = os.path.join(args.work, os.path.basename(os.path.normpath(scan)))
        if not os.path.exists(os.path.join(out, "rooms.json")):
            subprocess.run([op, "segment", os.path.join(scan, "scan.ply"), "--out", out, "--quiet"], check=True)
        detected = json.load(open(os.path.join(out, "rooms.json")))["doors"]
        truth_all = json.load(open(os.path.join(scan, "truth.json")))["doors"]
        near = lambda p, doors: any(math.dist(p, d["position"]) < args.within for d in doors)
        for key, inner in (("between rooms", True), ("all, with the outside", False)):
            keep = lambda d: not inner or 0 not in d["rooms"]
            truth = [d for d in truth_all if d.get("kind") == "door" and keep(d)]
            mine = [d for d in detected if keep(d)]
            c = counts[key]
            c[0] += len(truth)
            c[1] += sum(near(d["position"], mine) for d in truth)
            c[2] += len(mine)
            c[3] += sum(near(d["position"], truth_all) for d in mine)
    print(f"{len(args.scans)} scans, a match within {args.within} m\n")
    print("| doors | truth | found | share found | detected | right | share right |")
    print("|---|---|---|---|---|---|---|")
    for key, (t, f, d, r) in counts.items():
        print(f"| {key} | {t} | {f} | {f / max(1, t):.2f} | {d} | {r} | {r / max(1, d):.2f} |")


if __name__ == "__main__":
    main()
