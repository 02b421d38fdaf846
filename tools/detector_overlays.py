#!/usr/bin/env python3
"""Side-by-side overlays of the room detectors on the same scans, to look at.

    /usr/bin/python3 tools/detector_overlays.py SCAN_OR_MAP [...] --out DIR [--build build] [--truth T ...]
        [--detectors geometric,learned,fused] [--segment-arg=ARG ...]

For each input, runs `openplace segment --detector D` for every detector and writes DIR/<name>.png: the
floor overlays (`floor<K>_overlay.png`) of the detectors side by side, each titled with its detector and,
when a truth file is given (one per input, in order), its AP50 and mIoU from `openplace eval segment`.
Needs Pillow (Debian's python3-pil); developers only.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

from PIL import Image, ImageDraw

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--out", required=True)
    ap.add_argument("--build", default="build")
    ap.add_argument("--truth", nargs="*", default=[])
    ap.add_argument("--detectors", default="geometric,learned,fused")
    ap.add_argument("--segment-arg", action="append", default=[])
    args = ap.parse_args()
    op = os.path.join(ROOT, args.build, "openplace")
    os.makedirs(args.out, exist_ok=True)
    for i, path in enumerate(args.inputs):
        name = os.path.basename(os.path.dirname(path)) if os.path.basename(path) == "scan.ply" else \
            os.path.splitext(os.path.basename(path))[0]
        panels = []
        with tempfile.TemporaryDirectory() as tmp:
            for det in args.detectors.split(","):
                seg = os.path.join(tmp, det)
                subprocess.run([op, "segment", "--quiet", path, "--out", seg, "--detector", det] + args.segment_arg,
                               check=True)
                title = det
                if i < len(args.truth):
                    j = json.loads(subprocess.run([op, "eval", "segment", "--json", "--pred",
                                                   os.path.join(seg, "rooms.json"), "--truth", args.truth[i]],
                                                  check=True, capture_output=True, text=True).stdout)["overall"]
                    title += "  AP50 %.2f  mIoU %.2f  (%d of %d rooms)" % (j["ap50"], j["miou"], j["predicted"],
                                                                          j["truth"])
                floors = sorted(f for f in os.listdir(seg) if f.endswith("_overlay.png"))
                imgs = [Image.open(os.path.join(seg, f)).convert("RGB") for f in floors]
                width = sum(im.width for im in imgs)
                panel = Image.new("RGB", (max(width, 400), max(im.height for im in imgs) + 30), "white")
                ImageDraw.Draw(panel).text((8, 8), title, fill="black")
                x = 0
                for im in imgs:
                    panel.paste(im, (x, 30))
                    x += im.width
                panels.append(panel)
        sheet = Image.new("RGB", (sum(p.width for p in panels), max(p.height for p in panels)), "white")
        x = 0
        for p in panels:
            sheet.paste(p, (x, 0))
            x += p.width
        sheet.save(os.path.join(args.out, name + ".png"))
        print(os.path.join(args.out, name + ".png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
