#!/usr/bin/env python3
"""Benchmark runner over the evaluation sets (issue 4), one markdown table per set.

    python3 bench/run_sets.py SET [SET...] [--limit N] [--workdir DIR] [--build build] [--segment-arg=ARG ...]

SET is one of: synthetic, ipa2d (the 13 empty maps), ipa2d-furnished (their _furnitures versions), ipa3d,
r2v, cubicasa. Scans are built once
into the work directory and reused. For every plan the runner times and runs
the stages that exist: segmentation (`segment` + `eval segment`) and, where the
truth carries room types in the instruction bank's vocabulary, detection
(`build --rooms truth` + `eval classify`) and selection (`eval select` with the
shipped calibration over all plans of the set). Sets read from ../shared/data
are skipped with a message when it is absent. Uses only the standard library.
"""
import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")


def run(args, timings, step):
    t0 = time.monotonic()
    out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    timings.setdefault(step, []).append(time.monotonic() - t0)
    return out


def mean(values):
    return statistics.mean(values) if values else float("nan")


class Runner:
    def __init__(self, build, workdir, limit, segment_args=(), held_out=False):
        self.op = os.path.join(ROOT, build, "openplace")
        self.workdir = workdir
        self.limit = limit
        self.segment_args = list(segment_args)
        self.held_out = held_out
        self.segment_only = False

    def plans(self, name):
        """(plan id, truth.json, scan.ply or None, 2D map or None) per plan of a set."""
        work = os.path.join(self.workdir, name)
        os.makedirs(work, exist_ok=True)
        out = []
        timings = {}
        if name == "synthetic":
            for seed in range(301, 301 + self.limit):
                d = os.path.join(work, f"b{seed}")
                if not os.path.exists(os.path.join(d, "truth.json")):
                    rooms = 6 + seed % 13
                    run([self.op, "synth", "--quiet", "--seed", str(seed), "--rooms-per-floor", str(rooms),
                         "--points", str(rooms * 60000), "--out", d], timings, "synth")
                out.append((f"b{seed}", os.path.join(d, "truth.json"), os.path.join(d, "scan.ply"), None))
            return out, timings
        if name in ("ipa2d", "ipa2d-furnished", "ipa3d"):
            src = os.path.join(SHARED, "ipa_room_segmentation")
            layouts = os.path.join(work, "layouts")
            if not os.path.exists(os.path.join(layouts, "import_report.json")):
                run([self.op, "import", "ipa", src, "--out", layouts, "--quiet"], timings, "import")
            for f in sorted(os.listdir(layouts))[: self.limit if name == "ipa3d" else None]:
                if not f.endswith(".json") or f == "import_report.json":
                    continue
                plan = f[:-5]
                if name.startswith("ipa2d"):
                    png = self.find_ipa_map(src, plan)
                    gt = png[:-4] + "_gt_segmentation.png"
                    out.append((plan, gt, None, png[:-4] + "_furnitures.png" if name == "ipa2d-furnished" else png))
                    continue
                d = os.path.join(work, plan)
                if not os.path.exists(os.path.join(d, "truth.json")):
                    run([self.op, "synth", "--quiet", "--layout", os.path.join(layouts, f), "--out", d, "--density", "400"],
                        timings, "synth")
                out.append((plan, os.path.join(d, "truth.json"), os.path.join(d, "scan.ply"), None))
            return out, timings
        src = os.path.join(SHARED, {"r2v": "r2v_lifull_floorplan_vectors", "cubicasa": "cubicasa5k_roomtype_rasters"}[name])
        layouts = os.path.join(work, "layouts")
        if not os.path.exists(os.path.join(layouts, "import_report.json")):
            run([self.op, "import", name, src, "--out", layouts, "--quiet"], timings, "import")
        report = json.load(open(os.path.join(layouts, "import_report.json")))
        print(f"{name}: {report['imported']} of {report['plans']} plans imported, {report['non_simple_polygons']} "
              f"non-simple polygons; failures: {report['reasons']}")
        files = sorted(f for f in os.listdir(layouts) if f.endswith(".json") and f != "import_report.json")
        if self.held_out:  # the plans no learned part of openplace was trained on (tools/train_room_shape.py)
            files = [f for f in files if int(hashlib.sha1((name + "/" + f[:-5]).encode()).hexdigest(), 16) % 5 == 0]
        for f in files[: self.limit]:
            plan = f[:-5]
            d = os.path.join(work, plan)
            if not os.path.exists(os.path.join(d, "truth.json")):
                run([self.op, "synth", "--quiet", "--layout", os.path.join(layouts, f), "--out", d], timings, "synth")
            out.append((plan, os.path.join(d, "truth.json"), os.path.join(d, "scan.ply"), None))
        return out, timings

    @staticmethod
    def find_ipa_map(src, plan):
        for sub in ("test_maps", "training_maps"):
            p = os.path.join(src, sub, plan + ".png")
            if os.path.exists(p):
                return p
        raise FileNotFoundError(plan)

    def run_set(self, name):
        if name != "synthetic" and not os.path.isdir(SHARED):
            print(f"\n### {name}: skipped ({SHARED} is absent)")
            return
        t_set = time.monotonic()
        plans, timings = self.plans(name)
        seg, cls, seg_layout = [], [], []
        maps, truths = [], []
        for plan, truth, scan, map2d in plans:
            # One folder per set of segment arguments, so that runs with different ones can share the scans.
            tag = hashlib.sha1(" ".join(self.segment_args).encode()).hexdigest()[:8] if self.segment_args else ""
            out = os.path.join(self.workdir, name, plan + "_seg" + ("-" + tag if tag else ""))
            if map2d:
                run([self.op, "segment", map2d, "--resolution", "0.05", "--free-thresh", "0.02", "--out", out, "--quiet"] +
                    self.segment_args,
                    timings, "segment")  # ipa maps: only grey >= 250 is free (PROVENANCE.md)
            else:
                run([self.op, "segment", scan, "--out", out, "--quiet"] + self.segment_args, timings, "segment")
            j = json.loads(run([self.op, "eval", "segment", "--json", "--pred", os.path.join(out, "rooms.json"),
                                "--truth", truth], timings, "eval segment"))
            seg.append(j["overall"])
            if map2d:
                # The same prediction against the imported layout (the truth of ipa3d), for a like-for-like comparison.
                layout = os.path.join(self.workdir, name, "layouts", plan + ".json")
                k = json.loads(run([self.op, "eval", "segment", "--json", "--pred", os.path.join(out, "rooms.json"),
                                    "--truth", layout], timings, "eval segment"))
                seg_layout.append(k["overall"])
            vocabulary = {"bedroom", "bathroom", "kitchen", "dining room", "living room", "office", "corridor",
                          "laundry room", "closet"}
            typed_truth = scan and not self.segment_only and any(r.get("type") in vocabulary for r in json.load(open(truth))["rooms"])
            if typed_truth:
                mdir = os.path.join(self.workdir, name, plan + "_map")
                run([self.op, "build", scan, "--rooms", truth, "--no-snapshots", "--quiet", "--out", mdir], timings,
                    "build (snap + encode)")
                c = json.loads(run([self.op, "eval", "classify", "--json", "--map", mdir, "--truth", truth], timings,
                                   "eval classify"))
                cls.append(c)
                maps.append(mdir)
                truths.append(truth)
        print(f"\n### {name}: {len(plans)} plans\n")
        print("| stage | metric | value |\n|---|---|---|")
        for key, label in (("ap50", "AP50"), ("miou", "mIoU"), ("f1_50", "room F1@0.5"), ("area_precision", "area P"),
                           ("area_recall", "area R")):
            print(f"| segment | {label} | {mean([m[key] for m in seg]):.3f} |")
        if seg_layout:
            for key, label in (("ap50", "AP50"), ("miou", "mIoU")):
                print(f"| segment, against the imported layouts (ipa3d's truth) | {label} | "
                      f"{mean([m[key] for m in seg_layout]):.3f} |")
        typed = [c for c in cls if c["rooms"] > 0]
        if typed:
            rooms = sum(c["rooms"] for c in typed)
            for key, label in (("accuracy", "type accuracy"), ("f1", "weighted F1"), ("mAP", "mAP")):
                value = sum(c[key] * c["rooms"] for c in typed) / rooms
                print(f"| detect (truth rooms) | {label} (room-weighted, {rooms} rooms) | {value:.3f} |")
        if maps:
            calibration = os.path.join(ROOT, "data", "calibration", "lexical.json")
            sel = json.loads(run([self.op, "eval", "select", "--json", "--maps", *maps, "--truth", *truths,
                                  "--instructions", os.path.join(ROOT, "data", "instructions"), "--calibration",
                                  calibration, "--out", os.path.join(self.workdir, name, "eval-select")], timings,
                                 "eval select"))
            for method in ("acp", "cp", "top1"):
                m = sel["mean"][method]
                print(f"| select ({method}, alpha*) | RmIoU / coverage / set size | {m['rmiou']:.3f} / "
                      f"{m['coverage']:.3f} / {m['set_size']:.2f} |")
            for method in ("acp", "cp"):
                m = sel["mean_at_alpha_0.1"][method]
                print(f"| select ({method}, alpha 0.1) | RmIoU / coverage / set size | {m['rmiou']:.3f} / "
                      f"{m['coverage']:.3f} / {m['set_size']:.2f} |")
        total = time.monotonic() - t_set
        slowest = max(timings.items(), key=lambda kv: sum(kv[1])) if timings else ("-", [0])
        for step, values in sorted(timings.items()):
            print(f"| time | {step} | {sum(values):.1f} s ({mean(values):.2f} s each, {len(values)} runs) |")
        print(f"| time | wall time of the set | {total:.1f} s; slowest step: {slowest[0]} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sets", nargs="+", choices=["synthetic", "ipa2d", "ipa2d-furnished", "ipa3d", "r2v", "cubicasa"])
    parser.add_argument("--limit", type=int, default=30, help="plans per set (ipa2d always uses all 13)")
    parser.add_argument("--workdir", default=os.path.join(os.environ.get("TMPDIR", "/tmp"), "openplace-sets"))
    parser.add_argument("--build", default="build")
    parser.add_argument("--segment-arg", action="append", default=[], metavar="ARG",
                        help="extra argument for every `openplace segment` run (repeat; e.g. --segment-arg=--wall-gap=2.4)")
    parser.add_argument("--held-out", action="store_true",
                        help="r2v, cubicasa: only the held-out plans of the learned parts (sha1 split of "
                             "tools/train_room_shape.py and tools/make_region_dataset.py)")
    parser.add_argument("--segment-only", action="store_true", help="only the segmentation rows (no build, no select)")
    args = parser.parse_args()
    runner = Runner(args.build, args.workdir, args.limit, args.segment_arg, args.held_out)
    runner.segment_only = args.segment_only
    for name in args.sets:
        runner.run_set(name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
