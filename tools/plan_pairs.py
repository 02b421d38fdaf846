#!/usr/bin/env python3
"""Side-by-side pictures of real plans and what `openplace import` makes of them (issue 4).

    /usr/bin/python3 tools/plan_pairs.py r2v|cubicasa [--count 10] [--out plan-pairs] [--build build]

For the first COUNT plans of the source folder in ../shared/data (name order), imports each one with
`openplace import` and writes OUT/<plan>.png: on the left the original (R2V: its wall, door and label
vectors; CubiCasa: its class raster in colour), on the right the imported layout (room polygons in
colour with their types, doors in red, open connections in blue, fixtures in grey). Needs Pillow
(Debian's python3-pil); developers only.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

from PIL import Image, ImageDraw

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")
PALETTE = [(141, 211, 199), (255, 255, 179), (190, 186, 218), (251, 128, 114), (128, 177, 211), (253, 180, 98),
           (179, 222, 105), (252, 205, 229), (217, 217, 217), (188, 128, 189), (204, 235, 197), (255, 237, 111)]
SIZE = 600  # pixels per panel side


def draw_r2v(path):
    items = []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) >= 5:
                items.append((float(parts[0]), float(parts[1]), float(parts[2]), float(parts[3]), parts[4]))
    xs = [v for it in items for v in (it[0], it[2])]
    ys = [v for it in items for v in (it[1], it[3])]
    x0, y0, span = min(xs), min(ys), max(max(xs) - min(xs), max(ys) - min(ys), 1)
    s = (SIZE - 20) / span
    img = Image.new("RGB", (SIZE, SIZE), "white")
    d = ImageDraw.Draw(img)
    for ax, ay, bx, by, cat in items:
        p = [(10 + (ax - x0) * s, 10 + (ay - y0) * s), (10 + (bx - x0) * s, 10 + (by - y0) * s)]
        if cat == "wall":
            d.line(p, fill="black", width=3)
        elif cat == "door":
            d.line(p, fill="red", width=3)
        else:  # label and fixture boxes
            d.rectangle([min(p[0][0], p[1][0]), min(p[0][1], p[1][1]), max(p[0][0], p[1][0]), max(p[0][1], p[1][1])],
                        outline=(90, 90, 200))
            d.text((p[0][0] + 2, p[0][1] + 2), cat, fill=(40, 40, 160))
    return img


def draw_cubicasa(path):
    raster = Image.open(path)
    lut = [(255, 255, 255), (200, 230, 255), (0, 0, 0)] + PALETTE
    rgb = Image.new("RGB", raster.size, "white")
    px, out = raster.load(), rgb.load()
    for y in range(raster.size[1]):
        for x in range(raster.size[0]):
            out[x, y] = lut[px[x, y] % len(lut)]
    rgb.thumbnail((SIZE, SIZE))
    canvas = Image.new("RGB", (SIZE, SIZE), "white")
    canvas.paste(rgb, (0, 0))
    return canvas


def draw_layout(layout):
    pts = [p for r in layout["rooms"] for p in r["polygon"]]
    x0, y0 = min(p[0] for p in pts), min(p[1] for p in pts)
    span = max(max(p[0] for p in pts) - x0, max(p[1] for p in pts) - y0, 1e-6)
    s = (SIZE - 20) / span
    top = max(p[1] for p in pts)
    img = Image.new("RGB", (SIZE, SIZE), "white")
    d = ImageDraw.Draw(img)
    to_px = lambda p: (10 + (p[0] - x0) * s, 10 + (top - p[1]) * s)  # y up in metres, down in pixels
    for i, room in enumerate(layout["rooms"]):
        poly = [to_px(p) for p in room["polygon"]]
        d.polygon(poly, fill=PALETTE[i % len(PALETTE)], outline="black")
    for obj in layout.get("objects", []):
        box = obj.get("box", obj)
        cx, cy = box["center"][0], box["center"][1]
        w, h = box["size"][0] / 2, box["size"][1] / 2
        a, b = to_px((cx - w, cy + h)), to_px((cx + w, cy - h))
        d.rectangle([a, b], outline=(110, 110, 110))
    for door in layout.get("doors", []):
        c = to_px(door["position"])
        r = max(2, door["width"] * s / 2)
        d.ellipse([c[0] - r, c[1] - r, c[0] + r, c[1] + r], outline="blue" if door.get("kind") == "open" else "red",
                  width=2)
    for room in layout["rooms"]:
        n = len(room["polygon"])
        c = to_px((sum(p[0] for p in room["polygon"]) / n, sum(p[1] for p in room["polygon"]) / n))
        d.text(c, "/".join(room.get("types") or [room.get("type", "")]), fill="black")
    scale = layout.get("metadata", {}).get("scale_m_per_px")
    d.text((10, SIZE - 14), f"{len(layout['rooms'])} rooms, {span:.1f} m across, scale {scale}", fill="black")
    return img


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("source", choices=["r2v", "cubicasa"])
    p.add_argument("--count", type=int, default=10)
    p.add_argument("--out", default="plan-pairs")
    p.add_argument("--build", default="build")
    args = p.parse_args()
    folder = os.path.join(SHARED, "r2v_lifull_floorplan_vectors/annotations" if args.source == "r2v"
                          else "cubicasa5k_roomtype_rasters/annotation")
    if not os.path.isdir(folder):
        sys.exit(f"{folder} not found")
    os.makedirs(args.out, exist_ok=True)
    names = sorted(n for n in os.listdir(folder) if n.endswith(".txt" if args.source == "r2v" else ".png"))
    op = os.path.join(ROOT, args.build, "openplace")
    for name in names[:args.count]:
        path = os.path.join(folder, name)
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "layout.json")
            r = subprocess.run([op, "import", args.source, path, "--out", out, "--quiet"], capture_output=True, text=True)
            if r.returncode != 0:
                print(f"{name}: import failed: {r.stderr.strip()}")
                continue
            layout = json.load(open(out))
        left = draw_r2v(path) if args.source == "r2v" else draw_cubicasa(path)
        pair = Image.new("RGB", (2 * SIZE, SIZE), "white")
        pair.paste(left, (0, 0))
        pair.paste(draw_layout(layout), (SIZE, 0))
        target = os.path.join(args.out, os.path.splitext(name)[0] + ".png")
        pair.save(target)
        print(target)


if __name__ == "__main__":
    main()
