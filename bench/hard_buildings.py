#!/usr/bin/env python3
"""Segmentation of harder synthetic buildings: one markdown row per `synth` case and detector.

    python3 bench/hard_buildings.py [--build build] [--work DIR] [--seeds 501-508] [--floors 2]
                                    [--detectors auto] [--cases plain stairs ...] [--per-building]

For every case (a set of `synth` flags) and seed: `openplace synth --seed S --floors F <flags>` (reused
when the work directory already holds it), then `openplace segment --detector D` and `openplace eval
segment --json` against the building's truth. Prints the mean AP50, F1@.5 and mIoU over the seeds and the
number of floors each segmentation found (a stairwell or a double-height room must not become a floor).
`--per-building` adds one line per building, to find the ones that pull a mean down. The harder-building
table of docs/SEGMENTATION.md is `--seeds 501-508`; its held-out 2-floor row is `--seeds 601-616 --cases
plain --detectors geometric fused`. Standard library only.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
THICK = ["--exterior-wall-m", "0.45", "--interior-wall-m", "0.3"]
CASES = {
    "plain": [],
    "upper floor 0.6": ["--upper-floor-share", "0.6"],
    "stairs": ["--stairs"],
    "counter": ["--kitchen-counter"],
    "45 degree corners": ["--corner-chamfer", "1.5"],
    "arcs": ["--corner-arc", "2"],
    "first four at once": ["--upper-floor-share", "0.6", "--stairs", "--kitchen-counter", "--corner-chamfer", "1.5"],
    "thick walls": THICK,
    "thick walls with cavities": THICK + ["--wall-cavity", "0.15"],
    "double-height room": ["--double-height-room"],
}


def seed_range(text):
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def slug(name):
    return "".join(c if c.isalnum() else "_" for c in name)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default="build")
    parser.add_argument("--work", default=os.path.join(os.environ.get("TMPDIR", "/tmp"), "openplace-hard"))
    parser.add_argument("--seeds", type=seed_range, default=seed_range("501-508"), help="LO-HI, inclusive")
    parser.add_argument("--floors", type=int, default=2)
    parser.add_argument("--detectors", nargs="+", default=["auto"], choices=["auto", "geometric", "learned", "fused"])
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES), metavar="CASE",
                        help="any of: " + ", ".join(CASES))
    parser.add_argument("--per-building", action="store_true")
    args = parser.parse_args()
    op = os.path.join(ROOT, args.build, "openplace")
    if not os.path.exists(op):
        sys.exit(f"hard_buildings: {op} does not exist (build first, or give --build)")

    def run(command):
        return subprocess.run(command, check=True, capture_output=True, text=True).stdout

    print(f"seeds {args.seeds[0]}-{args.seeds[-1]}, {args.floors} floors\n")
    print("| case | detector | buildings | AP50 | F1@.5 | mIoU | floors found |")
    print("|---|---|---|---|---|---|---|")
    for case in args.cases:
        for detector in args.detectors:
            rows = []
            for seed in args.seeds:
                scene = os.path.join(args.work, slug(case), f"s{seed}")
                if not os.path.exists(os.path.join(scene, "truth.json")):
                    run([op, "synth", "--quiet", "--seed", str(seed), "--floors", str(args.floors), "--out", scene,
                         *CASES[case]])
                seg = os.path.join(scene, f"seg-{detector}")
                run([op, "segment", os.path.join(scene, "scan.ply"), "--quiet", "--detector", detector, "--out", seg])
                result = json.loads(run([op, "eval", "segment", "--json", "--pred", os.path.join(seg, "rooms.json"),
                                         "--truth", os.path.join(scene, "truth.json")]))["overall"]
                with open(os.path.join(seg, "rooms.json")) as f:
                    floors = len(json.load(f)["floors"])
                rows.append((result["ap50"], result["f1_50"], result["miou"], floors))
                if args.per_building:
                    print(f"|   seed {seed} | {detector} | 1 | {rows[-1][0]:.3f} | {rows[-1][1]:.3f} | "
                          f"{rows[-1][2]:.3f} | {floors} |", flush=True)
            means = [statistics.mean(r[i] for r in rows) for i in range(3)]
            found = sorted(set(r[3] for r in rows))
            print(f"| {case} | {detector} | {len(rows)} | {means[0]:.3f} | {means[1]:.3f} | {means[2]:.3f} | "
                  f"{', '.join(map(str, found))} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
