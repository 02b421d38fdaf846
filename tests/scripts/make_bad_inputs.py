#!/usr/bin/env python3
"""Writes tests/data/bad/: hostile and broken inputs that once crashed, hung, ate memory or gave wrong
answers, and manifest.json, which says for each file the command to run on it, the exit code it
must give and what its message must say. `Cli.BadInputsFailCleanly` runs them all.

    python3 tests/scripts/make_bad_inputs.py

Deterministic (the files are committed; rerunning rewrites the same bytes). Standard library only.
"""
import json
import os
import struct
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OUT = os.path.join(ROOT, "tests", "data", "bad")

PLY_XYZ = "ply\nformat {fmt} 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\n"


def write(name, data):
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def png_gray(width, height, value):
    """An 8-bit grey PNG of one value, compressed as far as deflate goes (a few hundred bytes per megapixel)."""
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    z = zlib.compressobj(9)
    row = b"\x00" + bytes([value]) * width
    data = b"".join(z.compress(row) for _ in range(height)) + z.flush()
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)) +
            chunk(b"IDAT", data) + chunk(b"IEND", b""))


def small_map(rows, embedding, file="embeddings.bin"):
    """A one-room map.json (lexical encoder, dimension 4) whose room reads `embedding` from a file of `rows` rows."""
    return json.dumps({
        "format": "openplace-map", "format_version": 2,
        "encoder": {"name": "lexical", "identity": "lexical/test", "dimension": 4, "logit_scale": 40.0},
        "lookup": {"aggregation": "max", "k": 3, "views_per_room": 2},
        "vocabulary": {"types": ["kitchen", "bedroom"], "templates": ["{}"]},
        "embeddings": {"file": file, "rows": rows, "dimension": 4, "dtype": "float32", "byte_order": "little"},
        "floors": [{"index": 0, "z_floor": 0.0, "z_ceiling": 2.5}],
        "rooms": [{"id": 1, "floor": 0, "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]], "embedding": embedding,
                   "views": 2, "informative": True}]}, indent=1)


def write_dir(name, files):
    """A folder of files; a value that is a tuple ("link", target) is a symbolic link (to committed weights)."""
    d = os.path.join(OUT, name)
    os.makedirs(d, exist_ok=True)
    for f, data in files.items():
        path = os.path.join(d, f)
        if os.path.lexists(path):
            os.remove(path)
        if isinstance(data, tuple):
            os.symlink(data[1], path)
        else:
            with open(path, "wb") as out:
                out.write(data if isinstance(data, bytes) else data.encode())


def safetensors(tensors):
    """A .safetensors file: {name: (dtype, shape, bytes)}."""
    header, blob = {}, b""
    for name, (dtype, shape, data) in tensors.items():
        header[name] = {"dtype": dtype, "shape": shape, "data_offsets": [len(blob), len(blob) + len(data)]}
        blob += data
    h = json.dumps(header).encode()
    return struct.pack("<Q", len(h)) + h + blob


def main():
    os.makedirs(OUT, exist_ok=True)
    cases = []

    def case(name, command, code, message, why):
        cases.append({"file": name, "command": command, "exit": code, "message": message, "why": why})

    # PLY: an element without properties and a count of 1e15 after the vertices (the reader once looped
    # for ever skipping it). It has nothing to read: the vertices are read and the file is fine.
    write("ply_empty_element_huge_count.ply",
          (PLY_XYZ.format(fmt="binary_little_endian", n=2) + "element junk 1000000000000000\nend_header\n").encode() +
          struct.pack("<6f", 0, 0, 0, 1, 1, 1))
    case("ply_empty_element_huge_count.ply", "info {file}", 0, "points: 2", "hung in SkipElement")
    # ASCII PLY with one value too many on a line (it once shifted every later point).
    write("ply_ascii_extra_value.ply", PLY_XYZ.format(fmt="ascii", n=2) + "end_header\n0 0 0 7\n1 1 1\n")
    case("ply_ascii_extra_value.ply", "info {file}", 1, "vertex 0 has more values than the header declares",
         "read as one stream of numbers")
    # Binary PLY with bytes past its declared vertices: read, with a warning.
    write("ply_trailing_data.ply", (PLY_XYZ.format(fmt="binary_little_endian", n=1) + "end_header\n").encode() +
          struct.pack("<3f", 1, 2, 3) + b"\x00" * 40)
    case("ply_trailing_data.ply", "info {file}", 0, "warning", "data past the count was ignored silently")
    # Non-finite coordinates: dropped and counted, never passed on.
    write("ply_non_finite.ply", PLY_XYZ.format(fmt="ascii", n=3) + "end_header\n0 0 0\nnan 1 1\n1 inf 1\n")
    case("ply_non_finite.ply", "info {file}", 0, "dropped 2 points with NaN or infinite coordinates",
         "NaN and infinities reached the maps")
    # A header that lies about its size.
    write("ply_count_beyond_file.ply", (PLY_XYZ.format(fmt="binary_little_endian", n=1000000000) +
                                        "end_header\n").encode() + struct.pack("<3f", 1, 2, 3))
    case("ply_count_beyond_file.ply", "info {file}", 1, "ply_count_beyond_file.ply", "allocated for a count the file cannot hold")
    # A 200-byte mesh with one 1,549 m triangle: sampling it at the default density would need gigabytes.
    write("mesh_huge_triangle.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
          "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
          "0 0 0\n1549 0 0\n0 1549 0\n3 0 1 2\n")
    case("mesh_huge_triangle.ply", "--max-memory 1G segment {file} --out {out}", 1, "memory budget",
         "reserved 5.8 GB for mesh sampling")
    # A tiny PNG of 12,000 x 12,000 pixels: segmenting it needs about 3.5 GB.
    write("map_huge.png", png_gray(12000, 12000, 254))
    case("map_huge.png", "--max-memory 1G segment {file} --resolution 0.05 --out {out}", 1, "memory budget",
         "a 439 KB PNG made segment use 8 GB and minutes")
    # A layout corner at -1e308 (synth once wrote "inf m^2" and NaN points with exit 0).
    write("layout_far_corner.json", json.dumps(
        {"rooms": [{"id": 1, "type": "kitchen", "polygon": [[-1e308, 0], [4, 0], [4, 3], [0, 3]]}]}))
    case("layout_far_corner.json", "synth --layout {file} --out {out}", 1, "rooms[0].polygon[0]",
         "NaN points and null in truth.json with exit 0")
    # Invalid JSON with a control byte: the message names the file and escapes the byte.
    write("layout_control_byte.json", b'{"rooms": [\x01')
    case("layout_control_byte.json", "synth --layout {file} --out {out}", 1, "invalid JSON",
         "raw parser messages and raw bytes on the terminal")
    # ASCII PCD whose last point is short.
    write("pcd_short_point.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
          "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n0 0 0\n1 1\n")
    case("pcd_short_point.pcd", "info {file}", 1, "pcd_short_point.pcd", "read past the values of a point")
    # Maps whose room rows lie (the first wrapped row + count past the bounds check and read the heap; the
    # second overflowed the size check to 0 with an empty file), point outside the map, or hold NaN.
    f32 = struct.pack("<8f", 1, 0, 0, 0, 0, 1, 0, 0)
    write_dir("map_row_overflow", {"map.json": small_map(2, {"row": 18446744073709551615, "rows": 1}),
                                   "embeddings.bin": f32})
    case("map_row_overflow", "query {file} kitchen --method top1", 1, "embedding rows out of range",
         "row + count wrapped past the bounds check (heap overflow in query)")
    write_dir("map_rows_overflow", {"map.json": small_map(4611686018427387904, {"row": 0, "rows": 1}),
                                    "embeddings.bin": b""})
    case("map_rows_overflow", "query {file} kitchen --method top1", 1, "map.json says 4611686018427387904 rows",
         "the size check overflowed to 0 (stack overflow in query)")
    write_dir("map_embeddings_elsewhere", {"map.json": small_map(1, {"row": 0, "rows": 1}, "../../../../../dev/zero"),
                                           "embeddings.bin": f32[:16]})
    case("map_embeddings_elsewhere", "query {file} kitchen --method top1", 1, "must be a file name in the map directory",
         "map.json could make query read any file")
    write_dir("map_nan_embeddings", {"map.json": small_map(2, {"row": 0, "rows": 2}),
                                     "embeddings.bin": struct.pack("<8f", *([float("nan")] * 8))})
    case("map_nan_embeddings", "query {file} kitchen --method top1", 1, "not finite",
         "every score null and room 1 returned with exit 0")
    # A safetensors tensor of shape [2^32, 2^32] (its element count overflowed a signed product).
    write("safetensors_huge_shape.safetensors", safetensors({"t": ("F32", [4294967296, 4294967296], b"")}))
    case("safetensors_huge_shape.safetensors", "embed --encoder clip --model {file} --text kitchen", 1, "does not fit",
         "TensorView::numel overflowed; Release exited 0")
    # An OpenAI checkpoint whose patch embedding is [536870912, 3, 0, 0] (the width computation overflowed).
    write("clip_openai_huge_conv.safetensors", safetensors({"visual.conv1.weight": ("F32", [536870912, 3, 0, 0], b"")}))
    case("clip_openai_huge_conv.safetensors", "embed --encoder clip --model {file} --text kitchen", 1,
         "clip_openai_huge_conv.safetensors", "overflowed the width computation")
    # CLIP config.json values that divided by zero (patch_size 0, or 1e-320 read as 0) or overflowed the
    # patch grid, beside the tiny committed weights (symbolic links into tests/data/clip).
    with open(os.path.join(ROOT, "tests", "data", "clip", "hf_quickgelu", "config.json")) as f:
        config = json.load(f)
    weights = os.path.join("..", "..", "clip", "hf_quickgelu")
    for name, key, value, message in [("clip_patch_zero", "patch_size", 0, "patch size"),
                                      ("clip_patch_denormal", "patch_size", 1e-320, "patch"),
                                      ("clip_image_huge", "image_size", 524288, "image size"),
                                      ("clip_image_negative", "image_size", -1e308, "image_size"),
                                      ("clip_image_twelve_digits", "image_size", 999999999999, "image_size")]:
        bad = json.loads(json.dumps(config))
        bad["vision_config"][key] = value
        write_dir(name, {"config.json": json.dumps(bad, indent=1),
                         "model.safetensors": ("link", os.path.join(weights, "model.safetensors")),
                         "vocab.json": ("link", os.path.join(weights, "vocab.json")),
                         "merges.txt": ("link", os.path.join(weights, "merges.txt"))})
        case(name, "embed --encoder clip --model {file} --text kitchen", 1, message,
             "%s %r in config.json crashed ClipModel::Load" % (key, value))
    with open(os.path.join(OUT, "manifest.json"), "w") as f:
        json.dump({"generated_by": "tests/scripts/make_bad_inputs.py", "cases": cases}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
