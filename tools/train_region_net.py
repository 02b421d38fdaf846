#!/usr/bin/env python3
"""Trains the learned room detector's network on the CPU with Debian's python3-torch.

    /usr/bin/python3 tools/train_region_net.py --data DIR --out data/models/region_net [--steps 6000]

DIR is what tools/make_region_dataset.py wrote. The network is a small U-Net (docs/SEGMENTATION.md,
"Learned detector"): four 2 x 2 max-pool levels, two 3 x 3 convolutions (batch norm, ReLU) per level,
nearest-neighbour upsampling with skip connections, and a 1 x 1 head with four classes per cell
(outside, interior, boundary, door opening) at 0.1 m. Training: random 128 x 128 crops, the eight
flips and rotations, and, for a quarter of the crops, the maps replaced by what a 2D occupancy map
gives (density, border and combined the same binary image), so that one network reads scans and 2D maps.
Class-weighted cross-entropy, Adam with a cosine schedule, fixed seeds.

Writes OUT/model.safetensors (batch norm folded into the convolutions, float32), OUT/manifest.json
(architecture, training data, split, command, validation scores per evaluation) and OUT/curve.json.
`--fixture FILE` instead writes a tiny random network with the same architecture code and its outputs
on a fixed input, for the C++ forward test.
"""
import argparse
import json
import math
import os
import struct
import sys
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

CLASSES = ["outside", "interior", "boundary", "door"]
CHANNELS = ["density", "border", "combined", "footprint"]


class Block(nn.Sequential):
    def __init__(self, cin, cout):
        super().__init__(nn.Conv2d(cin, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
                         nn.Conv2d(cout, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class RegionNet(nn.Module):
    """U-Net: widths[0..L] per level; L = len(widths) - 1 poolings."""

    def __init__(self, widths, inputs=len(CHANNELS), classes=len(CLASSES)):
        super().__init__()
        self.widths = list(widths)
        self.down = nn.ModuleList()
        cin = inputs
        for w in widths:
            self.down.append(Block(cin, w))
            cin = w
        self.up = nn.ModuleList()
        for level in range(len(widths) - 2, -1, -1):
            self.up.append(Block(cin + widths[level], widths[level]))
            cin = widths[level]
        self.head = nn.Conv2d(cin, classes, 1)

    def forward(self, x):
        skips = []
        for i, block in enumerate(self.down):
            if i > 0:
                x = F.max_pool2d(x, 2)
            x = block(x)
            skips.append(x)
        for j, block in enumerate(self.up):
            skip = skips[len(skips) - 2 - j]
            x = F.interpolate(x, scale_factor=2, mode="nearest")
            x = block(torch.cat([x, skip], 1))
        return self.head(x)


def folded_tensors(net):
    """Per convolution (in forward order) a weight (cout, cin, k, k) and a bias, batch norm folded in."""
    out = {}
    blocks = [("down.%d" % i, b) for i, b in enumerate(net.down)] + [("up.%d" % j, b) for j, b in enumerate(net.up)]
    for name, block in blocks:
        for k, (conv, bn) in enumerate([(block[0], block[1]), (block[3], block[4])]):
            scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
            out["%s.conv%d.weight" % (name, k)] = (conv.weight * scale[:, None, None, None]).detach()
            out["%s.conv%d.bias" % (name, k)] = (bn.bias - bn.running_mean * scale).detach()
    out["head.weight"] = net.head.weight.detach()
    out["head.bias"] = net.head.bias.detach()
    return out


def write_safetensors(path, tensors, metadata):
    header, blobs, offset = {"__metadata__": metadata}, [], 0
    for name in sorted(tensors):
        a = tensors[name].contiguous().cpu().numpy().astype("<f4")
        header[name] = {"dtype": "F32", "shape": list(a.shape), "data_offsets": [offset, offset + a.nbytes]}
        blobs.append(a.tobytes())
        offset += a.nbytes
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * ((8 - len(h) % 8) % 8)
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(struct.pack("<Q", len(h)))
        f.write(h)
        for b in blobs:
            f.write(b)
    os.replace(tmp, path)


def load_split(data, split):
    index = json.load(open(os.path.join(data, "index.json")))
    items = []
    for f in index["files"]:
        if f["split"] != split:
            continue
        z = np.load(os.path.join(data, f["file"]))
        items.append((z["x"], z["y"], f["source"]))
    return items


def as_2d_map(x, rng):
    """What a 2D occupancy map gives: one binary obstacle image in the density, border and combined channels."""
    thr = rng.uniform(40, 140)
    occ = ((x[2] >= thr) | (x[1] > 0)).astype(np.uint8) * 255
    return np.stack([occ, occ, occ, x[3]])


def crop(x, y, size, rng):
    c, h, w = x.shape
    ph, pw = max(0, size - h), max(0, size - w)
    if ph or pw:
        x = np.pad(x, ((0, 0), (0, ph), (0, pw)))
        y = np.pad(y, ((0, ph), (0, pw)))
        h, w = y.shape
    i, j = rng.integers(0, h - size + 1), rng.integers(0, w - size + 1)
    return x[:, i:i + size, j:j + size], y[i:i + size, j:j + size]


def batch(items, size, count, rng):
    xs, ys = [], []
    for _ in range(count):
        x, y, _ = items[rng.integers(len(items))]
        x, y = crop(x, y, size, rng)
        if rng.random() < 0.25:
            x = as_2d_map(x, rng)
        k = int(rng.integers(4))
        x, y = np.rot90(x, k, axes=(1, 2)), np.rot90(y, k)
        if rng.random() < 0.5:
            x, y = x[:, :, ::-1], y[:, ::-1]
        xs.append(np.ascontiguousarray(x))
        ys.append(np.ascontiguousarray(y))
    return torch.from_numpy(np.stack(xs)).float() / 255.0, torch.from_numpy(np.stack(ys)).long()


def pad_to(x, multiple):
    h, w = x.shape[-2:]
    return F.pad(x, (0, (-w) % multiple, 0, (-h) % multiple))


def evaluate(net, items, multiple):
    """Pixel accuracy, per-class F1 and the mean loss over whole floors."""
    net.eval()
    tp, fp, fn = np.zeros(4), np.zeros(4), np.zeros(4)
    loss, cells = 0.0, 0
    with torch.no_grad():
        for x, y, _ in items:
            t = pad_to(torch.from_numpy(x[None]).float() / 255.0, multiple)
            logits = net(t)[0, :, :y.shape[0], :y.shape[1]]
            yt = torch.from_numpy(y.astype(np.int64))
            loss += float(F.cross_entropy(logits[None], yt[None], reduction="sum"))
            cells += y.size
            pred = logits.argmax(0).numpy()
            for k in range(4):
                tp[k] += np.sum((pred == k) & (y == k))
                fp[k] += np.sum((pred == k) & (y != k))
                fn[k] += np.sum((pred != k) & (y == k))
    net.train()
    f1 = 2 * tp / np.maximum(2 * tp + fp + fn, 1)
    return {"loss": loss / max(cells, 1), **{"f1_" + c: float(v) for c, v in zip(CLASSES, f1)}}


def write_fixture(path, widths):
    torch.manual_seed(7)
    net = RegionNet(widths)
    with torch.no_grad():  # non-trivial batch norm statistics, so that folding is tested
        for m in net.modules():
            if isinstance(m, nn.BatchNorm2d):
                m.running_mean.uniform_(-0.2, 0.2)
                m.running_var.uniform_(0.5, 2.0)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
    net.eval()
    g = torch.Generator().manual_seed(3)
    x = torch.rand(1, len(CHANNELS), 22, 37, generator=g)  # not a multiple of 2^levels: padded as in C++
    with torch.no_grad():
        y = net(pad_to(x, 2 ** (len(widths) - 1)))[:, :, :22, :37]
    tensors = folded_tensors(net)
    tensors["fixture.input"] = x[0]
    tensors["fixture.logits"] = y[0]
    write_safetensors(path, tensors, {"widths": ",".join(map(str, widths)), "format": "openplace-region-net"})
    print("fixture: %s, %d parameters, logits %s" % (path, sum(p.numel() for p in net.parameters()), tuple(y.shape)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data")
    ap.add_argument("--out")
    ap.add_argument("--widths", default="16,32,48,64,96")
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--crop", type=int, default=128)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--eval-every", type=int, default=500)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--fixture", help="write a tiny random network and its outputs here instead of training")
    args = ap.parse_args()
    widths = [int(w) for w in args.widths.split(",")]
    torch.set_num_threads(args.threads)
    if args.fixture:
        write_fixture(args.fixture, widths)
        return 0
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    t0 = time.time()
    train, val = load_split(args.data, "train"), load_split(args.data, "val")
    print("data: %d train floors, %d val floors (%.0f s)" % (len(train), len(val), time.time() - t0), flush=True)
    net = RegionNet(widths)
    params = sum(p.numel() for p in net.parameters())
    # Boundary and door cells are few but are what separates rooms.
    weight = torch.tensor([1.0, 1.0, 3.0, 4.0])
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda s: 0.5 * (1 + math.cos(math.pi * min(s, args.steps) / args.steps)))
    multiple = 2 ** (len(widths) - 1)
    cell_m = json.load(open(os.path.join(args.data, "index.json")))["cell_m"]
    metadata = {"widths": ",".join(map(str, widths)), "format": "openplace-region-net", "cell_m": str(cell_m)}
    curve = []
    os.makedirs(args.out, exist_ok=True)
    running, t_train = 0.0, time.time()
    for step in range(1, args.steps + 1):
        x, y = batch(train, args.crop, args.batch, rng)
        loss = F.cross_entropy(net(x), y, weight=weight)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        running += float(loss)
        if step % args.eval_every == 0 or step == args.steps:
            scores = evaluate(net, val, multiple)
            entry = {"step": step, "train_loss": running / args.eval_every, "minutes": (time.time() - t_train) / 60,
                     **{"val_" + k: v for k, v in scores.items()}}
            curve.append(entry)
            running = 0.0
            print(json.dumps(entry), flush=True)
            # The network so far, so that a long run can be looked at (and used) before it ends.
            write_safetensors(os.path.join(args.out, "model.safetensors"), folded_tensors(net), metadata)
    net.eval()
    index = json.load(open(os.path.join(args.data, "index.json")))
    manifest = {
        "format": "openplace-region-net", "format_version": 1, "widths": widths, "inputs": CHANNELS,
        "classes": CLASSES, "cell_m": index["cell_m"], "parameters": params,
        "training_data": {"made_by": "tools/make_region_dataset.py", "sources": ["r2v", "cubicasa"],
                          "variants": index["variants"], "split_rule": index["split_rule"],
                          "train_floors": len(train), "val_floors": len(val),
                          "command": index.get("command"), "seconds": index.get("seconds"),
                          "cells": index.get("cells")},
        "command": "tools/train_region_net.py --data DATA --out OUT --widths %s --steps %d --batch %d --crop %d "
                   "--lr %g --seed %d" % (args.widths, args.steps, args.batch, args.crop, args.lr, args.seed),
        "training_minutes": round((time.time() - t_train) / 60, 1), "threads": args.threads,
        "validation": curve[-1] if curve else {},
    }
    write_safetensors(os.path.join(args.out, "model.safetensors"), folded_tensors(net), metadata)
    with open(os.path.join(args.out, "curve.json"), "w") as f:
        json.dump(curve, f, indent=1)
    with open(os.path.join(args.out, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    print("wrote %s (%d parameters, %.1f min)" % (args.out, params, manifest["training_minutes"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
