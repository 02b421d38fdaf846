#!/usr/bin/env python3
"""Held-out evaluation of the Select stage (the tables of docs/SELECTION.md).

    python3 tools/eval_select.py [--build build] [--work DIR] [--sets synthetic r2v cubicasa] [--plans 20]

Buildings not used by the shipped calibrations: 15 synthetic ones (seeds 201-215) and, when ../shared/data
is present, the first held-out R2V and CubiCasa plans of the shape prior's split (CubiCasa imported with
--open-boundaries: no wall in its scans where its rooms meet without one); the "test" instructions
(every fourth of each bank file), which calibration leaves out. Maps are built with segmentation, labelled
(views + shape) and with --ignore-labels (shape alone), each evaluated with its shipped calibration for
both coverages and every kind of ACP and RAPS set (conservative, the default; randomised APS; tight: the
conservative rule calibrated with the mass ranked above the right room; CP and top-1 are the same in all). Prints one markdown table; writes the eval-select outputs under the work directory.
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
TAG = {"r2v": "r2v", "cubicasa": "cubicasa-open"}


def run(args, capture=False):
    r = subprocess.run(args, check=True, capture_output=True, text=True)
    return r.stdout if capture else None


def held_out(source, plan):
    return int(hashlib.sha1((source + "/" + plan).encode()).hexdigest(), 16) % 5 == 0


def scans_of(op, work, name, plans):
    out = []
    if name == "synthetic":
        for seed in range(201, 216):
            d = os.path.join(work, f"b{seed}")
            if not os.path.exists(os.path.join(d, "truth.json")):
                rooms = 6 + seed % 13
                run([op, "synth", "--quiet", "--seed", str(seed), "--rooms-per-floor", str(rooms), "--points",
                     str(rooms * 60000), "--out", d])
            out.append((f"b{seed}", d))
        return out
    layouts = os.path.join(work, TAG[name] + "-layouts")
    if not os.path.exists(os.path.join(layouts, "import_report.json")):
        run([op, "import", name, os.path.join(SHARED, SOURCES[name]), "--out", layouts, "--quiet", *IMPORT_ARGS[name]])
    ids = sorted(f[:-5] for f in os.listdir(layouts) if f.endswith(".json") and f != "import_report.json")
    for plan in [p for p in ids if held_out(name, p)][:plans]:
        d = os.path.join(work, f"{TAG[name]}-{plan}")
        if not os.path.exists(os.path.join(d, "truth.json")):
            run([op, "synth", "--quiet", "--layout", os.path.join(layouts, plan + ".json"), "--out", d])
        out.append((f"{name}-{plan}", d))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default="build")
    parser.add_argument("--work", default=os.path.join(os.environ.get("TMPDIR", "/tmp"), "openplace-eval-select"))
    parser.add_argument("--sets", nargs="+", default=["synthetic", "r2v", "cubicasa"])
    parser.add_argument("--plans", type=int, default=20)
    parser.add_argument("--kinds", nargs="+", default=["conservative", "randomized", "tight"],
                        choices=["conservative", "randomized", "tight"], help="kinds of ACP and RAPS set to evaluate")
    parser.add_argument("--reuse-maps", action="store_true",
                        help="keep maps already built in --work (when only the calibration changed)")
    parser.add_argument("--calibration-dir", default=os.path.join(ROOT, "data", "calibration"))
    parser.add_argument("--typing", nargs="+", default=["views+shape", "shape"], choices=["views+shape", "shape"])
    args = parser.parse_args()
    op = os.path.join(ROOT, args.build, "openplace")
    os.makedirs(args.work, exist_ok=True)
    print("| set | rooms typed from | coverage | sets | top-1 right | ACP a* / cov / size (% rooms) | RAPS a* / cov / size | "
          "CP a* / cov / size | ACP 0.1 cov / size | RAPS 0.1 | CP 0.1 | RmIoU ACP / RAPS / CP / top-1 | "
          "empty sets ACP / RAPS at a* | ACP coverage, 95 % over instructions: a* / 0.1 |")
    print("|" + "---|" * 14)
    for name in args.sets:
        if name != "synthetic" and not os.path.isdir(SHARED):
            print(f"| {name} | skipped: {SHARED} is absent |" + " |" * 11)
            continue
        scans = scans_of(op, args.work, name, args.plans)
        for kind, extra, suffix in (("views+shape", [], ""), ("shape", ["--ignore-labels"], "-shape")):
            if kind not in args.typing:
                continue
            maps = []
            for plan, d in scans:
                m = os.path.join(args.work, f"m-{plan}{suffix}")
                if not (args.reuse_maps and os.path.exists(os.path.join(m, "map.json"))):
                    run([op, "build", "--quiet", os.path.join(d, "scan.ply"), "--no-snapshots", *extra, "--out", m])
                maps.append(m)
            cal = os.path.join(args.calibration_dir, f"lexical{suffix}.json")
            for coverage, sets in [(c, k) for c in ("any", "all") for k in args.kinds]:
                j = json.loads(run([op, "eval", "select", "--json", "--maps", *maps, "--truth",
                                    *[os.path.join(d, "truth.json") for _, d in scans], "--instructions",
                                    os.path.join(ROOT, "data", "instructions"), "--instruction-split", "test",
                                    "--coverage", coverage, "--" + sets, "--calibration", cal, "--out",
                                    os.path.join(args.work, f"sel-{name}{suffix}-{coverage}-{sets}")], capture=True))
                m, t = j["mean"], j["mean_at_alpha_0.1"]

                def star(k):
                    return (f"{j['alpha_' + k]:.2f} / {m[k]['pooled_coverage']:.3f} / {m[k]['set_size']:.2f} "
                            f"({100 * m[k]['set_fraction']:.0f} %)")

                def interval(d):
                    lo, hi = d["acp"]["pooled_coverage_interval"]
                    return f"{lo:.2f}–{hi:.2f}"

                def ten(k):
                    return f"{t[k]['pooled_coverage']:.3f} / {t[k]['set_size']:.2f} ({100 * t[k]['set_fraction']:.0f} %)"

                print(f"| {name} ({len(scans)}, {j['samples']} pairs) | {kind} | {coverage} | {sets} | "
                      f"{j['top1_right_type']:.3f} | "
                      f"{star('acp')} | {star('raps')} | {star('cp')} | {ten('acp')} | {ten('raps')} | {ten('cp')} | "
                      f"{m['acp']['rmiou']:.3f} / {m['raps']['rmiou']:.3f} / {m['cp']['rmiou']:.3f} / "
                      f"{m['top1']['rmiou']:.3f} | {100 * m['acp']['empty_share']:.0f} % / "
                      f"{100 * m['raps']['empty_share']:.0f} % | {interval(m)} / {interval(t)} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
