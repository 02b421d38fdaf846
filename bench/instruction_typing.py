#!/usr/bin/env python3
"""How well the lexical encoder's embeddings say which room types an instruction asks for.

    /usr/bin/python3 bench/instruction_typing.py [--build build]

Embeds the instruction bank and the type names with `openplace embed`, then, over 4 folds of the bank
(every fourth instruction of each file in turn) and on the fixed `test` split, the share of instructions
whose best-scored type is one of their room types, for: the type names alone, type prototypes (the names
plus the other folds' instructions of each type), the same plus what rooms of each type hold (the furniture
catalogue's objects, weighted: what `openplace calibrate` uses at weight 1) and, when scikit-learn
is importable, multinomial logistic regression on the same embeddings (plain, and as `calibrate` fits it).
Prints a markdown table.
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
    # What rooms of each type hold (the furniture catalogue), weighted by how likely a room holds it:
    # what `openplace calibrate --type-object-weight` adds to the prototypes.
    catalogue = json.load(open(os.path.join(ROOT, "src", "openplace", "synth", "catalogue.json")))
    rules = {f["room_type"]: f["rules"] for f in catalogue["furniture"]}
    objects = sorted({r[0] for rs in rules.values() for r in rs})
    texts = [b["instruction"] for b in bank] + TYPES + objects
    out = subprocess.run([os.path.join(ROOT, args.build, "openplace"), "embed", "--text", *texts], check=True,
                         capture_output=True, text=True).stdout
    e = np.array(json.loads(out)["vectors"], dtype=np.float64)
    x, names, object_rows = e[: len(bank)], e[len(bank): len(bank) + len(TYPES)], e[len(bank) + len(TYPES):]
    held = np.zeros_like(names)
    for t, room_type in enumerate(TYPES):
        for rule in rules.get(room_type, []):
            held[t] += rule[1] * object_rows[objects.index(rule[0])]
        norm = np.linalg.norm(held[t])
        if norm > 0:
            held[t] /= norm
    y = np.zeros((len(bank), len(TYPES)))
    for i, b in enumerate(bank):
        for t in b["room_types"]:
            if t in TYPES:
                y[i, TYPES.index(t)] = 1
    w = y / np.maximum(1, y.sum(1, keepdims=True))
    fold = np.array(fold)

    def right(scores, mask):
        return float(np.mean(y[mask][np.arange(mask.sum()), scores.argmax(1)] > 0))

    def prototypes(fit, object_weight=0.0):
        s = names + w[fit].T @ x[fit] + object_weight * held
        return s / np.linalg.norm(s, axis=1, keepdims=True)

    methods = {"type names": lambda fit, test: x[test] @ names.T,
               "prototypes without room objects": lambda fit, test: x[test] @ prototypes(fit).T}
    for weight in (0.5, 1.0, 2.0, 3.0, 5.0):
        label = f"prototypes with room objects, weight {weight:g}" + (" (calibrate's)" if weight == 1.0 else "")
        methods[label] = lambda fit, test, weight=weight: x[test] @ prototypes(fit, weight).T
    try:
        from sklearn.linear_model import LogisticRegression

        def logistic(fit, test):
            model = LogisticRegression(C=3, max_iter=3000).fit(x[fit], y[fit].argmax(1))
            p = np.zeros((test.sum(), len(TYPES)))
            p[:, model.classes_] = model.predict_proba(x[test])
            return p

        methods["logistic regression (C = 3)"] = logistic

        def calibrates_logistic(fit, test):
            # As select/type_classifier.cc fits it: no intercept, C = 30, an instruction naming k types
            # is k samples of weight 1/k, and each type's name-and-objects row is a sample of weight 2.
            rows, labels, weights = [], [], []
            for i in np.where(fit)[0]:
                if np.linalg.norm(x[i]) == 0:
                    continue
                for t in np.where(y[i] > 0)[0]:
                    rows.append(x[i] / np.linalg.norm(x[i]))
                    labels.append(t)
                    weights.append(1 / y[i].sum())
            for t in range(len(TYPES)):
                base = names[t] + held[t]
                rows.append(base / np.linalg.norm(base))
                labels.append(t)
                weights.append(2.0)
            model = LogisticRegression(C=30, max_iter=5000, fit_intercept=False)
            model.fit(np.array(rows), np.array(labels), sample_weight=np.array(weights))
            return model.decision_function(x[test])

        methods["logistic regression as calibrate fits it (C = 30, names and objects as samples)"] = \
            calibrates_logistic
    except ImportError:
        pass
    print("| instruction typing | test split | 4-fold mean |\n|---|---|---|")
    for name, method in methods.items():
        folds = [right(method(fold != f, fold == f), fold == f) for f in range(4)]
        print(f"| {name} | {folds[0]:.3f} | {np.mean(folds):.3f} |")


if __name__ == "__main__":
    main()
