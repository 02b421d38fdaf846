#!/usr/bin/env python3
"""Convert an OpenAI CLIP or Long-CLIP PyTorch checkpoint to what `--encoder clip --model DIR` reads.

Run on a machine with PyTorch (Debian: python3-torch); openplace itself never needs it:

    python3 tools/convert_checkpoint.py CHECKPOINT.pt OUT_DIR [--bpe bpe_simple_vocab_16e6.txt.gz]

CHECKPOINT.pt is an OpenAI CLIP release (a TorchScript archive such as ViT-B-16.pt) or a Long-CLIP
checkpoint (a plain state dict such as longclip-B.pt). OUT_DIR receives model.safetensors (the state
dict, float32 or float16 as stored, OpenAI tensor names) and, from CLIP's BPE file, vocab.json and
merges.txt in the Hugging Face layout. Hugging Face CLIPModel directories need no conversion.
"""
import argparse
import gzip
import json
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import clip_common  # noqa: E402
from clip_common import bytes_to_unicode  # noqa: E402


def write_tokenizer(bpe_path, out):
    """CLIP's simple_tokenizer vocabulary: bytes, bytes + </w>, the first 48894 merges, two specials."""
    lines = gzip.open(bpe_path).read().decode("utf-8").split("\n")
    merges = [tuple(m.split()) for m in lines[1:49152 - 256 - 2 + 1]]
    vocab = list(bytes_to_unicode().values())
    vocab = vocab + [v + "</w>" for v in vocab] + ["".join(m) for m in merges] + ["<|startoftext|>", "<|endoftext|>"]
    json.dump({t: i for i, t in enumerate(vocab)}, open(os.path.join(out, "vocab.json"), "w"), ensure_ascii=False)
    with open(os.path.join(out, "merges.txt"), "w", encoding="utf-8") as f:
        f.write("#version: 0.2\n" + "".join(f"{a} {b}\n" for a, b in merges))


def load_state_dict(path):
    try:
        return torch.jit.load(path, map_location="cpu").state_dict()  # OpenAI releases are TorchScript
    except RuntimeError:
        sd = torch.load(path, map_location="cpu")
        return sd.get("state_dict", sd) if isinstance(sd, dict) else sd.state_dict()


def write_safetensors(path, tensors):
    arrays = {}
    for name, t in tensors.items():
        t = t.detach().contiguous().cpu()
        if t.dtype not in (torch.float32, torch.float16):
            t = t.float()
        arrays[name] = ("F16" if t.dtype == torch.float16 else "F32", list(t.shape), t.numpy().tobytes())
    clip_common.write_safetensors(path, arrays)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("checkpoint")
    p.add_argument("out")
    p.add_argument("--bpe", help="CLIP's bpe_simple_vocab_16e6.txt.gz (from the CLIP repository)")
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    sd = load_state_dict(args.checkpoint)
    # Buffers that are not weights (attention masks, input resolution, ...) are dropped.
    sd = {k: v for k, v in sd.items() if torch.is_tensor(v) and v.is_floating_point() and k not in ("attn_mask",)}
    missing = [k for k in ("visual.conv1.weight", "token_embedding.weight", "text_projection", "logit_scale") if k not in sd]
    if missing:
        sys.exit(f"{args.checkpoint}: not an OpenAI-layout CLIP state dict (missing {', '.join(missing)})")
    write_safetensors(os.path.join(args.out, "model.safetensors"), sd)
    if args.bpe:
        write_tokenizer(args.bpe, args.out)
    print(f"wrote {args.out}/model.safetensors ({len(sd)} tensors)" + (" and the tokenizer files" if args.bpe else ""))


if __name__ == "__main__":
    main()
