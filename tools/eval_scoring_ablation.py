#!/usr/bin/env python3
"""Ablation of the room scores (the second table of docs/SELECTION.md): direct, types, mixed.

    python3 tools/eval_scoring_ablation.py [--build build]

Reuses the labelled maps that tools/make_lexical_calibration.py and tools/eval_select.py leave in their work
directories (run those first): calibrates every labelled calibration map there with `calibrate --scoring direct`,
`--scoring types` and `--no-type-overlap` (the shipped data/calibration/lexical.json is the `mixed` one), then
scores the held-out maps of each set with the `test` instructions, `any` coverage. Prints one markdown table.
Standard library only.
"""
import argparse
import glob
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TMP = os.environ.get("TMPDIR", "/tmp")


def run(args):
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


def labelled_maps(work, prefix):
    """(map, truth) pairs of the labelled maps in a work directory whose names start with `prefix`."""
    pairs = []
    for m in sorted(glob.glob(os.path.join(work, "m-" + prefix + "*"))):
        if m.endswith("-shape"):
            continue
        name = os.path.basename(m)[2:]
        # CubiCasa's scans are imported with --open-boundaries, in directories tagged "cubicasa-open".
        for scan in (name, name.replace("cubicasa-", "cubicasa-open-", 1)):
            truth = os.path.join(work, scan, "truth.json")
            if os.path.exists(truth):
                pairs.append((m, truth))
                break
    return pairs


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default="build")
    parser.add_argument("--calibration-work", default=os.path.join(TMP, "openplace-calibration"))
    parser.add_argument("--eval-work", default=os.path.join(TMP, "openplace-eval-select"))
    args = parser.parse_args()
    op = os.path.join(ROOT, args.build, "openplace")
    bank = os.path.join(ROOT, "data", "instructions")
    # In make_lexical_calibration.py's order, which sets the calibration's split into validation buildings.
    fit = [p for prefix in ("b", "r2v-", "cubicasa-") for p in labelled_maps(args.calibration_work, prefix)]
    if not fit:
        sys.exit(f"no maps in {args.calibration_work}: run tools/make_lexical_calibration.py first")
    calibrations = {"mixed": os.path.join(ROOT, "data", "calibration", "lexical.json")}
    variants = {"direct": ["--scoring", "direct"], "types": ["--scoring", "types"],
                "mixed, no type overlap": ["--scoring", "mixed", "--no-type-overlap"]}
    for name, flags in variants.items():
        out = os.path.join(args.calibration_work, "ablation-" + name.replace(", ", "-").replace(" ", "-") + ".json")
        run([op, "calibrate", "--quiet", "--maps", *[m for m, _ in fit], "--truth", *[t for _, t in fit],
             "--instructions", bank, "--instruction-split", "fit", "--seed", "1", "--no-fusion-bias", *flags,
             "--out", out])
        calibrations[name] = out
    print("| scoring | set | pairs | top-1 right | ACP at alpha*: coverage / size | ACP at 0.1: coverage / size | "
          "CP at 0.1: coverage / size | RmIoU ACP / CP / top-1 |")
    print("|" + "---|" * 8)
    sets = {"synthetic": "b", "r2v": "r2v-", "cubicasa": "cubicasa-"}
    for scoring, cal in calibrations.items():
        for name, prefix in sets.items():
            held_out = labelled_maps(args.eval_work, prefix)
            if not held_out:
                continue
            j = json.loads(run([op, "eval", "select", "--json", "--maps", *[m for m, _ in held_out], "--truth",
                                *[t for _, t in held_out], "--instructions", bank, "--instruction-split", "test",
                                "--coverage", "any", "--calibration", cal, "--out",
                                os.path.join(args.eval_work, "ablation-" + scoring.replace(", ", "-").replace(" ", "-")
                                             + "-" + name)]))
            m, t = j["mean"], j["mean_at_alpha_0.1"]

            def cell(d, k):
                return f"{d[k]['pooled_coverage']:.3f} / {d[k]['set_size']:.2f} ({100 * d[k]['set_fraction']:.0f} %)"

            print(f"| {scoring} | {name} | {j['samples']} | {j['top1_right_type']:.3f} | {j['alpha_acp']:.2f}: "
                  f"{cell(m, 'acp')} | {cell(t, 'acp')} | {cell(t, 'cp')} | {m['acp']['rmiou']:.3f} / "
                  f"{m['cp']['rmiou']:.3f} / {m['top1']['rmiou']:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
