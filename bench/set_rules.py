#!/usr/bin/env python3
"""Set rules compared on the same room scores: RmIoU, coverage and size of ACP, CP and top-1.

    python3 bench/set_rules.py PAIRS.jsonl [PAIRS.jsonl ...] [--coverage any] [--repeats 40]

Reads the pairs that `openplace eval select --out DIR` writes (DIR/pairs.jsonl: per instruction-building
pair the room scores and the right rooms; `tools/eval_select.py` leaves one per held-out set under its work
directory). The instructions are split at random into three parts, again for every repeat: one chooses
alpha (0.05 to 0.3, the shipped range) and, in the "tuned" rows, a set temperature (scores f become
softmax(log f / tau)) by the largest RmIoU; one gives the conformal quantile; the third is scored. The
pairs of one instruction stay together, so the three parts are exchangeable and each rule keeps its
guarantee. ACP is the tight rule of docs/SELECTION.md (the mass ranked above the first or last right room),
CP scores 1 - f. The question it answers: can ACP's RmIoU pass CP's on these scores, given any
temperature? Prints one markdown table. NumPy only.
"""
import argparse
import json
import math

import numpy as np

ALPHAS = [round(0.05 + 0.01 * i, 2) for i in range(26)]
TAUS = [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.4, 2.0]


def load(paths):
    pairs = []
    for path in paths:
        with open(path) as f:
            for line in f:
                p = json.loads(line)
                pairs.append((p["instruction"], np.asarray(p["scores"], float), frozenset(p["truth"])))
    return pairs


def temper(f, tau):
    if tau == 1.0:
        return f
    logit = np.log(np.maximum(f, 1e-300)) / tau
    e = np.exp(logit - logit.max())
    return e / e.sum()


class Acp:
    name = "ACP (tight)"

    @staticmethod
    def score(f, truth, coverage):
        order = np.argsort(-f, kind="stable")
        above = np.concatenate([[0.0], np.cumsum(f[order])])
        ranks = [int(np.flatnonzero(order == t)[0]) for t in truth]
        return above[min(ranks) if coverage == "any" else max(ranks)]

    @staticmethod
    def make(f, q):
        order = np.argsort(-f, kind="stable")
        above = np.concatenate([[0.0], np.cumsum(f[order])])
        return frozenset(int(order[k]) for k in range(len(f)) if above[k] <= q) or frozenset([int(order[0])])


class Cp:
    name = "CP"

    @staticmethod
    def score(f, truth, coverage):
        v = [1 - f[t] for t in truth]
        return min(v) if coverage == "any" else max(v)

    @staticmethod
    def make(f, q):
        return frozenset(int(i) for i in np.flatnonzero(1 - f <= q))


def q_hat(scores, alpha):
    n = len(scores)
    rank = math.ceil((n + 1) * (1 - alpha))
    return math.inf if rank > n else sorted(scores)[rank - 1]


def stats(pairs, sets, coverage):
    """RmIoU (mean over instructions of the mean IoU), pooled coverage, mean share of the rooms."""
    per = {}
    for (instruction, f, truth), s in zip(pairs, sets):
        per.setdefault(instruction, []).append(len(s & truth) / len(s | truth))
    held = [bool(s & truth) if coverage == "any" else truth <= s for (_, _, truth), s in zip(pairs, sets)]
    share = [len(s) / len(f) for (_, f, _), s in zip(pairs, sets)]
    return float(np.mean([np.mean(v) for v in per.values()])), float(np.mean(held)), float(np.mean(share))


def run_rule(rule, tune, cal, test, coverage, taus):
    best = None
    for tau in taus:
        cal_scores = [rule.score(temper(f, tau), t, coverage) for _, f, t in cal]
        tuned = [(i, temper(f, tau), t) for i, f, t in tune]
        for alpha in ALPHAS:
            q = q_hat(cal_scores, alpha)
            iou = stats(tuned, [rule.make(f, q) for _, f, _ in tuned], coverage)[0]
            if best is None or iou > best[0] + 1e-12:
                best = (iou, tau, alpha, q)
    _, tau, alpha, q = best
    tested = [(i, temper(f, tau), t) for i, f, t in test]
    return stats(tested, [rule.make(f, q) for _, f, _ in tested], coverage) + (tau, alpha)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("pairs", nargs="+")
    parser.add_argument("--coverage", default="any", choices=["any", "all"])
    parser.add_argument("--repeats", type=int, default=40)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    pairs = load(args.pairs)
    instructions = sorted({p[0] for p in pairs})
    rng = np.random.default_rng(args.seed)
    rows = {}
    for _ in range(args.repeats):
        order = rng.permutation(len(instructions))
        part = {instructions[k]: j % 3 for j, k in enumerate(order)}
        tune, cal, test = ([p for p in pairs if part[p[0]] == j] for j in range(3))
        for rule in (Acp, Cp):
            for label, taus in (("tau 1", [1.0]), ("tau tuned", TAUS)):
                rows.setdefault((rule.name, label), []).append(run_rule(rule, tune, cal, test, args.coverage, taus))
        top = [frozenset([int(np.argmax(f))]) for _, f, _ in test]
        rows.setdefault(("top-1", ""), []).append(stats(test, top, args.coverage) + (1.0, 0.0))
    print(f"{len(pairs)} pairs, {len(instructions)} instructions, coverage {args.coverage}, {args.repeats} random "
          "thirds (tune / calibrate / test)\n")
    print("| rule | temperature | RmIoU | coverage | rooms in the set | tau chosen (median) | alpha chosen (median) |")
    print("|---|---|---|---|---|---|---|")
    for (name, label), v in rows.items():
        a = np.asarray(v)
        sd = a[:, 0].std(ddof=1) / math.sqrt(len(a))
        print(f"| {name} | {label} | {a[:, 0].mean():.3f} ± {sd:.3f} | {a[:, 1].mean():.3f} | {100 * a[:, 2].mean():.0f} % "
              f"| {np.median(a[:, 3]):.1f} | {np.median(a[:, 4]):.2f} |")


if __name__ == "__main__":
    main()
