"""Helpers shared by the CLIP tools: CLIP's byte table and a safetensors writer (no extra packages)."""
import json
import os
import struct


def bytes_to_unicode():
    """GPT-2 / CLIP byte -> printable character table, as a dict byte -> str."""
    bs = list(range(ord("!"), ord("~") + 1)) + list(range(ord("\xa1"), ord("\xac") + 1)) + list(range(ord("\xae"), ord("\xff") + 1))
    cs = bs[:]
    n = 0
    for b in range(256):
        if b not in bs:
            bs.append(b)
            cs.append(256 + n)
            n += 1
    return dict(zip(bs, [chr(c) for c in cs]))


def write_safetensors(path, arrays):
    """arrays: name -> (dtype "F32" | "F16", shape list, raw little-endian bytes). Written atomically,
    data 8-byte aligned, tensors in name order."""
    header, blobs, offset = {}, [], 0
    for name in sorted(arrays):
        dtype, shape, data = arrays[name]
        header[name] = {"dtype": dtype, "shape": list(shape), "data_offsets": [offset, offset + len(data)]}
        blobs.append(data)
        offset += len(data)
    text = json.dumps(header).encode()
    text += b" " * ((8 - (len(text) + 8) % 8) % 8)
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text)
        for b in blobs:
            f.write(b)
    os.replace(tmp, path)
