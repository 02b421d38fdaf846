#!/usr/bin/env python3
"""Trains the room-shape prior P(type | shape of a room and its place in its floor) (data/priors/room_shape.json).

Run by developers, not by CI (needs NumPy and scikit-learn: Debian's python3-sklearn, hence /usr/bin/python3):

    /usr/bin/python3 tools/train_room_shape.py [--build build] [--work /tmp/op-plans]
        [--out data/priors/room_shape.json] [--answers tests/data/room_shape/known_answers.json] [--folds 3] [--jobs 2]
        [--no-openings | --plan-doors] [--context]

(about 8 minutes on 2 cores, 10 with --context; the result does not depend on --jobs).
The default run writes the shipped prior: a first stage and an openings stage fitted on the doors found in
scans of the plans.

1. Imports the shared real plans once (`openplace import r2v` into WORK/r2v, `openplace import cubicasa
   --openings --open-boundaries` into WORK/cubicasa-open, or with --no-openings `import cubicasa` into
   WORK/cubicasa; skipped
   when WORK/<source>/import_report.json exists) from ../shared/data/r2v_lifull_floorplan_vectors and
   ../shared/data/cubicasa5k_roomtype_rasters.
2. Computes the features of every room with `openplace features` (WORK/features_<source>.csv, rebuilt each run,
   so the features are always the current binary's).
3. Splits by plan: a plan is held out when int(sha1(source + "/" + plan), 16) % 5 == 0 (about 20 % per source).
   Held-out plans are used for nothing but the final report: hyperparameters, sample weighting and the model
   family are all chosen by cross-validation grouped by plan (GroupKFold, --folds) over the training plans, then
   the chosen one is refitted on all training plans.
4. Compares gradient-boosted trees (GradientBoostingClassifier) and multinomial logistic regression on
   log1p-transformed, standardised features, each with and without source-balanced sample weights (the model
   never sees the source), refits the CV-best on all training plans and writes OUT in the format
   RoomShapePrior::Load (src/openplace/detect/room_shape.cc) reads. Types without training examples get a
   small constant raw score (log 1e-3), never probability 0.
4b. Fits the openings stage (not with --no-openings or --context): the chosen family and settings, with its
   smallest leaf (OPEN_MIN_LEAF) chosen by the same cross-validation on its own training rooms, over the same
   features plus the room's doors to other rooms and to the outside and its open connections (how many, and
   their width over the perimeter). RoomShapePrior uses it for rooms whose layout knows its openings (segmented
   scans: the doors found at lintels) and the first stage for the others (2D maps). Its openings are the ones
   a scan shows, as at run time: each plan is synthesised into a 3D scan (synth --layout, which keeps the
   plan's doors, leaves out the walls of its open connections and adds a door where a room would be
   unreachable) and its rooms get the doors and open connections `segment --rooms` finds in it
   (WORK/<import dir>-scan-doors, made again each run). With
   --plan-doors it reads the plans' own doors instead (R2V's drawn doors, CubiCasa's drawings), which measured
   worse on scans (docs/DETECTION.md).
5. With --context, fits a context stage (stacking): the same model family over a room's features and the
   mean, largest and sum of its neighbours' first-stage probabilities (out of fold for training rooms, from the
   final first stage for held-out ones), cross-validated on the same folds; it is written to OUT only when
   its criterion beats the first stage's. The shipped prior has none (docs/DETECTION.md says why).
6. Checks that a NumPy re-implementation of the C++ evaluation reproduces scikit-learn's raw scores and
   probabilities of each stage on every held-out room (to 1e-9), and writes ANSWERS: the features and
   neighbours of the rooms of tests/data/room_shape/layout.json and the prior's probabilities for them, for
   the C++ test.

The output is deterministic: running the script twice gives the same bytes.
"""
import argparse
import csv
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time

import numpy as np

try:
    import sklearn
    from joblib import Parallel, delayed
    from sklearn.ensemble import GradientBoostingClassifier
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GroupKFold
    from sklearn.preprocessing import StandardScaler
except ImportError:
    sys.exit("train_room_shape.py needs scikit-learn: run it with /usr/bin/python3 (Debian's python3-sklearn)")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")
SOURCES = {"r2v": "r2v_lifull_floorplan_vectors", "cubicasa": "cubicasa5k_roomtype_rasters"}
# R2V plans draw their doors; CubiCasa's come from its drawings (import --openings; not with --no-openings),
# and its rooms that meet without a wall (open kitchens and halls) get open connections (--open-boundaries),
# so that scans of those plans have no wall there either.
IMPORT_ARGS = {"r2v": [], "cubicasa": ["--openings", "--open-boundaries"]}
IMPORT_DIRS = {"r2v": "r2v", "cubicasa": "cubicasa-open"}
# The openings stage's extra inputs, and the feature saying whether a layout knows its doors (the C++ side
# uses that stage exactly when it is 1).
OPENING_FEATURES = ["doors", "doors_outside", "open_connections", "open_width_share"]
OPENINGS_KNOWN = "openings_known"
SCAN_DOORS = "-scan-doors"  # the plans' rooms with the doors found in scans of them (not with --plan-doors)
TYPES = ["bedroom", "bathroom", "kitchen", "dining room", "living room", "office", "corridor", "laundry room",
         "closet", "other"]
MISSING_PRIOR = 1e-3          # probability-like floor for types without training examples (raw score log of it)
BATCH = 100                   # layouts per `openplace features` call
TEST_LAYOUT = "tests/data/room_shape/layout.json"
TEST_LAYOUT_DOORS = "tests/data/room_shape/layout_doors.json"  # the same rooms with doors: the openings stage
MODEL_PATH = "data/priors/room_shape.json"

# Hyperparameter grids (kept small: the whole script should take a few minutes on 2 cores).
GBT_DEPTHS = [2, 3]
GBT_ROUNDS = [100, 150, 200]  # 250 and 300 were never better in cross-validation
GBT_LEARNING_RATE = 0.1
LR_C = [0.01, 0.1, 1.0, 10.0, 100.0]
# The openings stage's smallest leaf (training rooms), chosen by cross-validation: its extra inputs split the
# rooms finer, and leaves of a few rooms type whatever falls in them from those few (a corridor longer than
# any in the plans read as a kitchen from two CubiCasa kitchens).
OPEN_MIN_LEAF = [1, 20, 50, 100]
MAX_FILE_BYTES = 1_500_000
# Rooms of several types (CubiCasa's living rooms are its living and dining rooms: one class in its rasters) also
# teach their other types, as soft labels: the primary type keeps the share 1 / (1 + s k) of the room's weight and
# each of its k other types s / (1 + s k), with s = SECONDARY_SHARE. Without them the real plans have no dining
# rooms at all and the prior gives every room a dining probability of about 1e-3, so "serve the meal" finds
# nothing in a home whose meals are served in its living room.
SECONDARY_SHARE = 0.5


def log(*args):
    print(*args, file=sys.stderr, flush=True)


def repo_path(p):
    return p if os.path.isabs(p) else os.path.join(ROOT, p)


def run(cmd):
    res = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if res.returncode != 0:
        sys.exit("command failed (%d): %s\n%s" % (res.returncode, " ".join(cmd[:6]), res.stderr[-4000:]))
    return res.stdout


# ---------------------------------------------------------------------------------------------- data

def ensure_imports(binary, work):
    for source, folder in SOURCES.items():
        out = os.path.join(work, IMPORT_DIRS[source])
        if os.path.exists(os.path.join(out, "import_report.json")):
            continue
        src = os.path.join(SHARED, folder)
        if not os.path.isdir(src):
            sys.exit("missing shared data: " + src)
        log("importing", source, "->", out)
        t = time.time()
        run([binary, "import", source, src, "--out", out, "--quiet", *IMPORT_ARGS[source]])
        log("  %.0f s" % (time.time() - t))


def scan_doors_of_plan(binary, layout, out):
    """One plan as a 3D scan (synth --layout) and its rooms with the doors segment finds at its lintels
    (segment --rooms), written to OUT; None, or the reason it failed."""
    tmp = out + ".work"
    try:
        for cmd in ([binary, "synth", "--quiet", "--threads", "1", "--layout", layout, "--out", tmp + "/scan"],
                    [binary, "segment", "--quiet", "--threads", "1", "--up", "z", "--units", "m",
                     tmp + "/scan/scan.ply", "--rooms", tmp + "/scan/truth.json", "--out", tmp + "/rooms"]):
            res = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            if res.returncode != 0:
                return "%s: %s" % (cmd[1], res.stderr.strip().splitlines()[-1:] or "failed")
        os.replace(tmp + "/rooms/rooms.json", out)
        return None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def ensure_scan_doors(binary, work, jobs):
    """Every plan of WORK/<import dir> as WORK/<import dir>-scan-doors/<plan>.json, its rooms with
    the doors found in a scan of it (scan_doors_of_plan); made again each run, like the features, so that they
    are always the current binary's."""
    from concurrent.futures import ThreadPoolExecutor
    for source in SOURCES:
        out_dir = os.path.join(work, IMPORT_DIRS[source] + SCAN_DOORS)
        shutil.rmtree(out_dir, ignore_errors=True)
        os.makedirs(out_dir)
        todo = [(p, os.path.join(out_dir, os.path.basename(p))) for p in layouts_of(work, source)]
        t = time.time()
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            failed = [(p, e) for (p, _), e in zip(todo, pool.map(lambda a: scan_doors_of_plan(binary, *a), todo)) if e]
        for p, e in failed:
            log("  %s: no scan doors (%s)" % (os.path.basename(p), e))
        log("scan doors %s: %d plans scanned, %d failed, %.0f s" % (source, len(todo), len(failed), time.time() - t))


def layouts_of(work, source, suffix=""):
    d = os.path.join(work, IMPORT_DIRS[source] + suffix)
    return sorted(os.path.join(d, f) for f in os.listdir(d) if f.endswith(".json") and f != "import_report.json")


def read_features_csv(text):
    rows = list(csv.reader(text.splitlines()))
    return rows[0], rows[1:]


def compute_features(binary, layouts, tmp):
    """Runs `openplace features` in batches; returns (header, rows)."""
    header, rows = None, []
    for i in range(0, len(layouts), BATCH):
        run([binary, "features", *layouts[i:i + BATCH], "--neighbours", "--out", tmp, "--quiet"])
        with open(tmp) as f:
            h, r = read_features_csv(f.read())
        if header is None:
            header = h
        elif h != header:
            sys.exit("features: header changed between batches")
        rows += r
    os.remove(tmp)
    return header, rows


def held_out(source, plan):
    return int(hashlib.sha1((source + "/" + plan).encode()).hexdigest(), 16) % 5 == 0


def load_data(binary, work, suffix=""):
    data = {"source": [], "plan": [], "room": [], "type": [], "types": [], "X": [], "neighbour_ids": []}
    header = None
    plans = {}
    for source in SOURCES:
        layouts = layouts_of(work, source, suffix)
        plans[source] = [os.path.splitext(os.path.basename(p))[0] for p in layouts]
        t = time.time()
        csv_path = os.path.join(work, "features_%s%s.csv" % (source, suffix))
        h, rows = compute_features(binary, layouts, csv_path + ".part")
        with open(csv_path, "w") as f:
            csv.writer(f, lineterminator="\n").writerows([h] + rows)
        log("features %s: %d layouts, %d rooms, %.0f s" % (source, len(layouts), len(rows), time.time() - t))
        if header is None:
            header = h
        elif h != header:
            sys.exit("features: the two sources have different columns")
        for r in rows:
            data["source"].append(source)
            data["plan"].append(r[0])
            data["room"].append(int(r[1]))
            data["type"].append(r[3])
            data["types"].append(r[4])
            data["X"].append([float(v) for v in r[5:-1]])
            data["neighbour_ids"].append([int(v) for v in r[-1].split()])
    if header[:5] != ["plan", "room_id", "floor", "type", "types"] or header[-1] != "neighbour_ids":
        sys.exit("features: unexpected header " + ",".join(header[:5] + header[-1:]))
    names = header[5:-1]
    for k in ("source", "plan", "type", "types"):
        data[k] = np.array(data[k], dtype=object)
    data["room"] = np.array(data["room"])
    data["X"] = np.array(data["X"], dtype=np.float64)
    unknown = sorted(set(data["type"]) - set(TYPES))
    if unknown:
        sys.exit("features: types outside the prior's vocabulary: %s" % unknown)
    data["y"] = np.array([TYPES.index(t) for t in data["type"]])
    data["group"] = np.array([s + "/" + p for s, p in zip(data["source"], data["plan"])], dtype=object)
    data["test"] = np.array([held_out(s, p) for s, p in zip(data["source"], data["plan"])])
    data["neighbours"] = neighbour_rows(data["group"], data["room"], data["neighbour_ids"])
    return names, data, plans


def neighbour_rows(groups, rooms, neighbour_ids):
    """Per row, the rows of its neighbours (the same plan's rooms with those ids), in the order listed."""
    row_of = {(g, int(r)): i for i, (g, r) in enumerate(zip(groups, rooms))}
    return [[row_of[(g, j)] for j in ids] for g, ids in zip(groups, neighbour_ids)]


def context_inputs(p1, neighbours):
    """The context stage's inputs after a room's own features (RoomContextFeatureNames in room_shape.cc): per type,
    the mean, largest and sum of its neighbours' first-stage probabilities, summed in the listed order as the C++
    code sums them; zeros without neighbours."""
    c = np.zeros((len(neighbours), 3 * p1.shape[1]))
    for i, rows in enumerate(neighbours):
        if not rows:
            continue
        total = np.zeros(p1.shape[1])
        for j in rows:
            total = total + p1[j]
        c[i, 0::3] = total / len(rows)
        c[i, 1::3] = p1[rows].max(axis=0)
        c[i, 2::3] = total
    return c


def context_names():
    return [stat + t for t in TYPES for stat in ("neighbours_mean:", "neighbours_max:", "neighbours_sum:")]


# ---------------------------------------------------------------------------------------------- models

def source_weights(sources, rw):
    """Row weights rw rescaled so that each source gets the same total weight (mean weight 1 with rw = 1)."""
    w = rw.astype(np.float64).copy()
    for s in SOURCES:
        m = sources == s
        if m.any():
            w[m] = rw[m] * (rw.sum() / (len(SOURCES) * rw[m].sum()))
    return w


def soft_label_rows(types, y, train):
    """The soft labels of SECONDARY_SHARE: per training row whose `types` (the features CSV's column, "|"-joined)
    name other vocabulary types than its primary y, one extra row per such type. Returns the rows to repeat, their
    labels, and the weights of the original rows and of the extra ones."""
    rw = np.ones(len(y))
    rows, labels, extra_w = [], [], []
    for i in np.flatnonzero(train):
        others = sorted({TYPES.index(t) for t in types[i].split("|") if t in TYPES} - {int(y[i])})
        if others:
            z = 1.0 + SECONDARY_SHARE * len(others)
            rw[i] = 1.0 / z
            for k in others:
                rows.append(i)
                labels.append(k)
                extra_w.append(SECONDARY_SHARE / z)
    return np.array(rows, dtype=int), np.array(labels, dtype=int), rw, np.array(extra_w)


def softmax(raw):
    z = raw - raw.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


def full_raw(present, raw_present, n):
    """Raw scores over all TYPES: types without training examples get log(MISSING_PRIOR)."""
    raw = np.full((n, len(TYPES)), math.log(MISSING_PRIOR))
    raw[:, present] = raw_present
    return raw


def log_loss10(p, y):
    return float(-np.mean(np.log(np.clip(p[np.arange(len(y)), y], 1e-300, None))))


class Gbt:
    kind = "gradient_boosted_trees"

    def __init__(self, depth, rounds, min_leaf=1):
        self.depth, self.rounds, self.min_leaf = depth, rounds, min_leaf

    def transform(self, X):
        return X  # trees are indifferent to monotone transforms

    def fit(self, X, y, w):
        self.clf = GradientBoostingClassifier(n_estimators=self.rounds, max_depth=self.depth,
                                              min_samples_leaf=self.min_leaf, learning_rate=GBT_LEARNING_RATE,
                                              subsample=1.0, random_state=0)
        self.clf.fit(self.transform(X), y, sample_weight=w)
        return self

    def staged_raw(self, X):
        """Raw scores (present classes) after each round in GBT_ROUNDS."""
        out = {}
        for i, raw in enumerate(self.clf._staged_raw_predict(self.transform(X).astype(np.float32)), 1):
            if i in GBT_ROUNDS:
                out[i] = raw.copy()
        return out

    def raw(self, X):
        return self.clf.decision_function(self.transform(X))


class Logistic:
    kind = "logistic"

    def __init__(self, C):
        self.C = C

    def transform(self, X):
        return np.log1p(np.maximum(0.0, X))

    def fit(self, X, y, w):
        Z = self.transform(X)
        self.scaler = StandardScaler().fit(Z)
        self.clf = LogisticRegression(C=self.C, max_iter=5000, tol=1e-8)
        self.clf.fit(self.scaler.transform(Z), y, sample_weight=w)
        return self

    def raw(self, X):
        return self.clf.decision_function(self.scaler.transform(self.transform(X)))


def metrics(p, y, sources, soft=None):
    """Accuracy of the primary type and the log loss; with soft = {"primary", "weight"} (soft_label_rows), the
    accuracy over the rows of primary types only and the weighted log loss (the soft labels' cross-entropy)."""
    out = {"accuracy": {}, "log_loss": {}}
    pred = p.argmax(axis=1)
    primary = np.ones(len(y), bool) if soft is None else soft["primary"]
    for s in list(SOURCES) + ["all"]:
        m = np.ones(len(y), bool) if s == "all" else sources == s
        out["accuracy"][s] = float(np.mean(pred[m & primary] == y[m & primary]))
        if soft is None:
            out["log_loss"][s] = log_loss10(p[m], y[m])
        else:
            nll = -np.log(np.clip(p[np.flatnonzero(m), y[m]], 1e-300, None))
            out["log_loss"][s] = float(np.sum(soft["weight"][m] * nll) / np.sum(soft["weight"][m]))
    return out


def _fit_trees_staged(depth, Xa, ya, wa, Xb):
    m = Gbt(depth, max(GBT_ROUNDS)).fit(Xa, ya, wa)
    return m.clf.classes_, m.staged_raw(Xb)


def select(Xtr, ytr, str_, gtr, soft, folds, jobs):
    """Scores every candidate by GroupKFold cross-validation over the training plans (a plan's rooms stay in one
    fold); criterion: the mean over sources of the per-source log loss (each source counts the same)."""
    splits = list(GroupKFold(n_splits=folds).split(Xtr, ytr, gtr))
    results, tasks = [], []
    for weighted in (False, True):
        w = source_weights(str_, soft["weight"]) if weighted else soft["weight"]
        for C in LR_C:
            p = np.zeros((len(ytr), len(TYPES)))
            for a, b in splits:
                m = Logistic(C).fit(Xtr[a], ytr[a], w[a])
                p[b] = softmax(full_raw(m.clf.classes_, m.raw(Xtr[b]), len(b)))
            results.append(candidate("logistic C=%g" % C, p, ytr, str_, ("logistic", C, weighted), soft))
        for depth in GBT_DEPTHS:
            for a, b in splits:
                tasks.append((depth, weighted, w[a], a, b))
    t = time.time()
    out = Parallel(n_jobs=jobs)(delayed(_fit_trees_staged)(d, Xtr[a], ytr[a], w, Xtr[b]) for d, _, w, a, b in tasks)
    log("  cross-validated tree fits (%d): %.0f s" % (len(tasks), time.time() - t))
    for depth in GBT_DEPTHS:
        for weighted in (False, True):
            ps = {r: np.zeros((len(ytr), len(TYPES))) for r in GBT_ROUNDS}
            for (d, wd, _, a, b), (classes, staged) in zip(tasks, out):
                if (d, wd) == (depth, weighted):
                    for r in GBT_ROUNDS:
                        ps[r][b] = softmax(full_raw(classes, staged[r], len(b)))
            for r in GBT_ROUNDS:
                results.append(candidate("trees depth %d, %d rounds" % (depth, r), ps[r], ytr, str_,
                                         ("trees", (depth, r), weighted), soft))
    return results


def _fit_open_leaf(depth, rounds, leaf, Xa, ya, wa, Xb):
    m = Gbt(depth, rounds, leaf).fit(Xa, ya, wa)
    return m.clf.classes_, m.raw(Xb)


def select_open_leaf(key, Xo, y, sources, groups, w, soft, folds, jobs):
    """The openings stage's smallest leaf by the same grouped cross-validation and criterion as select(),
    best first; none for a logistic first stage, which has no leaves."""
    if key[0] == "logistic":
        return []
    depth, rounds = key[1]
    splits = list(GroupKFold(n_splits=folds).split(Xo, y, groups))
    tasks = [(leaf, a, b) for leaf in OPEN_MIN_LEAF for a, b in splits]
    out = Parallel(n_jobs=jobs)(delayed(_fit_open_leaf)(depth, rounds, leaf, Xo[a], y[a], w[a], Xo[b])
                                for leaf, a, b in tasks)
    found = []
    for leaf in OPEN_MIN_LEAF:
        p = np.zeros((len(y), len(TYPES)))
        for (lf, a, b), (classes, raw) in zip(tasks, out):
            if lf == leaf:
                p[b] = softmax(full_raw(classes, raw, len(b)))
        c = candidate("openings stage, smallest leaf %d" % leaf, p, y, sources, key, soft)
        found.append({"min_leaf": leaf, "criterion": c["criterion"], "metrics": c["metrics"]})
    return sorted(found, key=lambda c: (c["criterion"], c["min_leaf"]))


def candidate(name, p, y, sources, key, soft):
    m = metrics(p, y, sources, soft)
    crit = float(np.mean([m["log_loss"][s] for s in SOURCES]))
    name += ", source-balanced weights" if key[2] else ""
    return {"name": name, "key": key, "criterion": crit, "metrics": m}


def make_model(key):
    kind, param, _ = key
    return Logistic(param) if kind == "logistic" else Gbt(*param)


# ---------------------------------------------------------------------------------------------- export

def export_trees(model, names, present):
    clf = model.clf
    classes = list(clf.classes_)
    init_present = clf._raw_predict_init(np.zeros((1, len(names))))[0]
    init = [math.log(MISSING_PRIOR)] * len(TYPES)
    for j, c in enumerate(classes):
        init[c] = float(init_present[j])
    trees = []
    for i in range(clf.estimators_.shape[0]):
        for j in range(clf.estimators_.shape[1]):
            t = clf.estimators_[i, j].tree_
            left, right = t.children_left.tolist(), t.children_right.tolist()
            leaf = [l < 0 for l in left]
            for k in range(t.node_count):
                if not leaf[k] and not (left[k] > k and right[k] > k):
                    sys.exit("a tree's children come before their parent")
            # Leaves need only their value, inner nodes only feature and threshold: the others are written as
            # short placeholders (-2 and 0) to keep the file small; the C++ side never reads them.
            trees.append({
                "class": int(classes[j]),
                "feature": [-2 if leaf[k] else int(t.feature[k]) for k in range(t.node_count)],
                "threshold": [-2 if leaf[k] else float(t.threshold[k]) for k in range(t.node_count)],
                "left": left,
                "right": right,
                "value": [float(t.value[k].reshape(-1)[0]) if leaf[k] else 0 for k in range(t.node_count)],
            })
    return {"kind": "gradient_boosted_trees", "learning_rate": float(clf.learning_rate), "init": init,
            "trees": trees}


def export_logistic(model, names):
    clf, sc = model.clf, model.scaler
    coef = [[0.0] * len(names) for _ in TYPES]
    intercept = [math.log(MISSING_PRIOR)] * len(TYPES)
    for j, c in enumerate(clf.classes_):
        coef[c] = [float(v) for v in clf.coef_[j]]
        intercept[c] = float(clf.intercept_[j])
    return {"kind": "logistic", "mean": [float(v) for v in sc.mean_], "scale": [float(v) for v in sc.scale_],
            "coef": coef, "intercept": intercept}


def evaluate_model(features, transform, model, known, F):
    """NumPy version of one stage of RoomShapePrior (src/openplace/detect/room_shape.cc): F holds the inputs named
    `known`, the stage reads those named `features`."""
    idx = [known.index(n) for n in features]
    X = F[:, idx].astype(np.float64)
    for j, t in enumerate(transform):
        if t == "log1p":
            X[:, j] = np.log1p(np.maximum(0.0, X[:, j]))
    n = len(X)
    if model["kind"] == "gradient_boosted_trees":
        X32 = X.astype(np.float32).astype(np.float64)
        s = np.zeros((n, len(model["init"])))
        rows = np.arange(n)
        for tree in model["trees"]:
            feature, thr = np.array(tree["feature"]), np.array(tree["threshold"], dtype=np.float64)
            left, right = np.array(tree["left"]), np.array(tree["right"])
            value = np.array(tree["value"], dtype=np.float64)
            node = np.zeros(n, dtype=np.int64)
            while True:
                inner = left[node] >= 0
                if not inner.any():
                    break
                f = np.where(inner, feature[node], 0)
                go_left = X32[rows, f] <= thr[node]
                node = np.where(inner, np.where(go_left, left[node], right[node]), node)
            s[:, tree["class"]] += value[node]
        raw = np.array(model["init"])[None, :] + model["learning_rate"] * s
    else:
        Z = (X - np.array(model["mean"])) / np.array(model["scale"])
        raw = np.array(model["intercept"])[None, :] + Z @ np.array(model["coef"]).T
    return raw, softmax(raw)


def evaluate_file(doc, all_names, F, neighbours):
    """Both stages, as RoomShapePrior::RoomProbabilities: F holds all features (RoomShapeFeatureNames order),
    neighbours the rows of each row's neighbours. Returns (first-stage p, final raw, final p)."""
    raw, p1 = evaluate_model(doc["features"], doc["transform"], doc["model"], all_names, F)
    if "openings" in doc:
        o = doc["openings"]
        k = F[:, all_names.index(OPENINGS_KNOWN)] > 0.5
        if k.any():  # as RoomShapePrior::Probabilities: the openings stage where the layout knows its doors
            raw_o, p_o = evaluate_model(o["features"], o["transform"], o["model"], all_names, F[k])
            raw, p1 = raw.copy(), p1.copy()
            raw[k], p1[k] = raw_o, p_o
    if "context" not in doc:
        return p1, raw, p1
    c = doc["context"]
    F2 = np.hstack([F, context_inputs(p1, neighbours)])
    raw2, p2 = evaluate_model(c["features"], c["transform"], c["model"], all_names + context_names(), F2)
    return p1, raw2, p2


def check_stage(features, transform, model_doc, known, F, model):
    """One stage of the file must reproduce scikit-learn's raw scores and probabilities (1e-9)."""
    idx = [known.index(n) for n in features]
    raw_file, p_file = evaluate_model(features, transform, model_doc, known, F)
    classes = model.clf.classes_
    raw_sk = model.raw(F[:, idx])
    p_sk = model.clf.predict_proba(model.transform(F[:, idx]) if model.kind != "logistic"
                                   else model.scaler.transform(model.transform(F[:, idx])))
    # sklearn's probabilities are over the trained classes; the file adds the untrained types with a small
    # constant score, so compare raw scores directly and probabilities renormalised over the trained classes.
    err_raw = float(np.max(np.abs(raw_file[:, classes] - raw_sk)))
    p_cond = p_file[:, classes] / p_file[:, classes].sum(axis=1, keepdims=True)
    err_p = float(np.max(np.abs(p_cond - p_sk)))
    p_full = softmax(full_raw(classes, raw_sk, len(F)))
    err_full = float(np.max(np.abs(p_full - p_file)))
    if not (err_raw < 1e-9 and err_p < 1e-9 and err_full < 1e-9):
        sys.exit("the re-implemented evaluation differs from scikit-learn: raw %.3g, p %.3g, full p %.3g"
                 % (err_raw, err_p, err_full))
    return err_raw, err_p, err_full


def check_file(doc, all_names, F, neighbours, model, context_model, open_model=None):
    errs = check_stage(doc["features"], doc["transform"], doc["model"], all_names, F, model)
    k = F[:, all_names.index(OPENINGS_KNOWN)] > 0.5 if OPENINGS_KNOWN in all_names else np.zeros(len(F), bool)
    if "openings" in doc and k.any():
        o = doc["openings"]
        errs = tuple(max(a, b) for a, b in zip(errs, check_stage(o["features"], o["transform"], o["model"],
                                                                 all_names, F[k], open_model)))
    if "context" in doc:
        p1, _, _ = evaluate_file(doc, all_names, F, neighbours)
        c = doc["context"]
        F2 = np.hstack([F, context_inputs(p1, neighbours)])
        errs = tuple(max(a, b) for a, b in zip(errs, check_stage(c["features"], c["transform"], c["model"],
                                                                 all_names + context_names(), F2, context_model)))
    return errs


def out_of_fold(key, X, y, w, groups, folds, jobs):
    """First-stage probabilities (all TYPES) of every row from the models of a GroupKFold that did not see it."""
    splits = list(GroupKFold(n_splits=folds).split(X, y, groups))
    models = Parallel(n_jobs=jobs)(delayed(make_model(key).fit)(X[a], y[a], w[a]) for a, _ in splits)
    p = np.zeros((len(y), len(TYPES)))
    for (_, b), m in zip(splits, models):
        p[b] = softmax(full_raw(m.clf.classes_, m.raw(X[b]), len(b)))
    return p


def fit_context(key, X, y, w, soft, src, groups, neighbours, tr, test, first, folds, jobs):
    """The context stage (stacking): the first stage's model family over the room's own features and
    context_inputs of its neighbours' first-stage probabilities. Training rows read their neighbours' out-of-fold
    probabilities (their in-sample ones would be overconfident); held-out rows the final first stage's, as at
    run time. Returns the cross-validated candidate, the model refitted on all training rows and the held-out
    probabilities."""
    p1 = np.zeros((len(y), len(TYPES)))
    p1[tr] = out_of_fold(key, X[tr], y[tr], w[tr], groups[tr], folds, jobs)
    p1[test] = softmax(full_raw(first.clf.classes_, first.raw(X[test]), int(test.sum())))
    # Neighbours are rooms of the same plan, so a row's neighbours are on its side of the split.
    X2 = np.hstack([X, context_inputs(p1, neighbours)])
    p_cv = out_of_fold(key, X2[tr], y[tr], w[tr], groups[tr], folds, jobs)
    cand = candidate("context stage over " + ("%s %s" % (key[0], key[1])), p_cv, y[tr], src[tr], key,
                     {k: v[tr] for k, v in soft.items()})
    model = make_model(key).fit(X2[tr], y[tr], w[tr])
    p_test = softmax(full_raw(model.clf.classes_, model.raw(X2[test]), int(test.sum())))
    return cand, model, p_test


# ---------------------------------------------------------------------------------------------- main

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--work", default="/tmp/op-plans")
    ap.add_argument("--out", default=MODEL_PATH)
    ap.add_argument("--answers", default="tests/data/room_shape/known_answers.json")
    ap.add_argument("--folds", type=int, default=3, help="GroupKFold folds for model selection")
    ap.add_argument("--jobs", type=int, default=2, help="parallel tree fits (the result does not depend on it)")
    ap.add_argument("--no-openings", dest="openings", action="store_false",
                    help="fit the first stage only (no openings stage; CubiCasa imported without its drawn doors)")
    ap.add_argument("--plan-doors", dest="scan_doors", action="store_false",
                    help="fit the openings stage on the plans' own doors instead of those found in scans of them "
                         "(measured worse on scans: docs/DETECTION.md)")
    ap.add_argument("--context", action="store_true",
                    help="also fit the context stage and keep it when it cross-validates better (off for the "
                         "shipped prior: docs/DETECTION.md)")
    args = ap.parse_args()
    t0 = time.time()
    binary = os.path.join(repo_path(args.build), "openplace")
    if not os.path.exists(binary):
        sys.exit("no binary at " + binary)
    os.makedirs(args.work, exist_ok=True)
    if not args.openings:
        IMPORT_ARGS["cubicasa"], IMPORT_DIRS["cubicasa"] = [], "cubicasa"
    args.scan_doors = args.scan_doors and args.openings
    ensure_imports(binary, args.work)
    all_names, data, plans = load_data(binary, args.work)
    if args.scan_doors:
        ensure_scan_doors(binary, args.work, args.jobs)
        scan_names, scan_data, _ = load_data(binary, args.work, SCAN_DOORS)
        if scan_names != all_names:
            sys.exit("features of the scan-door layouts: different columns")
        # The openings stage reads a scan's features, door counts included, from the plan's scan-door layout;
        # rooms whose plan could not be scanned do not know their doors.
        row_of = {(g, int(r)): i for i, (g, r) in enumerate(zip(scan_data["group"], scan_data["room"]))}
        known_col = all_names.index(OPENINGS_KNOWN)
        scanned = np.zeros_like(data["X"])
        for i, (g, r) in enumerate(zip(data["group"], data["room"])):
            j = row_of.get((g, int(r)))
            if j is None or scan_data["type"][j] != data["type"][i]:
                scanned[i], scanned[i, known_col] = data["X"][i], 0.0
            else:
                scanned[i] = scan_data["X"][j]
        log("scan doors: %d of %d rooms from scans" % (int((scanned[:, known_col] > 0.5).sum()), len(scanned)))
    if not args.openings:  # the columns the openings stage alone reads are left out altogether
        keep = [j for j, n in enumerate(all_names) if n not in OPENING_FEATURES and n != OPENINGS_KNOWN]
        all_names = [all_names[j] for j in keep]
        data["X"] = data["X"][:, keep]
    F, y, src, grp, test = data["X"], data["y"], data["source"], data["group"], data["test"]

    bad = ~np.isfinite(F)
    nonfinite = {all_names[j]: int(bad[:, j].sum()) for j in range(F.shape[1]) if bad[:, j].any()}
    if nonfinite:
        sys.exit("features: NaN or inf in %s" % nonfinite)
    # Features without any spread in the training rooms carry nothing.
    spread = [n for j, n in enumerate(all_names) if np.ptp(F[~test, j]) > 0]
    dropped = [n for n in all_names if n not in spread]
    # The first stage reads no doors (2D maps have none); the openings stage reads them too, on the rooms of
    # layouts that know their doors.
    names = [n for n in spread if n not in OPENING_FEATURES and n != OPENINGS_KNOWN]
    open_names = names + [n for n in OPENING_FEATURES if n in spread]
    X = F[:, [all_names.index(n) for n in names]]
    F_open = scanned if args.scan_doors else F
    Xo = F_open[:, [all_names.index(n) for n in open_names]] if args.openings else None
    knows = F_open[:, all_names.index(OPENINGS_KNOWN)] > 0.5 if args.openings else np.zeros(len(F), bool)

    counts = {}
    for s in SOURCES:
        m = src == s
        counts[s] = {
            "plans": len(plans[s]),
            "plans_with_rooms": int(len(set(grp[m]))),
            "train_plans": int(len(set(grp[m & ~test]))), "held_out_plans": int(len(set(grp[m & test]))),
            "train_rooms": int((m & ~test).sum()), "held_out_rooms": int((m & test).sum()),
            "types_train": {t: int(((y == k) & m & ~test).sum()) for k, t in enumerate(TYPES)},
            "types_held_out": {t: int(((y == k) & m & test).sum()) for k, t in enumerate(TYPES)},
        }
    log(json.dumps(counts, indent=1))
    # Soft labels (SECONDARY_SHARE): training rooms of several types get a row per other type, appended after
    # the rooms' own rows, so that row i < n_rooms is still room i of `data` (held-out rows are never repeated).
    n_rooms = len(y)
    extra, extra_y, rw, extra_w = soft_label_rows(data["types"], y, ~test)
    idx = np.concatenate([np.arange(n_rooms), extra])
    X, y, src, grp, test = X[idx], np.concatenate([y, extra_y]), src[idx], grp[idx], test[idx]
    Xo = Xo[idx] if Xo is not None else None
    knows, types_of_rows = knows[idx], data["types"][idx]
    soft = {"primary": np.arange(len(y)) < n_rooms, "weight": np.concatenate([rw, extra_w])}
    secondary = {t: int((extra_y == k).sum()) for k, t in enumerate(TYPES) if (extra_y == k).any()}
    log("soft labels: %d training rooms of several types teach also %s" % (int((rw < 1).sum()), secondary))
    present = np.array(sorted(set(y[~test])))
    log("types without training rooms:", [TYPES[k] for k in range(len(TYPES)) if k not in present])

    tr = ~test
    t = time.time()
    soft_tr = {k: v[tr] for k, v in soft.items()}
    results = select(X[tr], y[tr], src[tr], grp[tr], soft_tr, args.folds, args.jobs)
    log("model selection: %.0f s" % (time.time() - t))
    results.sort(key=lambda r: (r["criterion"], r["name"]))
    for r in results:
        log("  cv %-62s loss %.4f  acc r2v %.3f cubicasa %.3f" % (
            r["name"], r["criterion"], r["metrics"]["accuracy"]["r2v"], r["metrics"]["accuracy"]["cubicasa"]))

    # The best of each family and weighting is refitted on all training plans and reported on the held-out
    # plans; the shipped model is the selection-best one whose file fits in MAX_FILE_BYTES.
    finalists, seen = [], set()
    for r in results:
        fam = (r["key"][0], r["key"][2])
        if fam not in seen:
            seen.add(fam)
            finalists.append(r)
    w_tr = {False: soft_tr["weight"], True: source_weights(src[tr], soft_tr["weight"])}
    t = time.time()
    models = Parallel(n_jobs=args.jobs)(delayed(make_model(r["key"]).fit)(X[tr], y[tr], w_tr[r["key"][2]])
                                        for r in finalists)
    log("final fits: %.0f s" % (time.time() - t))
    report, chosen = [], None
    for r, model in zip(finalists, models):
        p = softmax(full_raw(model.clf.classes_, model.raw(X[test]), int(test.sum())))
        m = metrics(p, y[test], src[test])
        log("held out %-62s acc r2v %.3f cubicasa %.3f all %.3f  loss %.4f" % (
            r["name"], m["accuracy"]["r2v"], m["accuracy"]["cubicasa"], m["accuracy"]["all"],
            m["log_loss"]["all"]))
        report.append({"model": r["name"], "cv": r["metrics"], "cv_criterion": r["criterion"],
                       "held_out": m})
        if chosen is None:
            mdl = export_trees(model, names, present) if model.kind != "logistic" else export_logistic(model, names)
            size = len(json.dumps(mdl, separators=(",", ":")))
            if size < MAX_FILE_BYTES:
                chosen = (r, model, mdl, p, m)
            else:
                log("  (%d bytes: too big to ship)" % size)
    r, model, mdl, p, m = chosen
    log("shipping:", r["name"])

    # The openings stage: the chosen family and settings over the features and the doors, fitted on the
    # training rooms whose layouts know their doors; it replaces the first stage on such rooms.
    openings, open_model, openings_report = None, None, None
    if args.openings and not args.context:
        ko = tr & knows
        soft_o = {k: v[ko] for k, v in soft.items()}
        w_o = source_weights(src[ko], soft_o["weight"]) if r["key"][2] else soft_o["weight"]
        leaf_cv = select_open_leaf(r["key"], Xo[ko], y[ko], src[ko], grp[ko], w_o, soft_o, args.folds, args.jobs)
        best_leaf = leaf_cv[0]["min_leaf"] if leaf_cv else None
        for c in leaf_cv:
            log("  openings stage cv, smallest leaf %3d: loss %.4f  acc r2v %.3f cubicasa %.3f" % (
                c["min_leaf"], c["criterion"], c["metrics"]["accuracy"]["r2v"], c["metrics"]["accuracy"]["cubicasa"]))
        open_model = (Gbt(*r["key"][1], min_leaf=best_leaf) if leaf_cv else make_model(r["key"])).fit(
            Xo[ko], y[ko], w_o)
        kt = knows[test]
        p_open = p.copy()
        p_open[kt] = softmax(full_raw(open_model.clf.classes_, open_model.raw(Xo[test][kt]), int(kt.sum())))
        m_open = metrics(p_open, y[test], src[test])
        log("openings stage on %d training rooms: held out acc r2v %.3f cubicasa %.3f all %.3f loss %.4f "
            "(first stage alone: r2v %.3f cubicasa %.3f)" % (
                ko.sum(), m_open["accuracy"]["r2v"], m_open["accuracy"]["cubicasa"], m_open["accuracy"]["all"],
                m_open["log_loss"]["all"], m["accuracy"]["r2v"], m["accuracy"]["cubicasa"]))
        openings = {"features": open_names,
                    "transform": ["log1p" if open_model.kind == "logistic" else "none"] * len(open_names),
                    "model": export_trees(open_model, open_names, present) if open_model.kind != "logistic"
                    else export_logistic(open_model, open_names)}
        openings_report = {"doors": "found in 3D scans of the plans (synth --layout, then segment --rooms)"
                           if args.scan_doors else "the plans' own (R2V's drawn doors, CubiCasa's drawings)",
                           "training_rooms": int(ko.sum()), "held_out_rooms_with_openings": int(kt.sum()),
                           "min_samples_leaf": best_leaf,
                           "min_samples_leaf_cv": [{"min_samples_leaf": c["min_leaf"], "cv_criterion": c["criterion"],
                                                    "cv": c["metrics"]} for c in leaf_cv],
                           "held_out_first_stage_alone": m, "held_out": m_open}
        p, m = p_open, m_open

    # With --context: the context stage, kept when its cross-validated criterion beats the first stage's.
    nb = [data["neighbours"][i] for i in idx]
    context, ctx_model, context_report = None, None, None
    if args.context:
        t = time.time()
        w_all = soft["weight"].copy()
        w_all[tr] = w_tr[r["key"][2]]
        ctx_cand, ctx_model, p_ctx = fit_context(r["key"], X, y, w_all, soft, src, grp, nb, tr, test, model,
                                                    args.folds, args.jobs)
        m_ctx = metrics(p_ctx, y[test], src[test])
        log("context stage: %.0f s; cv loss %.4f (first stage %.4f); held out acc r2v %.3f cubicasa %.3f loss %.4f"
            % (time.time() - t, ctx_cand["criterion"], r["criterion"], m_ctx["accuracy"]["r2v"],
               m_ctx["accuracy"]["cubicasa"], m_ctx["log_loss"]["all"]))
        context_report = {"cv_criterion": ctx_cand["criterion"], "first_stage_cv_criterion": r["criterion"],
                          "held_out": m_ctx, "kept": ctx_cand["criterion"] < r["criterion"]}
    if context_report and context_report["kept"]:
        names2 = names + context_names()
        context = {"features": names2, "transform": ["none"] * len(names2),
                   "model": export_trees(ctx_model, names2, present) if ctx_model.kind != "logistic"
                   else export_logistic(ctx_model, names2)}
        report.append({"model": ctx_cand["name"], "cv": ctx_cand["metrics"], "cv_criterion": ctx_cand["criterion"],
                       "held_out": m_ctx})
        p, m = p_ctx, m_ctx

    pred = p.argmax(axis=1)
    yt = y[test]
    recall = {t: (float(np.mean(pred[yt == k] == k)) if (yt == k).any() else None) for k, t in enumerate(TYPES)}
    confusion = [[int(((yt == a) & (pred == b)).sum()) for b in range(len(TYPES))] for a in range(len(TYPES))]
    # Open-plan rooms carry several types: a prediction of any of them is also counted, separately.
    hit_any = np.array([TYPES[k] in ts.split("|") for k, ts in zip(pred, types_of_rows[test])])
    any_type = {s: float(np.mean(hit_any[src[test] == s])) for s in SOURCES}
    any_type["all"] = float(np.mean(hit_any))
    if model.kind == "logistic":
        importance = None
    else:
        imp = model.clf.feature_importances_
        importance = {names[j]: float(imp[j]) for j in np.argsort(-imp)}

    doc = {
        "format": "openplace-room-shape-prior",
        "format_version": 2 if context else 1,
        "types": TYPES,
        "features": names,
        "transform": ["log1p" if model.kind == "logistic" else "none"] * len(names),
        "model": mdl,
        "training": {
            "data": {
                "sets": {s: "../shared/data/" + f + " (imported with openplace import " + s + ")"
                         for s, f in SOURCES.items()},
                "counts": counts,
                "label": "primary type (the features CSV's type column) in the prior's vocabulary",
                "soft_labels": {"rule": "a training room of k > 0 other types (the types column) weighs 1 / (1 + s k) "
                                        "for its primary type and s / (1 + s k) for each other type",
                                "s": SECONDARY_SHARE, "rooms": int((rw < 1).sum()), "other_types": secondary},
                "types_without_training_rooms": [TYPES[k] for k in range(len(TYPES)) if k not in present],
                "missing_type_raw_score": "log(%g)" % MISSING_PRIOR,
                "notes": "The plans have no metric scale: R2V's import scales by doors, bathtubs and toilets; "
                         "CubiCasa's sets each plan's median bedroom to 10.5 m2 (or, without bedrooms, its median "
                         "room to 7 m2), so CubiCasa bedroom areas are narrower than real ones (interquartile "
                         "10.9-12.2 m2). CubiCasa's 'other' is its catch-all class (Room, Hall, Office, Utility, "
                         "garage ...); R2V's 'other' holds balconies, pipe spaces, stairs and unlabelled rooms.",
            },
            "split": {
                "rule": 'held out when int(sha1(source + "/" + plan).hexdigest(), 16) % 5 == 0',
                "selection": "%d-fold GroupKFold by plan over the training plans; criterion: mean over sources of "
                             "the per-source log loss; the best is refitted on all training plans" % args.folds,
                "held_out_plans": {s: sorted(set(data["plan"][idx][(src == s) & test])) for s in SOURCES},
            },
            "features": {"computed_by": "openplace features (RoomShapeFeatures)", "all": all_names,
                         "dropped_constant": dropped, "nonfinite_values": 0},
            "model": r["name"] + (", then a context stage over its neighbours' probabilities" if context else ""),
            "held_out": {"accuracy": m["accuracy"], "log_loss": m["log_loss"]["all"],
                         "log_loss_per_source": {s: m["log_loss"][s] for s in SOURCES},
                         "accuracy_any_of_types": any_type,
                         "per_class_recall": recall, "confusion_true_by_predicted": confusion},
            "compared": report,
            "cross_validation": [[r["name"], r["criterion"], r["metrics"]["accuracy"]["r2v"],
                                  r["metrics"]["accuracy"]["cubicasa"]] for r in results],
            "feature_importances": importance,
            "script": "tools/train_room_shape.py",
            "sklearn_version": sklearn.__version__,
            "numpy_version": np.__version__,
        },
    }
    if context_report:
        doc["training"]["context_stage"] = context_report
    if openings:
        doc["openings"] = openings
        doc["training"]["openings_stage"] = openings_report
    if context:
        doc["context"] = context
    text = json.dumps(doc, sort_keys=True, separators=(",", ":")) + "\n"
    doc = json.loads(text)  # check what is written, as read back
    # Held-out rows and their neighbours (same plans), renumbered.
    rows_test = np.where(test)[0]
    new_row = {int(i): k for k, i in enumerate(rows_test)}
    nb_test = [[new_row[j] for j in nb[i]] for i in rows_test]
    errs = check_file(doc, all_names, F_open[rows_test], nb_test, model, ctx_model, open_model)
    _, _, p_file = evaluate_file(doc, all_names, F_open[rows_test], nb_test)
    if float(np.max(np.abs(p_file - p))) > 1e-9:
        sys.exit("the file's two-stage evaluation differs from the held-out probabilities reported")
    log("evaluation check on %d held-out rooms: max |raw| %.2g, |p| %.2g, |p over 10 types| %.2g"
        % (test.sum(), *errs))
    out = repo_path(args.out)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w") as f:
        f.write(text)
    log("wrote %s (%d bytes)" % (out, len(text)))

    # Known answers for the C++ test.
    layout = os.path.join(ROOT, TEST_LAYOUT)
    if os.path.exists(layout):
        def answers_of(path):
            header, rows = read_features_csv(run([binary, "features", path, "--neighbours", "--quiet"]))
            columns = header[5:-1]
            if any(n not in columns for n in all_names):
                sys.exit("features of the test layout: different columns")
            Fk = np.array([[float(row[5 + columns.index(n)]) for n in all_names] for row in rows])
            ids = [int(row[1]) for row in rows]
            nbk = [[ids.index(int(j)) for j in row[-1].split()] for row in rows]
            check_file(doc, all_names, Fk, nbk, model, ctx_model, open_model)
            _, _, pk = evaluate_file(doc, all_names, Fk, nbk)
            return rows, ids, nbk, Fk, pk
        rows, ids, nbk, Fk, pk = answers_of(layout)
        answers = {"layout": TEST_LAYOUT, "model": MODEL_PATH, "types": TYPES, "feature_names": all_names,
                   "room_ids": ids, "room_types": [row[3] for row in rows], "neighbours": nbk,
                   "features": Fk.tolist(), "probabilities": pk.tolist()}
        if openings:
            _, _, _, Fd, pd = answers_of(os.path.join(ROOT, TEST_LAYOUT_DOORS))
            answers.update({"layout_with_doors": TEST_LAYOUT_DOORS, "features_with_doors": Fd.tolist(),
                            "probabilities_with_doors": pd.tolist()})
        atext = json.dumps(answers, sort_keys=True, indent=1) + "\n"
        aout = repo_path(args.answers)
        os.makedirs(os.path.dirname(aout), exist_ok=True)
        with open(aout, "w") as f:
            f.write(atext)
        log("wrote %s (%d rooms)" % (aout, len(rows)))
        for row, pr in zip(rows, pk):
            log("  room %s %-12s -> %s %.3f" % (row[1], row[3], TYPES[int(pr.argmax())], pr.max()))
    else:
        log("no %s: known answers not written" % TEST_LAYOUT)

    log("per-class recall (held out):", json.dumps(recall))
    if importance:
        log("importances:", json.dumps(dict(list(importance.items())[:8])))
    log("total %.0f s" % (time.time() - t0))


if __name__ == "__main__":
    main()
