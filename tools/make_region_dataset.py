#!/usr/bin/env python3
"""Training data for the learned room detector, made by openplace itself.

    PYTHONPATH=build/python /usr/bin/python3 tools/make_region_dataset.py --out DIR [--build build]
        [--per-source N] [--variants K]

For each shared real plan (R2V vectors and CubiCasa5K rasters from ../shared/data, imported with
`openplace import`; never the ipa maps, which stay for testing), and for K variants (seed, surface
density and noise vary; furniture from the plan's fixtures is on): `openplace synth --layout` makes a 3D
scan, `openplace.segment` (the Python module) makes the floor maps the detector sees, and the layout's
rooms are rasterised on the same grid as targets. Everything is stored at the network's cell size
(0.1 m: the 0.05 m maps max-pooled 2 x 2, so that thin walls survive):

- `x` (4, H, W) uint8: density, border, combined, footprint (0..255);
- `y` (H, W) uint8: 0 outside every room, 1 room interior, 2 boundary (a cell next to another room or to
  the outside: walls, door openings and open connections alike), 3 door opening (boundary cells within
  half a door's width of a door);
- `rooms` (H, W) uint16: the truth room id per cell (0 = none), for instance-level checks.

Split, by plan: a plan is held out (validation, never trained on) when
int(sha1(source + "/" + plan), 16) % 5 == 0, the rule of tools/train_room_shape.py, so that the
held-out plans are unseen by every learned part of openplace. Files go to DIR/train and DIR/val, one
per floor and variant; DIR/index.json lists them with the sizes and the time taken.
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from PIL import Image, ImageDraw

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")
SOURCES = {"r2v": "r2v_lifull_floorplan_vectors", "cubicasa": "cubicasa5k_roomtype_rasters"}
NET_CELL_M = 0.1
# (density in points per m^2 of surface or None for synth's default, noise in m) per variant.
VARIANTS = [(None, 0.005), (250.0, 0.01), (1200.0, 0.003), (600.0, 0.008)]


def held_out(source, plan):
    return int(hashlib.sha1((source + "/" + plan).encode()).hexdigest(), 16) % 5 == 0


def pool2(a, op):
    h, w = a.shape[0] // 2 * 2, a.shape[1] // 2 * 2
    b = a[:h, :w].reshape(h // 2, 2, w // 2, 2)
    return op(op(b, axis=3), axis=1)


def to_u8(a):
    return np.clip(np.rint(np.asarray(a, dtype=np.float64) * 255.0), 0, 255).astype(np.uint8)


def rasterise_rooms(rooms, origin, cell_m, shape):
    """Truth room id per cell (row 0 = lowest y), drawn at cell centres."""
    h, w = shape
    img = Image.new("I", (w, h), 0)
    draw = ImageDraw.Draw(img)
    for room in sorted(rooms, key=lambda r: -abs(polygon_area(r["polygon"]))):
        pts = [((x - origin[0]) / cell_m - 0.5, (y - origin[1]) / cell_m - 0.5) for x, y in room["polygon"]]
        if len(pts) >= 3:
            draw.polygon(pts, fill=int(room["id"]))
    return np.array(img, dtype=np.int64).astype(np.uint16)


def polygon_area(poly):
    return 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(poly, poly[1:] + poly[:1]))


def targets(rooms_grid, doors, origin, cell_m):
    """Classes 0 outside, 1 interior, 2 boundary, 3 door opening."""
    r = rooms_grid.astype(np.int64)
    pad = np.pad(r, 1, mode="constant", constant_values=0)
    boundary = np.zeros(r.shape, dtype=bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            nb = pad[1 + dy:1 + dy + r.shape[0], 1 + dx:1 + dx + r.shape[1]]
            boundary |= (nb != r)
    y = np.where(r > 0, 1, 0).astype(np.uint8)
    y[boundary & (r > 0)] = 2
    ys, xs = np.mgrid[0:r.shape[0], 0:r.shape[1]]
    cx, cy = origin[0] + (xs + 0.5) * cell_m, origin[1] + (ys + 0.5) * cell_m
    for d in doors:
        near = (cx - d["position"][0]) ** 2 + (cy - d["position"][1]) ** 2 <= (0.5 * d["width"]) ** 2
        y[near & (y == 2)] = 3
    return y


def run(args):
    subprocess.run(args, check=True, capture_output=True, text=True)


def make_floor_samples(openplace, op, layout, work, variant, seed):
    density, noise = variant
    scan_dir = os.path.join(work, "scan")
    cmd = [op, "synth", "--quiet", "--layout", layout, "--out", scan_dir, "--seed", str(seed), "--noise-m", str(noise),
           "--threads", "1"]
    if density is not None:
        cmd += ["--density", str(density)]
    run(cmd)
    truth = json.load(open(os.path.join(scan_dir, "truth.json")))
    seg = openplace.segment(os.path.join(scan_dir, "scan.ply"))
    offset = np.asarray(seg.offset if seg.offset is not None else (0.0, 0.0, 0.0), dtype=np.float64)
    out = []
    for f in seg.floors:
        rooms = [r for r in truth["rooms"] if r["floor"] == f["index"]]
        doors = [d for d in truth.get("doors", []) if d["floor"] == f["index"] and d.get("kind", "door") == "door"]
        if not rooms:
            continue
        # Rooms are in the input frame; the grid's origin is in segment's frame (the input minus `offset`).
        origin = (f["origin"][0] + offset[0], f["origin"][1] + offset[1])
        maps = [pool2(np.asarray(f[k], dtype=np.float32), np.max) for k in ("density", "border", "combined", "footprint")]
        x = np.stack([to_u8(maps[0]), (maps[1] > 0).astype(np.uint8) * 255, to_u8(maps[2]),
                      (maps[3] > 0).astype(np.uint8) * 255])
        grid = rasterise_rooms(rooms, origin, NET_CELL_M, x.shape[1:])
        out.append((f["index"], x, targets(grid, doors, origin, NET_CELL_M), grid))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--build", default="build", help="build directory (its openplace and python/; may be absolute)")
    ap.add_argument("--per-source", type=int, default=0, help="plans per source (0: all)")
    ap.add_argument("--variants", type=int, default=2, help="scans per plan (1-%d)" % len(VARIANTS))
    ap.add_argument("--work", default=None, help="where imported layouts are kept (default: OUT/layouts)")
    args = ap.parse_args()
    sys.path.insert(0, os.path.join(ROOT, args.build, "python"))
    import openplace  # noqa: E402  (the module built with the project)

    if not os.path.isdir(SHARED):
        print("make_region_dataset: %s is absent; nothing to do" % SHARED, file=sys.stderr)
        return 1
    op = os.path.join(ROOT, args.build, "openplace")
    work = args.work or os.path.join(args.out, "layouts")
    t0 = time.time()
    index = {"cell_m": NET_CELL_M, "channels": ["density", "border", "combined", "footprint"],
             "classes": ["outside", "interior", "boundary", "door"],
             "split_rule": 'val when int(sha1(source + "/" + plan).hexdigest(), 16) % 5 == 0',
             "variants": [{"density": d, "noise_m": n} for d, n in VARIANTS[:args.variants]], "files": [],
             "command": "tools/make_region_dataset.py --out DATA --variants %d%s" % (
                 args.variants, " --per-source %d" % args.per_source if args.per_source else "")}
    for split in ("train", "val"):
        os.makedirs(os.path.join(args.out, split), exist_ok=True)
    for source, folder in SOURCES.items():
        layouts = os.path.join(work, source)
        if not os.path.exists(os.path.join(layouts, "import_report.json")):
            run([op, "import", source, os.path.join(SHARED, folder), "--out", layouts, "--quiet"])
        plans = sorted(f[:-5] for f in os.listdir(layouts) if f.endswith(".json") and f != "import_report.json")
        if args.per_source:
            plans = plans[:args.per_source]
        for i, plan in enumerate(plans):
            split = "val" if held_out(source, plan) else "train"
            for v in range(args.variants):
                seed = 1 + v + 7 * i
                done = sorted(f for f in os.listdir(os.path.join(args.out, split))
                              if f.startswith("%s_%s_v%d_f" % (source, plan, v)))
                if done:  # kept from an interrupted run
                    for name in done:
                        with np.load(os.path.join(args.out, split, name)) as z:
                            h, w = z["y"].shape
                        index["files"].append({"file": split + "/" + name, "source": source, "plan": plan,
                                               "variant": v, "floor": int(name.rsplit("_f", 1)[1][:-4]),
                                               "split": split, "height": int(h), "width": int(w)})
                    continue
                with tempfile.TemporaryDirectory() as tmp:
                    try:
                        samples = make_floor_samples(openplace, op, os.path.join(layouts, plan + ".json"), tmp,
                                                     VARIANTS[v], seed)
                    except (subprocess.CalledProcessError, RuntimeError, ValueError) as e:
                        print("skip %s/%s v%d: %s" % (source, plan, v, str(e).strip()[:200]), file=sys.stderr)
                        continue
                for floor, x, y, rooms in samples:
                    name = "%s_%s_v%d_f%d.npz" % (source, plan, v, floor)
                    np.savez_compressed(os.path.join(args.out, split, name), x=x, y=y, rooms=rooms)
                    index["files"].append({"file": split + "/" + name, "source": source, "plan": plan, "variant": v,
                                           "floor": floor, "split": split, "height": int(x.shape[1]),
                                           "width": int(x.shape[2])})
            if sys.stderr.isatty() and (i + 1) % 20 == 0:
                print("\r%s: %d / %d plans" % (source, i + 1, len(plans)), end="", file=sys.stderr)
        if sys.stderr.isatty():
            print(file=sys.stderr)
    index["seconds"] = round(time.time() - t0, 1)
    index["cells"] = int(sum(f["height"] * f["width"] for f in index["files"]))
    with open(os.path.join(args.out, "index.json.tmp"), "w") as f:
        json.dump(index, f, indent=1)
    os.replace(os.path.join(args.out, "index.json.tmp"), os.path.join(args.out, "index.json"))
    counts = {s: sum(1 for f in index["files"] if f["split"] == s) for s in ("train", "val")}
    print("%d floor samples (train %d, val %d), %.1f M cells at %.2f m, %.0f s" % (
        len(index["files"]), counts["train"], counts["val"], index["cells"] / 1e6, NET_CELL_M, index["seconds"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
