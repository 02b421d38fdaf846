#!/usr/bin/env python3
"""Tiny CLIP fixtures for the native CLIP encoder's tests (issue 6).

Run by developers, not by CI (needs Debian's python3-torch and python3-pil):

    /usr/bin/python3 tools/make_clip_fixtures.py [--out tests/data/clip]

Builds tiny random CLIP models in the layouts users bring, writes them as
safetensors with their tokenizer files, and writes the reference outputs of a
forward pass written here from the published architecture in plain torch,
independently of the C++ code:

- hf_quickgelu:  Hugging Face CLIPModel naming, config.json, quick_gelu, float32.
- hf_gelu_f16_sharded: HF naming, hidden_act gelu, float16 weights in two shards
  with model.safetensors.index.json.
- openai:        OpenAI state-dict naming (visual.conv1, resblocks, in_proj ...).
- longclip:      OpenAI naming, context 248, positional_embedding_res used for
  positions from 20 on (as Long-CLIP's model code does).

Each folder gets reference.json: the texts and their token ids, the images
(PNG files beside it) and their preprocessed pixels, and the projected (not
normalised) text and image embeddings, plus logit_scale.
"""
import argparse
import json
import math
import os
import sys

import numpy as np
import torch
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import clip_common  # noqa: E402

MEAN = (0.48145466, 0.4578275, 0.40821073)
STD = (0.26862954, 0.26130258, 0.27577711)
TEXTS = ["a photo of a kitchen", "I'm feeling hungry!", "time to sleep", "", "where is the bathroom? " * 20]


# ---------------------------------------------------------------- tokenizer
from clip_common import bytes_to_unicode  # noqa: E402


def tiny_bpe(corpus, merges_wanted=120):
    """A byte-level BPE vocabulary learnt on a small corpus, in CLIP's layout."""
    import re
    b2u = bytes_to_unicode()
    vocab = list(b2u.values())
    vocab = vocab + [v + "</w>" for v in vocab]
    words = {}
    for text in corpus:
        for w in re.findall(r"[a-z]+|[0-9]|[^\sa-z0-9]+", text.lower()):
            sym = tuple(b2u[b] for b in w.encode("utf-8"))
            sym = sym[:-1] + (sym[-1] + "</w>",)
            words[sym] = words.get(sym, 0) + 1
    merges = []
    for _ in range(merges_wanted):
        pairs = {}
        for w, n in words.items():
            for a, b in zip(w, w[1:]):
                pairs[(a, b)] = pairs.get((a, b), 0) + n
        if not pairs:
            break
        best = max(sorted(pairs), key=lambda p: pairs[p])
        merges.append(best)
        vocab.append(best[0] + best[1])
        new = {}
        for w, n in words.items():
            out, i = [], 0
            while i < len(w):
                if i + 1 < len(w) and (w[i], w[i + 1]) == best:
                    out.append(w[i] + w[i + 1])
                    i += 2
                else:
                    out.append(w[i])
                    i += 1
            new[tuple(out)] = new.get(tuple(out), 0) + n
        words = new
    vocab += ["<|startoftext|>", "<|endoftext|>"]
    return {t: i for i, t in enumerate(vocab)}, merges


def tokenize(text, vocab, merges, context):
    """CLIP's simple_tokenizer on this vocabulary: html unescape, whitespace clean, lower, CLIP's
    pattern with the `regex` module's Unicode classes (as simple_tokenizer.py does), BPE."""
    import html
    import re
    import regex
    b2u = bytes_to_unicode()
    ranks = {m: i for i, m in enumerate(merges)}
    text = html.unescape(html.unescape(text)).strip()
    text = re.sub(r"\s+", " ", text).strip().lower()
    ids = [vocab["<|startoftext|>"]]
    pat = regex.compile(r"""<\|startoftext\|>|<\|endoftext\|>|'s|'t|'re|'ve|'m|'ll|'d|[\p{L}]+|[\p{N}]|[^\s\p{L}\p{N}]+""",
                        regex.IGNORECASE)
    for piece in regex.findall(pat, text):
        word = [b2u[b] for b in piece.encode("utf-8")]
        word[-1] += "</w>"
        while len(word) > 1:
            pairs = [(ranks.get((a, b), 1 << 30), i) for i, (a, b) in enumerate(zip(word, word[1:]))]
            rank, _ = min(pairs)
            if rank == 1 << 30:
                break
            a, b = merges[rank]
            out, i = [], 0
            while i < len(word):
                if i + 1 < len(word) and word[i] == a and word[i + 1] == b:
                    out.append(a + b)
                    i += 2
                else:
                    out.append(word[i])
                    i += 1
            word = out
        ids += [vocab[w] for w in word]
    ids.append(vocab["<|endoftext|>"])
    if len(ids) > context:
        ids = ids[:context]
        ids[-1] = vocab["<|endoftext|>"]
    return ids + [0] * (context - len(ids))


def tokenizer_strings():
    """Varied strings for the tokenizer test: punctuation, numbers, contractions, non-ASCII, emoji, long text."""
    import random
    rnd = random.Random(11)
    base = ["I'm feeling hungry", "Where's the bathroom?!", "we'll cook at 7:30pm, won't we?", "don't", "they've", "I'd",
            "room #2b -- left", "100% sure...", "e-mail: a.b@c.de", "x^2 + y_1 = 3.14159", "tab\tand\nnewline",
            "   leading and trailing   ", "Tom &amp; Jerry &lt;3", "&#233;t&#xE9;", "Café crème brûlée", "naïve façade",
            "Straße", "ÉCOLE", "日本語のテキスト", "привет мир", "γειά σου κόσμε", "עברית", "مرحبا", "हिन्दी",
            "emoji 😀🍕🚽🛏️", "👍🏽 thumbs", "mixed123numbers456", "١٢٣ arabic digits", "Ⅻ roman", "½ cup",
            "CAPS LOCK ON", "camelCaseWord", "snake_case_word", "kebab-case-word", "'quoted'", "\"double\"",
            "a" * 300, "the kitchen " * 40, "", "!!!", "...", "'s's's", "<|endoftext|>", "<|startoftext|>hi"]
    alphabet = list("abcdefghijklmnopqrstuvwxyz   ,.!?'-0123456789") + ["é", "ß", "日", "😀", "ä", "ñ", "ø", "Ω"]
    while len(base) < 220:
        base.append("".join(rnd.choice(alphabet) for _ in range(rnd.randint(1, 40))))
    return base


# ---------------------------------------------------------------- images
def make_images(folder):
    rng = np.random.default_rng(7)
    images = []
    h, w = 30, 45
    grad = np.zeros((h, w, 3), np.uint8)
    grad[..., 0] = np.linspace(0, 255, w)[None, :]
    grad[..., 1] = np.linspace(255, 0, h)[:, None]
    grad[..., 2] = 128
    images.append(("gradient.png", grad))
    images.append(("noise.png", rng.integers(0, 256, (64, 50, 3), dtype=np.uint8)))
    check = ((np.add.outer(np.arange(32) // 4, np.arange(32) // 4) % 2) * 255).astype(np.uint8)
    images.append(("checker.png", np.stack([check, 255 - check, check], -1)))
    names = []
    for name, a in images:
        Image.fromarray(a).save(os.path.join(folder, name))
        names.append(name)
    return names


def preprocess(path, size):
    """CLIP's transform: shortest side to `size` (PIL bicubic, antialiased), centre crop, mean/std."""
    img = Image.open(path).convert("RGB")
    w, h = img.size
    # torchvision.transforms.Resize(size): the shorter side becomes size, the longer int(size * long / short).
    nw, nh = (size, int(size * h / w)) if w <= h else (int(size * w / h), size)
    img = img.resize((nw, nh), Image.BICUBIC)
    left = int(round((nw - size) / 2.0))
    top = int(round((nh - size) / 2.0))
    img = img.crop((left, top, left + size, top + size))
    x = torch.tensor(np.asarray(img), dtype=torch.float32).permute(2, 0, 1) / 255.0
    return (x - torch.tensor(MEAN)[:, None, None]) / torch.tensor(STD)[:, None, None]


# ---------------------------------------------------------------- the reference model
def act(x, kind):
    return x * torch.sigmoid(1.702 * x) if kind == "quick_gelu" else torch.nn.functional.gelu(x)


def block(x, p, heads, kind, eps, causal):
    """Pre-norm residual attention block (CLIP): x + attn(ln1(x)); x + mlp(ln2(x))."""
    n, d = x.shape
    hd = d // heads
    y = torch.nn.functional.layer_norm(x, (d,), p["ln1_w"], p["ln1_b"], eps)
    q = (y @ p["q_w"].T + p["q_b"]).view(n, heads, hd).transpose(0, 1)
    k = (y @ p["k_w"].T + p["k_b"]).view(n, heads, hd).transpose(0, 1)
    v = (y @ p["v_w"].T + p["v_b"]).view(n, heads, hd).transpose(0, 1)
    a = (q @ k.transpose(1, 2)) / math.sqrt(hd)
    if causal:
        a = a + torch.full((n, n), float("-inf")).triu(1)
    y = (a.softmax(-1) @ v).transpose(0, 1).reshape(n, d)
    x = x + y @ p["o_w"].T + p["o_b"]
    y = torch.nn.functional.layer_norm(x, (d,), p["ln2_w"], p["ln2_b"], eps)
    return x + act(y @ p["fc1_w"].T + p["fc1_b"], kind) @ p["fc2_w"].T + p["fc2_b"]


def random_tower(g, width, layers, mlp):
    r = lambda *s: torch.randn(*s, generator=g) * 0.2
    blocks = []
    for _ in range(layers):
        blocks.append({"ln1_w": 1 + r(width), "ln1_b": r(width), "q_w": r(width, width), "q_b": r(width),
                       "k_w": r(width, width), "k_b": r(width), "v_w": r(width, width), "v_b": r(width),
                       "o_w": r(width, width), "o_b": r(width), "ln2_w": 1 + r(width), "ln2_b": r(width),
                       "fc1_w": r(mlp, width), "fc1_b": r(mlp), "fc2_w": r(width, mlp), "fc2_b": r(width)})
    return blocks


def make_model(seed, cfg, vocab_size):
    g = torch.Generator().manual_seed(seed)
    r = lambda *s: torch.randn(*s, generator=g) * 0.2
    vw, tw, p, s = cfg["vision_width"], cfg["text_width"], cfg["patch"], cfg["image_size"]
    m = {"v_patch": r(vw, 3, p, p), "v_class": r(vw), "v_pos": r((s // p) ** 2 + 1, vw), "v_pre_w": 1 + r(vw),
         "v_pre_b": r(vw), "v_blocks": random_tower(g, vw, cfg["vision_layers"], 4 * vw), "v_post_w": 1 + r(vw),
         "v_post_b": r(vw), "v_proj": r(cfg["proj"], vw), "t_tok": r(vocab_size, tw), "t_pos": r(cfg["context"], tw),
         "t_blocks": random_tower(g, tw, cfg["text_layers"], 4 * tw), "t_final_w": 1 + r(tw), "t_final_b": r(tw),
         "t_proj": r(cfg["proj"], tw), "logit_scale": torch.tensor(math.log(1 / 0.07))}
    if cfg.get("long"):
        m["t_pos_res"] = r(cfg["context"], tw)
    return m


def encode_image(m, cfg, pixels):
    p, vw = cfg["patch"], cfg["vision_width"]
    x = torch.nn.functional.conv2d(pixels[None], m["v_patch"], stride=p)[0]  # [vw, s/p, s/p]
    x = x.flatten(1).T                                                        # patches in row-major order
    x = torch.cat([m["v_class"][None], x]) + m["v_pos"]
    x = torch.nn.functional.layer_norm(x, (vw,), m["v_pre_w"], m["v_pre_b"], cfg["eps"])
    for b in m["v_blocks"]:
        x = block(x, b, cfg["vision_heads"], cfg["act"], cfg["eps"], False)
    x = torch.nn.functional.layer_norm(x[0], (vw,), m["v_post_w"], m["v_post_b"], cfg["eps"])
    return m["v_proj"] @ x


def encode_text(m, cfg, ids):
    tw = cfg["text_width"]
    t = torch.tensor(ids)
    pos = m["t_pos"]
    if cfg.get("long"):  # Long-CLIP: the first 20 positions from positional_embedding, the rest from _res
        mask1 = torch.zeros(cfg["context"], 1)
        mask1[:20] = 1
        pos = m["t_pos"] * mask1 + m["t_pos_res"] * (1 - mask1)
    x = m["t_tok"][t] + pos
    for b in m["t_blocks"]:
        x = block(x, b, cfg["text_heads"], cfg["act"], cfg["eps"], True)
    x = torch.nn.functional.layer_norm(x, (tw,), m["t_final_w"], m["t_final_b"], cfg["eps"])
    return m["t_proj"] @ x[int(t.argmax())]  # pooled at the end token (the largest id)


# ---------------------------------------------------------------- files
def hf_tensors(m, cfg):
    out = {"vision_model.embeddings.patch_embedding.weight": m["v_patch"],
           "vision_model.embeddings.class_embedding": m["v_class"],
           "vision_model.embeddings.position_embedding.weight": m["v_pos"],
           "vision_model.pre_layrnorm.weight": m["v_pre_w"], "vision_model.pre_layrnorm.bias": m["v_pre_b"],
           "vision_model.post_layernorm.weight": m["v_post_w"], "vision_model.post_layernorm.bias": m["v_post_b"],
           "visual_projection.weight": m["v_proj"], "text_model.embeddings.token_embedding.weight": m["t_tok"],
           "text_model.embeddings.position_embedding.weight": m["t_pos"],
           "text_model.final_layer_norm.weight": m["t_final_w"], "text_model.final_layer_norm.bias": m["t_final_b"],
           "text_projection.weight": m["t_proj"], "logit_scale": m["logit_scale"]}
    for tower, blocks in (("vision_model", m["v_blocks"]), ("text_model", m["t_blocks"])):
        for i, b in enumerate(blocks):
            pre = f"{tower}.encoder.layers.{i}."
            for ours, theirs in (("ln1", "layer_norm1"), ("ln2", "layer_norm2")):
                out[pre + theirs + ".weight"] = b[ours + "_w"]
                out[pre + theirs + ".bias"] = b[ours + "_b"]
            for ours, theirs in (("q", "q_proj"), ("k", "k_proj"), ("v", "v_proj"), ("o", "out_proj")):
                out[pre + "self_attn." + theirs + ".weight"] = b[ours + "_w"]
                out[pre + "self_attn." + theirs + ".bias"] = b[ours + "_b"]
            for ours, theirs in (("fc1", "fc1"), ("fc2", "fc2")):
                out[pre + "mlp." + theirs + ".weight"] = b[ours + "_w"]
                out[pre + "mlp." + theirs + ".bias"] = b[ours + "_b"]
    return out


def openai_tensors(m, cfg):
    out = {"visual.conv1.weight": m["v_patch"], "visual.class_embedding": m["v_class"],
           "visual.positional_embedding": m["v_pos"], "visual.ln_pre.weight": m["v_pre_w"],
           "visual.ln_pre.bias": m["v_pre_b"], "visual.ln_post.weight": m["v_post_w"],
           "visual.ln_post.bias": m["v_post_b"], "visual.proj": m["v_proj"].T.contiguous(),
           "token_embedding.weight": m["t_tok"], "positional_embedding": m["t_pos"], "ln_final.weight": m["t_final_w"],
           "ln_final.bias": m["t_final_b"], "text_projection": m["t_proj"].T.contiguous(), "logit_scale": m["logit_scale"]}
    if "t_pos_res" in m:
        out["positional_embedding_res"] = m["t_pos_res"]
    for tower, blocks in (("visual.transformer", m["v_blocks"]), ("transformer", m["t_blocks"])):
        for i, b in enumerate(blocks):
            pre = f"{tower}.resblocks.{i}."
            out[pre + "ln_1.weight"], out[pre + "ln_1.bias"] = b["ln1_w"], b["ln1_b"]
            out[pre + "ln_2.weight"], out[pre + "ln_2.bias"] = b["ln2_w"], b["ln2_b"]
            out[pre + "attn.in_proj_weight"] = torch.cat([b["q_w"], b["k_w"], b["v_w"]])
            out[pre + "attn.in_proj_bias"] = torch.cat([b["q_b"], b["k_b"], b["v_b"]])
            out[pre + "attn.out_proj.weight"], out[pre + "attn.out_proj.bias"] = b["o_w"], b["o_b"]
            out[pre + "mlp.c_fc.weight"], out[pre + "mlp.c_fc.bias"] = b["fc1_w"], b["fc1_b"]
            out[pre + "mlp.c_proj.weight"], out[pre + "mlp.c_proj.bias"] = b["fc2_w"], b["fc2_b"]
    return out


def write_safetensors(path, tensors, dtype="F32"):
    arrays = {}
    for name, t in tensors.items():
        arr = t.detach().contiguous().numpy().astype(np.float16 if dtype == "F16" else np.float32)
        arrays[name] = (dtype, list(t.shape), arr.tobytes())
    clip_common.write_safetensors(path, arrays)


def rounded(m, dtype):
    """The model as the file stores it: float16 weights are rounded before the reference runs."""
    if dtype != "F16":
        return m
    conv = lambda v: v.half().float() if torch.is_tensor(v) else [{k: x.half().float() for k, x in b.items()} for b in v]
    return {k: conv(v) for k, v in m.items()}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tests", "data", "clip"))
    args = parser.parse_args()
    vocab, merges = tiny_bpe(TEXTS + ["the kitchen and the bedroom", "photos of rooms"])
    base = dict(vision_width=32, vision_layers=2, vision_heads=4, patch=8, image_size=32, text_width=32,
                text_layers=2, text_heads=4, proj=16, eps=1e-5, act="quick_gelu", context=16)
    models = {"hf_quickgelu": dict(base, layout="hf", dtype="F32"),
              "hf_gelu_f16_sharded": dict(base, layout="hf", dtype="F16", act="gelu", eps=1e-6, shards=2),
              # OpenAI checkpoints do not store the head count: CLIP's code uses width / 64.
              "openai": dict(base, layout="openai", dtype="F32", context=24, vision_width=64, text_width=64,
                             vision_heads=1, text_heads=1),
              "longclip": dict(base, layout="openai", dtype="F32", context=248, long=True, vision_width=64,
                               text_width=64, vision_heads=1, text_heads=1)}
    for seed, (name, cfg) in enumerate(models.items()):
        folder = os.path.join(args.out, name)
        os.makedirs(folder, exist_ok=True)
        m = make_model(100 + seed, cfg, len(vocab))
        tensors = hf_tensors(m, cfg) if cfg["layout"] == "hf" else openai_tensors(m, cfg)
        if cfg.get("shards"):
            names = sorted(tensors)
            half = len(names) // 2
            parts = {"model-00001-of-00002.safetensors": names[:half], "model-00002-of-00002.safetensors": names[half:]}
            for file, part in parts.items():
                write_safetensors(os.path.join(folder, file), {n: tensors[n] for n in part}, cfg["dtype"])
            json.dump({"metadata": {}, "weight_map": {n: f for f, part in parts.items() for n in part}},
                      open(os.path.join(folder, "model.safetensors.index.json"), "w"), indent=1)
        else:
            write_safetensors(os.path.join(folder, "model.safetensors"), tensors, cfg["dtype"])
        if cfg["layout"] == "hf":
            json.dump({"architectures": ["CLIPModel"], "projection_dim": cfg["proj"], "logit_scale_init_value": 2.6592,
                       "text_config": {"hidden_size": cfg["text_width"], "intermediate_size": 4 * cfg["text_width"],
                                       "num_hidden_layers": cfg["text_layers"], "num_attention_heads": cfg["text_heads"],
                                       "max_position_embeddings": cfg["context"], "vocab_size": len(vocab),
                                       "hidden_act": cfg["act"], "layer_norm_eps": cfg["eps"],
                                       "bos_token_id": vocab["<|startoftext|>"], "eos_token_id": vocab["<|endoftext|>"]},
                       "vision_config": {"hidden_size": cfg["vision_width"], "intermediate_size": 4 * cfg["vision_width"],
                                         "num_hidden_layers": cfg["vision_layers"], "num_attention_heads": cfg["vision_heads"],
                                         "image_size": cfg["image_size"], "patch_size": cfg["patch"],
                                         "hidden_act": cfg["act"], "layer_norm_eps": cfg["eps"]}},
                      open(os.path.join(folder, "config.json"), "w"), indent=1)
        json.dump(vocab, open(os.path.join(folder, "vocab.json"), "w"), ensure_ascii=False)
        with open(os.path.join(folder, "merges.txt"), "w", encoding="utf-8") as f:
            f.write("#version: 0.2\n" + "".join(f"{a} {b}\n" for a, b in merges))
        images = make_images(folder)
        ref = rounded(m, cfg["dtype"])
        with torch.no_grad():
            ids = [tokenize(t, vocab, merges, cfg["context"]) for t in TEXTS]
            pixels = [preprocess(os.path.join(folder, i), cfg["image_size"]) for i in images]
            out = {"texts": TEXTS, "token_ids": ids,
                   "text_embeds": [encode_text(ref, cfg, t).tolist() for t in ids],
                   "images": images, "pixel_values": [p.flatten().tolist() for p in pixels],
                   "image_embeds": [encode_image(ref, cfg, p).tolist() for p in pixels],
                   "logit_scale": float(ref["logit_scale"].exp()), "config": cfg}
        json.dump(out, open(os.path.join(folder, "reference.json"), "w"))
        if name == "hf_quickgelu":
            strings = tokenizer_strings()
            json.dump({"context": 77, "strings": strings,
                       "token_ids": [tokenize(t, vocab, merges, 77) for t in strings]},
                      open(os.path.join(args.out, "tokenizer_reference.json"), "w"), ensure_ascii=False)
        print(f"wrote {folder}")


if __name__ == "__main__":
    main()
