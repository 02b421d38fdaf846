"""Loads a scan with Open3D, segments it with openplace and plots the rooms with matplotlib.

    PYTHONPATH=build/python /usr/bin/python3 examples/segment_and_plot.py SCAN.ply rooms.png
    PYTHONPATH=build/python /usr/bin/python3 examples/segment_and_plot.py --synth 7 rooms.png

Needs Debian's python3-open3d and python3-matplotlib. With --synth SEED it first writes a synthetic
building (openplace.synth) to a temporary PLY, so that the example runs without a scan of your own.
"""
import argparse
import os
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import open3d as o3d  # noqa: E402

import openplace  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scan", nargs="?", help="a point cloud Open3D reads (.ply, .pcd)")
    parser.add_argument("out", help="the PNG to write")
    parser.add_argument("--synth", type=int, metavar="SEED", help="use a synthetic building instead of a scan")
    args = parser.parse_args()
    if args.synth is None and args.scan is None:
        parser.error("give a scan or --synth SEED")
    scan = args.scan
    if args.synth is not None:
        cloud, _ = openplace.synth(seed=args.synth, points=1_500_000, floors=1)
        scan = os.path.join(tempfile.mkdtemp(prefix="openplace-example-"), "scan.ply")
        cloud.write_ply(scan)

    pcd = o3d.io.read_point_cloud(scan)
    cloud = openplace.Cloud.from_open3d(pcd)
    seg = openplace.segment(cloud)
    print("%d floors, %d rooms" % (len(seg.floors), len(seg.rooms)))

    fig, axes = plt.subplots(1, len(seg.floors), figsize=(7 * len(seg.floors), 7), squeeze=False)
    for ax, floor in zip(axes[0], seg.floors):
        h, w = floor["combined"].shape
        x0, y0, cell = floor["origin"][0], floor["origin"][1], floor["cell_m"]
        # the border-enhanced map (Eq. 3) underneath, row 0 = lowest y
        ax.imshow(floor["combined"], cmap="Greys", origin="lower", extent=(x0, x0 + w * cell, y0, y0 + h * cell))
        rooms = [r for r in seg.rooms if r["floor"] == floor["index"]]
        colours = plt.cm.tab20(np.linspace(0, 1, max(len(rooms), 1)))
        for room, colour in zip(rooms, colours):
            poly = room["polygon"]
            ax.fill(poly[:, 0], poly[:, 1], color=colour, alpha=0.45)
            ax.plot(np.append(poly[:, 0], poly[0, 0]), np.append(poly[:, 1], poly[0, 1]), color=colour, lw=1.5)
            cx, cy = poly.mean(axis=0)
            ax.text(cx, cy, "%d\n%.1f m²" % (room["id"], room["area_m2"]), ha="center", va="center", fontsize=8)
        ax.set_title("floor %d: %d rooms" % (floor["index"], len(rooms)))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
