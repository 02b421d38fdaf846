#!/usr/bin/env python3
"""Regenerates the calibrations that `openplace query` uses by default with the lexical encoder.

    python3 tools/make_lexical_calibration.py [--build build] [--work DIR]

Calibration buildings (maps built with segmentation and default options):
  - 30 synthetic one-floor buildings, seeds 101-130 (6-18 rooms, scanner sampling, 60 k points per room);
  - when ../shared/data is present, 40 R2V and 40 CubiCasa plans (--real-plans) that the shape prior held out
    from its training (data/priors/room_shape.json, training.split), after the first 60 of each by name, which
    the held-out benchmarks use (tools/eval_select.py the first 20, bench/type_accuracy.py the first 60);
    `synth --layout` makes their scans, CubiCasa's with its open boundaries. So the fitted fusion and scores
    know real room mixes (balconies and other rooms, real type frequencies), not only the generator's, and
    the conformal scores come from plans the prior never saw, like a user's: on plans it was trained on the
    prior is surer and right more often than on others, and a calibration on them promises more than
    held-out buildings get.
Instructions: the "fit" split of data/instructions/ (every fourth instruction of each file is kept for
evaluation). Both calibrations fuse type evidence without a per-type bias (--no-fusion-bias). Writes
  data/calibration/lexical.json        labelled scans: rooms typed from views and shape
  data/calibration/lexical-shape.json  the same scans built with --ignore-labels: unlabelled scans, 2D maps
Held-out evaluation: tools/eval_select.sh (other seeds, the "test" instructions) and bench/type_accuracy.py.
Standard library only.
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")
SOURCES = {"r2v": "r2v_lifull_floorplan_vectors", "cubicasa": "cubicasa5k_roomtype_rasters"}
# CubiCasa's rooms that meet without a wall (open kitchens, halls) stay open in its scans, as in the building:
# import flags, and the tag of the work directories they give.
IMPORT_ARGS = {"r2v": [], "cubicasa": ["--open-boundaries"]}
# The first held-out plans of each source (by name) are the benchmarks'; calibration takes those after them.
BENCHMARK_PLANS = 60
TAG = {"r2v": "r2v", "cubicasa": "cubicasa-open"}


def run(args):
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def held_out(source, plan):
    return int(hashlib.sha1((source + "/" + plan).encode()).hexdigest(), 16) % 5 == 0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default="build")
    parser.add_argument("--work", default=os.path.join(os.environ.get("TMPDIR", "/tmp"), "openplace-calibration"))
    parser.add_argument("--real-plans", type=int, default=40, help="held-out plans per real source")
    parser.add_argument("--reuse-maps", action="store_true",
                        help="keep maps already built in --work (when only the calibration step changed)")
    parser.add_argument("--out-dir", default=os.path.join(ROOT, "data", "calibration"))
    parser.add_argument("--only", choices=["labelled", "shape"], help="write one of the two calibrations")
    args = parser.parse_args()
    op = os.path.join(ROOT, args.build, "openplace")
    os.makedirs(args.work, exist_ok=True)
    os.makedirs(args.out_dir, exist_ok=True)
    scans = []  # (name, scan.ply, truth.json)
    for seed in range(101, 131):
        d = os.path.join(args.work, f"b{seed}")
        if not os.path.exists(os.path.join(d, "truth.json")):
            rooms = 6 + seed % 13
            run([op, "synth", "--quiet", "--seed", str(seed), "--rooms-per-floor", str(rooms), "--points",
                 str(rooms * 60000), "--out", d])
        scans.append((f"b{seed}", os.path.join(d, "scan.ply"), os.path.join(d, "truth.json")))
    if os.path.isdir(SHARED) and args.real_plans > 0:
        for source, folder in SOURCES.items():
            layouts = os.path.join(args.work, TAG[source] + "-layouts")
            if not os.path.exists(os.path.join(layouts, "import_report.json")):
                run([op, "import", source, os.path.join(SHARED, folder), "--out", layouts, "--quiet",
                     *IMPORT_ARGS[source]])
            plans = sorted(f[:-5] for f in os.listdir(layouts) if f.endswith(".json") and f != "import_report.json")
            plans = [p for p in plans if held_out(source, p)][BENCHMARK_PLANS:BENCHMARK_PLANS + args.real_plans]
            for plan in plans:
                d = os.path.join(args.work, f"{TAG[source]}-{plan}")
                if not os.path.exists(os.path.join(d, "truth.json")):
                    run([op, "synth", "--quiet", "--layout", os.path.join(layouts, plan + ".json"), "--out", d])
                scans.append((f"{source}-{plan}", os.path.join(d, "scan.ply"), os.path.join(d, "truth.json")))
    else:
        print("note: ../shared/data is absent: calibrating on synthetic buildings only", file=sys.stderr)
    # Both are fused without a per-type bias: the calibration buildings' type frequencies (dining rooms and
    # offices only in the generator's buildings, few `other` rooms there) would act as a prior that the
    # user's building does not share; without it room types are right more often on synthetic scans and
    # on real plans alike (docs/DETECTION.md).
    for extra, suffix in (([], ""), (["--ignore-labels"], "-shape")):  # labelled, then shape only
        if args.only and args.only != ("shape" if suffix else "labelled"):
            continue
        maps = []
        for name, scan, _ in scans:
            m = os.path.join(args.work, f"m-{name}{suffix}")
            if not (args.reuse_maps and os.path.exists(os.path.join(m, "map.json"))):
                run([op, "build", "--quiet", scan, "--no-snapshots", *extra, "--out", m])
            maps.append(m)
        out = os.path.join(args.out_dir, f"lexical{suffix}.json")
        subprocess.run([op, "calibrate", "--maps", *maps, "--truth", *[t for _, _, t in scans], "--instructions",
                        os.path.join(ROOT, "data", "instructions"), "--instruction-split", "fit", "--seed", "1",
                        "--no-fusion-bias", "--out", out], check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
