#!/usr/bin/env python3
"""How well the lexical encoder's embeddings say which room types an instruction asks for.

    /usr/bin/python3 bench/instruction_typing.py [--build build]

Embeds the instruction bank and the type names with `openplace embed`, then, over 4 folds of the bank
(every fourth instruction of each file in turn) and on the fixed `test` split, the share of instructions
whose best-scored type is one of their room types, for: the type names alone, type prototypes (the names
plus the other fold's instructions of each type: what `openplace calibrate` uses) and, when scikit-learn
is importable, multinomial logistic regression on the same embeddings. Prints a markdown table.
"""
import argparse
import glob
import json
import os
import subprocess

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TYPES = ["bedroom", "bathroom", "kitchen", "dining room", "living room", "office", "corridor", "laundry room",
         "closet"]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default="build")
    args = parser.parse_args()
    bank, fold = [], []
    for path in sorted(glob.glob(os.path.join(ROOT, "data", "instructions", "*.jsonl"))):
        k = 0
        for line in open(path):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            k += 1
            bank.append(json.loads(line))
            fold.append(k % 4)  # 0 is the `test` split of SelectInstructions
    texts = [b["instruction"] for b in bank] + TYPES
    out = subprocess.run([os.path.join(ROOT, args.build, "openplace"), "embed", "--text", *texts], check=True,
                         capture_output=True, text=True).stdout
    e = np.array(json.loads(out)["vectors"], dtype=np.float64)
    x, names = e[: len(bank)], e[len(bank):]
    y = np.zeros((len(bank), len(TYPES)))
    for i, b in enumerate(bank):
        for t in b["room_types"]:
            if t in TYPES:
                y[i, TYPES.index(t)] = 1
    w = y / np.maximum(1, y.sum(1, keepdims=True))
    fold = np.array(fold)

    def right(scores, mask):
        return float(np.mean(y[mask][np.arange(mask.sum()), scores.argmax(1)] > 0))

    def prototypes(fit):
        s = names + w[fit].T @ x[fit]
        return s / np.linalg.norm(s, axis=1, keepdims=True)

    methods = {"type names": lambda fit, test: x[test] @ names.T,
               "prototypes (calibrate's)": lambda fit, test: x[test] @ prototypes(fit).T}
    try:
        from sklearn.linear_model import LogisticRegression

        def logistic(fit, test):
            model = LogisticRegression(C=3, max_iter=3000).fit(x[fit], y[fit].argmax(1))
            p = np.zeros((test.sum(), len(TYPES)))
            p[:, model.classes_] = model.predict_proba(x[test])
            return p

        methods["logistic regression (C = 3)"] = logistic
    except ImportError:
        pass
    print("| instruction typing | test split | 4-fold mean |\n|---|---|---|")
    for name, method in methods.items():
        folds = [right(method(fold != f, fold == f), fold == f) for f in range(4)]
        print(f"| {name} | {folds[0]:.3f} | {np.mean(folds):.3f} |")


if __name__ == "__main__":
    main()
