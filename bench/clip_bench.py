#!/usr/bin/env python3
"""Native CLIP against PyTorch, same model, same machine, same threads (issue 6).

    /usr/bin/python3 bench/clip_bench.py [--build build] [--threads 2]

Makes a ViT-B/16-shaped CLIP (real shapes: vision 768 x 12 layers, patch 16, 224 px; text 512 x 12
layers, context 77, vocabulary 49408; projection 512) with random weights, saves it as a Hugging Face
directory in a temporary folder, times its image and text towers in PyTorch (batched, written as
transformers' CLIP runs them: F.linear, bmm attention; checked against the plain-torch reference of
tools/make_clip_fixtures.py) and in openplace (build/bench/openplace_clip_bench), and prints a table:
seconds per image / text at batch 1 and 8, the ratio openplace / PyTorch, openplace's GFLOP/s against
the machine's sgemm peak, and peak memory after loading against the weight file size.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import torch

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import make_clip_fixtures as fx  # noqa: E402


def flops(cfg):
    """Multiply-adds x 2 of one forward pass of each tower (matrix products only)."""
    def tower(n, d, layers, mlp):
        return layers * (2 * n * d * 4 * d + 2 * 2 * n * n * d + 2 * 2 * n * d * mlp)
    n_img = (cfg["image_size"] // cfg["patch"]) ** 2 + 1
    image = tower(n_img, cfg["vision_width"], cfg["vision_layers"], 4 * cfg["vision_width"]) + \
        2 * (n_img - 1) * 3 * cfg["patch"] ** 2 * cfg["vision_width"]
    text = tower(cfg["context"], cfg["text_width"], cfg["text_layers"], 4 * cfg["text_width"])
    return image, text


def best_time(fn, items, repeats=3):
    """Best of `repeats` runs of fn() (after a warm-up), per item."""
    fn()
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best / items


F = torch.nn.functional


def batched_block(x, p, heads, kind, eps, causal):
    """The peer's block on a batch [B, n, d], written the way transformers' CLIPEncoderLayer runs it in
    torch 1.13 (F.linear with fused bias, bmm attention, one softmax): a fair PyTorch at its own batching."""
    bsz, n, d = x.shape
    hd = d // heads
    y = F.layer_norm(x, (d,), p["ln1_w"], p["ln1_b"], eps)
    q = F.linear(y, p["q_w"], p["q_b"]) * (hd ** -0.5)
    k = F.linear(y, p["k_w"], p["k_b"])
    v = F.linear(y, p["v_w"], p["v_b"])
    shape = lambda t: t.view(bsz, n, heads, hd).transpose(1, 2).reshape(bsz * heads, n, hd)
    a = torch.bmm(shape(q), shape(k).transpose(1, 2))
    if causal:
        a = a + torch.full((n, n), float("-inf")).triu(1)
    y = torch.bmm(a.softmax(-1), shape(v)).view(bsz, heads, n, hd).transpose(1, 2).reshape(bsz, n, d)
    x = x + F.linear(y, p["o_w"], p["o_b"])
    y = F.layer_norm(x, (d,), p["ln2_w"], p["ln2_b"], eps)
    return x + F.linear(fx.act(F.linear(y, p["fc1_w"], p["fc1_b"]), kind), p["fc2_w"], p["fc2_b"])


def batched_images(m, cfg, pixels):
    p, vw = cfg["patch"], cfg["vision_width"]
    x = F.conv2d(pixels, m["v_patch"], stride=p).flatten(2).transpose(1, 2)  # [B, patches, vw]
    x = torch.cat([m["v_class"].expand(x.shape[0], 1, vw), x], 1) + m["v_pos"]
    x = F.layer_norm(x, (vw,), m["v_pre_w"], m["v_pre_b"], cfg["eps"])
    for b in m["v_blocks"]:
        x = batched_block(x, b, cfg["vision_heads"], cfg["act"], cfg["eps"], False)
    return F.layer_norm(x[:, 0], (vw,), m["v_post_w"], m["v_post_b"], cfg["eps"]) @ m["v_proj"].T


def batched_texts(m, cfg, ids):
    t = torch.tensor(ids)
    x = m["t_tok"][t] + m["t_pos"]
    for b in m["t_blocks"]:
        x = batched_block(x, b, cfg["text_heads"], cfg["act"], cfg["eps"], True)
    x = F.layer_norm(x, (cfg["text_width"],), m["t_final_w"], m["t_final_b"], cfg["eps"])
    return x[torch.arange(len(ids)), t.argmax(-1)] @ m["t_proj"].T


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default="build")
    p.add_argument("--threads", type=int, default=os.cpu_count())
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    cfg = dict(vision_width=768, vision_layers=12, vision_heads=12, patch=16, image_size=224, text_width=512,
               text_layers=12, text_heads=8, proj=512, eps=1e-5, act="quick_gelu", context=77, layout="hf", dtype="F32")
    vocab_size = 49408
    with tempfile.TemporaryDirectory() as tmp:
        m = fx.make_model(1, cfg, vocab_size)
        fx.write_safetensors(os.path.join(tmp, "model.safetensors"), fx.hf_tensors(m, cfg))
        json.dump({"projection_dim": cfg["proj"],
                   "text_config": {"hidden_size": 512, "intermediate_size": 2048, "num_hidden_layers": 12,
                                   "num_attention_heads": 8, "max_position_embeddings": 77, "vocab_size": vocab_size,
                                   "hidden_act": "quick_gelu", "layer_norm_eps": 1e-5},
                   "vision_config": {"hidden_size": 768, "intermediate_size": 3072, "num_hidden_layers": 12,
                                     "num_attention_heads": 12, "image_size": 224, "patch_size": 16,
                                     "hidden_act": "quick_gelu", "layer_norm_eps": 1e-5}},
                  open(os.path.join(tmp, "config.json"), "w"))
        file_mb = os.path.getsize(os.path.join(tmp, "model.safetensors")) / 2**20
        pixels = torch.randn(3, 224, 224)
        ids = [49406] + list(range(100, 111)) + [49407] + [0] * 64
        with torch.inference_mode():
            # The two peers agree with each other (and the C++ side is checked against the first in the tests).
            ref = fx.encode_image(m, cfg, pixels)
            assert torch.allclose(batched_images(m, cfg, pixels[None])[0], ref, rtol=1e-3, atol=1e-3 * ref.abs().max())
            t_img1 = best_time(lambda: batched_images(m, cfg, pixels[None]), 1)
            t_img8 = best_time(lambda: batched_images(m, cfg, pixels[None].repeat(8, 1, 1, 1)), 8)
            t_txt1 = best_time(lambda: batched_texts(m, cfg, [ids]), 1)
            t_txt8 = best_time(lambda: batched_texts(m, cfg, [ids] * 8), 8)
        # The same model stored as float16 (as OpenAI's checkpoints are): openplace keeps it float16 in memory.
        half_dir = os.path.join(tmp, "f16")
        os.makedirs(half_dir)
        fx.write_safetensors(os.path.join(half_dir, "model.safetensors"), fx.hf_tensors(m, cfg), dtype="F16")
        with open(os.path.join(tmp, "config.json")) as src, open(os.path.join(half_dir, "config.json"), "w") as dst:
            dst.write(src.read())
        half_mb = os.path.getsize(os.path.join(half_dir, "model.safetensors")) / 2**20
        del m
        env = dict(os.environ, OPENBLAS_NUM_THREADS=str(args.threads))
        out = subprocess.run([os.path.join(ROOT, args.build, "bench", "openplace_clip_bench"), tmp], check=True,
                             capture_output=True, text=True, env=env).stdout
        ours = json.loads(out)
        half = json.loads(subprocess.run([os.path.join(ROOT, args.build, "bench", "openplace_clip_bench"), half_dir],
                                         check=True, capture_output=True, text=True, env=env).stdout)
    f_img, f_txt = flops(cfg)
    print(f"\n### Native CLIP vs PyTorch {torch.__version__}, ViT-B/16 shapes, {args.threads} threads\n")
    print("| tower | batch | PyTorch s/item | openplace s/item | ratio | openplace GFLOP/s | % of sgemm peak |")
    print("|---|---|---|---|---|---|---|")
    for name, f, torch_s, ours_s in (("image", f_img, (t_img1, t_img8), ours["image_s"]),
                                      ("text", f_txt, (t_txt1, t_txt8), ours["text_s"])):
        for k, batch in enumerate((1, 8)):
            g = f / ours_s[k] / 1e9
            print(f"| {name} | {batch} | {torch_s[k]:.4f} | {ours_s[k]:.4f} | {ours_s[k] / torch_s[k]:.2f} | {g:.1f} | "
                  f"{100 * g / ours['sgemm_gflops']:.0f}% |")
    print(f"| text, up to the end token (what the encoder runs; {ours['end_token'] + 1} of 77 positions) | 1 | "
          f"{t_txt1:.4f} | {ours['text_to_end_s'][0]:.4f} | {ours['text_to_end_s'][0] / t_txt1:.2f} | | |")
    print(f"| text, up to the end token | 8 | {t_txt8:.4f} | {ours['text_to_end_s'][1]:.4f} | "
          f"{ours['text_to_end_s'][1] / t_txt8:.2f} | | |")
    print(f"\nsgemm peak (1024^3, OpenBLAS): {ours['sgemm_gflops']:.1f} GFLOP/s; load {ours['load_s']:.2f} s; "
          f"peak RSS {ours['rss_after_load_mb']:.0f} MB after load (the file is mapped, pages come in on use) and "
          f"{ours['rss_after_towers_mb']:.0f} MB after running both towers = "
          f"{ours['rss_after_towers_mb'] / file_mb:.2f}x the {file_mb:.0f} MB weight file")
    print(f"float16 file ({half_mb:.0f} MB): image {half['image_s'][0]:.4f} / {half['image_s'][1]:.4f} s, text "
          f"{half['text_s'][0]:.4f} / {half['text_s'][1]:.4f} s (batch 1 / 8); peak RSS {half['rss_after_towers_mb']:.0f} MB "
          f"= {half['rss_after_towers_mb'] / half_mb:.2f}x the file")


if __name__ == "__main__":
    main()
