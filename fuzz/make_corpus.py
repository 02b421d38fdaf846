#!/usr/bin/env python3
"""Writes fuzz/corpus/<target>/: small valid inputs of every format a fuzz target reads, from which
libFuzzer starts (bench/fuzz.sh) and which ctest replays through every target (Fuzz.Replay.*).

    python3 fuzz/make_corpus.py --build build

Most seeds are written here byte by byte (standard library only); rooms.json, truth.json, map.json with
embeddings.bin and a calibration come from the openplace binary of --build on a tiny synthetic building.
Deterministic: rerunning rewrites the same files.
"""
import argparse
import json
import os
import shutil
import struct
import subprocess
import tempfile
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORPUS = os.path.join(ROOT, "fuzz", "corpus")
MARK = b"\n=====\n"
CLIP = os.path.join(ROOT, "tests", "data", "clip")


def write(target, name, data):
    os.makedirs(os.path.join(CORPUS, target), exist_ok=True)
    with open(os.path.join(CORPUS, target, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def read(path):
    with open(path, "rb") as f:
        return f.read()


def points(n=40):
    """A small room: floor, four walls, a ceiling; deterministic."""
    out = []
    for i in range(n):
        t = i / n
        out.append((4 * t, 3 * ((i * 7) % n) / n, 0.0 if i % 3 == 0 else 2.5 * ((i * 11) % n) / n))
    return out


def png(width, height, color_type, rows):
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    raw = b"".join(b"\x00" + r for r in rows)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, color_type, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def map_pixels(w=24, h=16):
    """A 2D map: a wall border (0), free inside (254), an unknown strip (205), a wall with a door."""
    rows = []
    for y in range(h):
        row = bytearray()
        for x in range(w):
            v = 254
            if x in (0, w - 1) or y in (0, h - 1) or (x == 12 and not 6 <= y <= 8):
                v = 0
            if y == h - 2 and x > 18:
                v = 205
            row.append(v)
        rows.append(bytes(row))
    return w, h, rows


def clouds():
    pts = points()
    n = len(pts)
    ply_head = "ply\nformat {fmt} 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\n"
    write("ply", "ascii.ply", ply_head.format(fmt="ascii", n=n) + "end_header\n" +
          "".join("%g %g %g\n" % p for p in pts))
    rgbl = (ply_head.format(fmt="binary_little_endian", n=n) + "property uchar red\nproperty uchar green\n"
            "property uchar blue\nproperty int label\nend_header\n").encode()
    rgbl += b"".join(struct.pack("<3f3Bi", *p, i % 256, 128, 7, i % 4) for i, p in enumerate(pts))
    write("ply", "binary_rgb_label.ply", rgbl)
    be = (ply_head.format(fmt="binary_big_endian", n=n).replace("float", "double") + "end_header\n").encode()
    be += b"".join(struct.pack(">3d", *p) for p in pts)
    write("ply", "binary_big_endian_double.ply", be)
    mesh = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n")
    write("ply", "mesh_ascii.ply", mesh)
    bmesh = ("ply\nformat binary_little_endian 1.0\ncomment a quad as one face\nelement vertex 4\n"
             "property float x\nproperty float y\nproperty float z\nelement face 1\n"
             "property list uchar uint vertex_indices\nend_header\n").encode()
    bmesh += b"".join(struct.pack("<3f", *v) for v in [(0, 0, 0), (2, 0, 0), (2, 0, 2), (0, 0, 2)])
    bmesh += struct.pack("<B4I", 4, 0, 1, 2, 3)
    write("ply", "mesh_binary_quad.ply", bmesh)

    pcd_head = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
                "WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n")
    rgb = [struct.unpack("<f", struct.pack("<I", (i * 2654435761) & 0xFFFFFF))[0] for i in range(n)]
    write("pcd", "ascii.pcd", pcd_head.format(n=n, data="ascii") +
          "".join("%g %g %g %r\n" % (p + (0.0,)) for p in pts))
    write("pcd", "binary.pcd", pcd_head.format(n=n, data="binary").encode() +
          b"".join(struct.pack("<3ff", *p, c) for p, c in zip(pts, rgb)))
    # binary_compressed: fields stored one after the other, LZF-compressed; written as literal runs
    # (control bytes 0-31), which every LZF decoder must accept.
    raw = b"".join(b"".join(struct.pack("<f", (p + (c,))[k]) for p, c in zip(pts, rgb)) for k in range(4))
    lzf = b"".join(bytes([len(raw[i:i + 32]) - 1]) + raw[i:i + 32] for i in range(0, len(raw), 32))
    write("pcd", "binary_compressed.pcd", pcd_head.format(n=n, data="binary_compressed").encode() +
          struct.pack("<II", len(lzf), len(raw)) + lzf)
    lab = ("VERSION .7\nFIELDS x y z label\nSIZE 8 8 8 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\n"
           "POINTS 3\nDATA ascii\n1 2 3 0\n4 5 6 1\n7 8 9 2\n")
    write("pcd", "ascii_double_label.pcd", lab)

    write("xyz", "plain.xyz", b"\x00" + "".join("%g %g %g\n" % p for p in pts).encode())
    write("xyz", "header_rgb.csv", b"\x01" + ("x,y,z,r,g,b\n" + "".join(
        "%g,%g,%g,%d,%d,%d\n" % (p + (i % 256, 3, 200)) for i, p in enumerate(pts))).encode())
    write("xyz", "comments.txt", b"\x02" + "# exported\n1 2 3\n\n4 5 6 # a point\n7;8;9\n".encode())
    write("xyz", "survey.pts", b"\x03" + "3\n651234.125 5412345.5 101.25 -1200 10 20 30\n"
          "651235.0 5412346.0 101.5 -1100 11 21 31\n651236.0 5412347.0 102.0 -1000 12 22 32\n".encode())
    write("xyz", "rgb.xyzrgb", b"\x04" + "0 0 0 0.5 0.5 0.5\n1 1 1 1 0 0\n".encode())


def maps2d():
    w, h, rows = map_pixels()
    pgm = b"P5\n# a map\n%d %d\n255\n" % (w, h) + b"".join(rows)
    pgm_ascii = ("P2\n%d %d\n255\n" % (w, h) + "\n".join(" ".join(str(v) for v in r) for r in rows) + "\n").encode()
    gray = png(w, h, 0, rows)
    rgb = png(w, h, 2, [bytes(v for v in r for _ in range(3)) for r in rows])
    write("map_image", "map.pgm", pgm)
    write("map_image", "map_ascii.pgm", pgm_ascii)
    write("map_image", "map_gray.png", gray)
    write("map_image", "map_rgb.png", rgb)
    yaml = ("image: map.pgm\nresolution: 0.050000\norigin: [-1.0, -2.5, 0.0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n# map_server\n").encode()
    write("map_yaml", "pgm.yaml", yaml + MARK + pgm)
    write("map_yaml", "png.yaml", b"image: map.png\nresolution: 0.1\norigin: [0, 0, 1.57]\nnegate: 1\n" + MARK + gray)


def texts():
    write("instructions", "bank.jsonl", read(os.path.join(ROOT, "data", "instructions", "kitchen.jsonl"))[:4000]
          .rsplit(b"\n", 1)[0] + b"\n")
    write("score_lines", "scores.jsonl", '{"scores": [0.6, 0.3, 0.1], "truth": [1]}\n\n'
          '{"scores": [0.25, 0.25, 0.5], "truth": [0, 2]}\n{"scores": [1.0]}\n')
    for i, body in enumerate(['{"instruction": "I am feeling hungry"}',
                              '{"instruction": "time to sleep", "method": "cp", "alpha": 0.2, "coverage": "all"}',
                              '{"instruction": "toilet", "alpha": "best", "randomized": true, "seed": 7, "method": "raps"}',
                              '{"instruction": "caf\u00e9 \u2615", "method": "top1"}']):
        write("query_request", "q%d.json" % i, body)
    tok = os.path.join(CLIP, "hf_quickgelu")
    write("tokenizer", "clip.txt", read(os.path.join(tok, "vocab.json")) + MARK + read(os.path.join(tok, "merges.txt")) +
          MARK + "A photo of a KITCHEN, with   two chairs!  caf\u00e9 123 it's".encode())
    for name in ("hf_quickgelu", "hf_gelu_f16_sharded"):
        write("clip_config", name + ".json", read(os.path.join(CLIP, name, "config.json")))


def safetensors(tensors, metadata=None):
    header, blob = {}, b""
    if metadata:
        header["__metadata__"] = metadata
    for name, (dtype, shape, data) in tensors.items():
        header[name] = {"dtype": dtype, "shape": shape, "data_offsets": [len(blob), len(blob) + len(data)]}
        blob += data
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * (-len(h) % 8)
    return struct.pack("<Q", len(h)) + h + blob


def weights():
    f32 = struct.pack("<6f", 1, -2, 3.5, 0, 1e-3, 7)
    f16 = struct.pack("<4H", 0x3C00, 0xC000, 0x0001, 0x7C00)
    bf16 = struct.pack("<3H", 0x3F80, 0xBF80, 0x7FC0)
    st = safetensors({"a.weight": ("F32", [2, 3], f32), "b": ("F16", [4], f16), "c": ("BF16", [3, 1], bf16),
                      "empty": ("F32", [0, 5], b"")}, {"format": "pt"})
    write("safetensors", "mixed.safetensors", st)
    index = json.dumps({"metadata": {"total_size": 24}, "weight_map": {"a.weight": "shard-1.safetensors",
                                                                       "b": "shard-1.safetensors"}}, indent=1)
    write("safetensors_index", "index.txt", index.encode() + MARK + safetensors(
        {"a.weight": ("F32", [2, 3], f32), "b": ("F16", [4], f16)}))


def from_binary(build):
    exe = os.path.join(build, "openplace")
    tmp = tempfile.mkdtemp(prefix="openplace-corpus-")
    try:
        run = lambda *a: subprocess.run([exe, *a, "--quiet"], check=True, stdout=subprocess.DEVNULL)
        maps, truths = [], []
        for seed in (1, 2):
            b, m = os.path.join(tmp, "b%d" % seed), os.path.join(tmp, "m%d" % seed)
            run("synth", "--seed", str(seed), "--points", "20000", "--rooms-per-floor", "4", "--out", b)
            run("build", "--no-snapshots", "--views", "2", "--rooms", os.path.join(b, "truth.json"),
                os.path.join(b, "scan.ply"), "--out", m)
            maps.append(m)
            truths.append(os.path.join(b, "truth.json"))
        run("segment", os.path.join(tmp, "b1", "scan.ply"), "--out", os.path.join(tmp, "seg"))
        write("layout", "truth.json", read(truths[0]))
        write("layout", "rooms.json", read(os.path.join(tmp, "seg", "rooms.json")))
        # The map with its embeddings cut to their first 16 dimensions (8 rows of 4096 floats are 131 KB).
        doc = json.loads(read(os.path.join(maps[0], "map.json")))
        dim, rows = doc["embeddings"]["dimension"], doc["embeddings"]["rows"]
        blob = read(os.path.join(maps[0], "embeddings.bin"))
        doc["embeddings"]["dimension"] = doc["encoder"]["dimension"] = 16
        doc["source"] = "scan.ply"
        small = b"".join(blob[4 * dim * r:4 * dim * r + 64] for r in range(rows))
        write("map", "map.txt", json.dumps(doc, indent=1).encode() + MARK + small)
        cal = os.path.join(tmp, "calibration.json")
        run("calibrate", "--maps", *maps, "--truth", *truths, "--instructions",
            os.path.join(ROOT, "data", "instructions", "bathroom.jsonl"), "--out", cal)
        # The type texts (9 rows of 4096 numbers, about 1 MB) cut to their 16 largest entries a row, so that
        # the seed stays small enough for the fuzzer to mutate.
        doc = json.loads(read(cal))
        doc["type_texts"]["rows"] = [sorted(row, key=lambda e: -abs(e[1]))[:16] for row in doc["type_texts"]["rows"]]
        doc["sources"] = ["m1", "m2"]
        write("calibration", "calibration.json", json.dumps(doc, indent=1))
    finally:
        shutil.rmtree(tmp)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build", default=os.path.join(ROOT, "build"), help="build folder with the openplace binary")
    args = parser.parse_args()
    if os.path.isdir(CORPUS):
        shutil.rmtree(CORPUS)
    clouds()
    maps2d()
    texts()
    weights()
    from_binary(args.build)
    for target in sorted(os.listdir(CORPUS)):
        files = os.listdir(os.path.join(CORPUS, target))
        print("%-18s %2d seeds, %7d bytes" % (target, len(files),
              sum(os.path.getsize(os.path.join(CORPUS, target, f)) for f in files)))


if __name__ == "__main__":
    main()
