#!/usr/bin/env python3
"""ctest: Open3D reads openplace's synthetic PLY with the same point count and
the same first coordinates. Exits 77 (skipped) when Open3D is not installed."""
import json
import os
import subprocess
import sys
import tempfile

try:
    import numpy as np
    import open3d as o3d
except ImportError:
    print("Open3D is not installed (apt-get install python3-open3d): skipped")
    sys.exit(77)

openplace = sys.argv[1]
with tempfile.TemporaryDirectory() as out:
    subprocess.run([openplace, "synth", "--quiet", "--seed", "3", "--points", "50000", "--out", out], check=True)
    ply = os.path.join(out, "scan.ply")
    info = json.loads(subprocess.run([openplace, "info", "--json", ply], check=True, capture_output=True,
                                     text=True).stdout)
    pc = o3d.io.read_point_cloud(ply)
    n = len(pc.points)
    print(f"openplace: {info['points']} points, Open3D: {n} points")
    assert n == info["points"] == 50000, (n, info["points"])
    pts = np.asarray(pc.points)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    assert np.allclose(lo, info["bounds"]["min"], atol=1e-4), (lo, info["bounds"]["min"])
    assert np.allclose(hi, info["bounds"]["max"], atol=1e-4), (hi, info["bounds"]["max"])
    assert pc.has_colors()
print("ok")
