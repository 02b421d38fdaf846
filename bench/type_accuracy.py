#!/usr/bin/env python3
"""Room-type accuracy on true room polygons, on sets not used for fitting; markdown tables.

    python3 bench/type_accuracy.py [--sets synthetic r2v cubicasa] [--limit N] [--workdir DIR] [--build build]

Every plan is built with `openplace build SCAN --rooms ROOMS` (the true room polygons without the truth's doors
and open connections, so only the typing is measured; a prior with an openings stage finds both in the scan, as
a segmentation would) and scored with `openplace eval classify --json`. Each set is built once per ablation:

  synthetic  synthetic labelled scans, seeds 301-320 (as bench/run_sets.py makes them);
  r2v        the R2V plans held out from the shape prior (data/priors/room_shape.json, training.split
             .held_out_plans.r2v), synthesised with their fixtures into labelled 3D scans;
  cubicasa   the held-out CubiCasa plans the same way, built as unlabelled scans (--ignore-labels); with
             --openings imported with their drawn doors and windows (`import cubicasa --openings`), so that
             the scans have them where the plan does. Imported with `--open-boundaries` (unless
             --no-open-boundaries), so that the scans have no wall where the plan's rooms meet without one
             (open kitchens and halls).

--shape-prior FILE builds the prior's ablation with another prior (a candidate from tools/train_room_shape.py);
the held-out plans are always the shipped prior's.

Ablations: "views only" (--no-shape-prior) and "shape + views" (the shipped prior); on the unlabelled
CubiCasa builds these are "no evidence" and "shape only". Room-weighted accuracy and F1 are
sum(x * rooms) / sum(rooms) over the plans that every ablation of the set built; per-type recall sums the
confusion matrices (rows: truth types in the map's "types" order, last row: truth types outside that
vocabulary). A diagnostic row scores the shape prior alone: the argmax of the shape_probabilities that the
shape-prior maps store per room, before the build fuses them with the views and the calibration's biases. Scans already in the work directory are reused; maps are rebuilt. A plan that fails to
synthesise, build or evaluate is counted, its reason printed, and the run goes on. Sets read from
../shared/data are skipped with a message when it is absent. Uses only the standard library.
"""
import argparse
import collections
import hashlib
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")
PRIOR = os.path.join(ROOT, "data", "priors", "room_shape.json")
SOURCES = {"r2v": "r2v_lifull_floorplan_vectors", "cubicasa": "cubicasa5k_roomtype_rasters"}
PREBUILT = "/tmp/op-plans"  # a batch import of both sources, reused when it holds the layouts
OUTSIDE = "(outside the vocabulary)"


SHAPE_ARGMAX = "shapeargmax"


class StepError(Exception):
    pass


def shape_argmax(mdir, truth):
    """An eval-classify-like record for the shape prior's own argmax, read from a shape-prior map's rooms.

    Diagnostic, computed here rather than by `eval classify`: truth types outside the prior's vocabulary count as
    'other' (what eval classify does on these sets); a room with several truth types counts as right when the
    argmax is any of them. Only accuracy and the confusion matrix are filled in."""
    types = json.load(open(PRIOR))["types"]
    rooms = {r["id"]: r for r in json.load(open(os.path.join(mdir, "map.json")))["rooms"]}
    confusion = [[0] * len(types) for _ in range(len(types) + 1)]
    n = hits = 0
    for t in json.load(open(truth))["rooms"]:
        r = rooms.get(t["id"])
        if not r or not r.get("shape_probabilities"):
            continue
        sp = r["shape_probabilities"]
        pred = max(types, key=lambda k: sp.get(k, -1.0))
        options = [x if x in types else "other" for x in (t.get("types") or [t["type"]])]
        row = pred if pred in options else (t["type"] if t["type"] in types else "other")
        confusion[types.index(row)][types.index(pred)] += 1
        n += 1
        hits += pred in options
    return {"rooms": n, "accuracy": hits / n if n else 0.0, "f1": None, "mAP": None, "types": types,
            "confusion": confusion, "matched_rooms": n, "truth_rooms": len(json.load(open(truth))["rooms"])}


def run(args, timings, step):
    t0 = time.monotonic()
    try:
        p = subprocess.run(args, capture_output=True, text=True)
    except OSError as e:
        raise StepError(f"{step}: {e}")
    timings.setdefault(step, []).append(time.monotonic() - t0)
    if p.returncode != 0:
        lines = [l.strip() for l in (p.stderr or p.stdout).splitlines()
                 if l.strip() and "warning:" not in l and not l.startswith("Run with --help")]
        raise StepError(f"{step}: exit {p.returncode}: {' / '.join(lines)[:300] if lines else '(no message)'}")
    return p.stdout


def mean(values):
    return statistics.mean(values) if values else float("nan")


def rooms_without_doors(truth, path):
    """The truth's rooms without its doors and open connections nor a claim to know them, written to PATH: what
    the build is given."""
    doc = json.load(open(truth))
    doc["doors"] = []
    doc.get("metadata", {}).pop("openings", None)
    with open(path + ".part", "w") as f:
        json.dump(doc, f)
    os.replace(path + ".part", path)
    return path


def held_out_ids(source):
    """The plan ids of `source` held out from the shape prior's fit."""
    split = json.load(open(PRIOR))["training"]["split"]
    return list(split["held_out_plans"][source]), split["rule"]


def rule_holds(source, plan):
    # the rule as stored in the prior: int(sha1(source + "/" + plan).hexdigest(), 16) % 5 == 0
    return int(hashlib.sha1((source + "/" + plan).encode()).hexdigest(), 16) % 5 == 0


class Runner:
    def __init__(self, build, workdir, limit, shape_prior=None, openings=False, open_boundaries=False):
        self.op = os.path.join(ROOT, build, "openplace")
        self.workdir = workdir
        self.limit = limit
        self.prior_args = ["--shape-prior", shape_prior] if shape_prior else []
        self.openings = openings
        self.open_boundaries = open_boundaries

    def dir_of(self, name):
        """Work and prebuilt directory name of a set: CubiCasa imported with its openings or open boundaries has
        scans of its own."""
        if name != "cubicasa":
            return name
        return name + ("-openings" if self.openings else "") + ("-open" if self.open_boundaries else "")

    # ----- scans -----

    def layouts(self, name, timings):
        """Directory of imported layouts for a source: the work dir's, else the prebuilt batch, else import."""
        mine = os.path.join(self.workdir, self.dir_of(name), "layouts")
        ids, _ = held_out_ids(name)
        for d in (mine, os.path.join(PREBUILT, self.dir_of(name))):
            if os.path.exists(os.path.join(d, "import_report.json")) and \
                    all(os.path.exists(os.path.join(d, i + ".json")) for i in ids[: self.limit]):
                return d
        extra = []
        if name == "cubicasa":
            extra = (["--openings"] if self.openings else []) + (["--open-boundaries"] if self.open_boundaries else [])
        run([self.op, "import", name, os.path.join(SHARED, SOURCES[name]), "--out", mine, "--quiet", *extra],
            timings, "import")
        return mine

    def plans(self, name, timings, failures):
        """(plan id, scan dir) per plan of a set that has a scan; failures get (plan, reason)."""
        work = os.path.join(self.workdir, self.dir_of(name))
        os.makedirs(work, exist_ok=True)
        out = []
        if name == "synthetic":
            seeds = list(range(301, 321))[: self.limit]
            print(f"synthetic: seeds {seeds[0]}-{seeds[-1]} ({len(seeds)} scans), rooms per floor 6 + seed % 13")
            for seed in seeds:
                d = os.path.join(work, f"b{seed}")
                try:
                    if not all(os.path.exists(os.path.join(d, f)) for f in ("truth.json", "scan.ply")):
                        rooms = 6 + seed % 13
                        run([self.op, "synth", "--quiet", "--seed", str(seed), "--rooms-per-floor", str(rooms),
                             "--points", str(rooms * 60000), "--out", d], timings, "synth")
                    out.append((f"b{seed}", d))
                except StepError as e:
                    failures.append((f"b{seed}", str(e)))
            return out
        ids, rule = held_out_ids(name)
        layouts = self.layouts(name, timings)
        report = json.load(open(os.path.join(layouts, "import_report.json")))
        all_plans = sorted(f[:-5] for f in os.listdir(layouts) if f.endswith(".json") and f != "import_report.json")
        by_rule = {p for p in all_plans if rule_holds(name, p)}
        print(f"{name}: layouts {layouts} ({report['imported']} of {report['plans']} plans imported); held-out ids "
              f"from {PRIOR} [\"training\"][\"split\"][\"held_out_plans\"][\"{name}\"]: {len(ids)} plans (rule: {rule}; "
              f"the rule recomputed on the imported plans gives {len(by_rule)}, "
              f"{'the same set' if by_rule == set(ids) else 'A DIFFERENT SET'}); using the first {min(self.limit, len(ids))} "
              f"in sorted order ({sorted(ids)[0]} .. {sorted(ids)[min(self.limit, len(ids)) - 1]})")
        for plan in sorted(ids)[: self.limit]:
            d = os.path.join(work, plan)
            layout = os.path.join(layouts, plan + ".json")
            try:
                if not os.path.exists(layout):
                    raise StepError("no imported layout")
                if not all(os.path.exists(os.path.join(d, f)) for f in ("truth.json", "scan.ply")):
                    run([self.op, "synth", "--quiet", "--layout", layout, "--out", d], timings, "synth")
                out.append((plan, d))
            except StepError as e:
                failures.append((plan, str(e)))
        return out

    # ----- one set -----

    def run_set(self, name):
        if name != "synthetic" and not os.path.isdir(os.path.join(SHARED, SOURCES[name])):
            print(f"\n### {name}: skipped ({os.path.join(SHARED, SOURCES[name])} is absent)")
            return
        t_set = time.monotonic()
        timings, failures = {}, []
        if name == "cubicasa":
            base = ["--ignore-labels"]
            ablations = [("no evidence (unlabelled, --no-shape-prior)", "none", base + ["--no-shape-prior"]),
                         ("shape only (unlabelled, shipped prior)", "shape", base)]
        else:
            ablations = [("views only (--no-shape-prior)", "views", ["--no-shape-prior"]),
                         ("shape + views (shipped prior)", "shapeviews", [])]
        plans = self.plans(name, timings, failures)
        results = {key: {} for _, key, _ in ablations}
        for plan, d in plans:
            scan, truth = os.path.join(d, "scan.ply"), os.path.join(d, "truth.json")
            given = rooms_without_doors(truth, os.path.join(d, "rooms_given.json"))
            for label, key, extra in ablations:
                mdir = os.path.join(self.workdir, self.dir_of(name), f"{plan}_map_{key}")
                prior = [] if "--no-shape-prior" in extra else self.prior_args
                try:
                    run([self.op, "build", scan, "--rooms", given, "--no-snapshots", "--quiet", "--out", mdir] + extra
                        + prior, timings, f"build ({key})")
                    c = json.loads(run([self.op, "eval", "classify", "--json", "--map", mdir, "--truth", truth],
                                       timings, "eval classify"))
                    results[key][plan] = c
                    if not any(a == "--no-shape-prior" for a in extra):
                        results.setdefault(SHAPE_ARGMAX, {})[plan] = shape_argmax(mdir, truth)
                except (StepError, ValueError) as e:
                    failures.append((f"{plan} [{key}]", str(e)))
        ablations.append(("(diagnostic) shape prior alone: argmax of map.json shape_probabilities", SHAPE_ARGMAX, None))
        results.setdefault(SHAPE_ARGMAX, {})
        common = [p for p, _ in plans if all(p in results[k] for _, k, _ in ablations)]
        typed = [p for p in common if all(results[k][p]["rooms"] > 0 for _, k, _ in ablations)]
        print(f"\n### {name}: {len(typed)} plans scored ({len(plans)} scans; {len(common)} built in every ablation; "
              f"{len(common) - len(typed)} without typed rooms left out)\n")
        print("| ablation | plans | rooms (matched / truth) | accuracy | accuracy without truth 'other' | "
              "weighted F1 | mAP |")
        print("|---|---|---|---|---|---|---|")
        recalls = {}
        for label, key, _ in ablations:
            cs = [results[key][p] for p in typed]
            rooms = sum(c["rooms"] for c in cs)
            acc = sum(c["accuracy"] * c["rooms"] for c in cs) / rooms if rooms else float("nan")
            nan = float("nan")
            f1 = sum(c["f1"] * c["rooms"] for c in cs) / rooms if rooms and key != SHAPE_ARGMAX else nan
            mAP = sum(c["mAP"] * c["rooms"] for c in cs) / rooms if rooms and key != SHAPE_ARGMAX else nan
            support, hits = collections.Counter(), collections.Counter()
            errors = collections.defaultdict(collections.Counter)
            for c in cs:
                types = c["types"]
                for i, row in enumerate(c["confusion"]):
                    t = types[i] if i < len(types) else OUTSIDE
                    support[t] += sum(row)
                    if i < len(types):
                        hits[t] += row[i]
                    for j, n in enumerate(row):
                        if n and j != i:
                            errors[t][types[j]] += n
            recalls[key] = (support, hits, errors)
            no_other = [t for t in support if t not in ("other", OUTSIDE)]
            n_no = sum(support[t] for t in no_other)
            acc_no = sum(hits[t] for t in no_other) / n_no if n_no else float("nan")
            matched = sum(c.get("matched_rooms", 0) for c in cs)
            truth_rooms = sum(c.get("truth_rooms", 0) for c in cs)
            fmt = lambda x: "-" if x != x else f"{x:.3f}"
            print(f"| {label} | {len(cs)} | {rooms} ({matched} / {truth_rooms}) | {fmt(acc)} | {fmt(acc_no)} ({n_no} rooms) "
                  f"| {fmt(f1)} | {fmt(mAP)} |")
        # per-type recall, one column per ablation
        order = json.load(open(PRIOR))["types"]
        all_types = set().union(*(r[0].keys() for r in recalls.values()))
        supported = {t for t in all_types if any(r[0].get(t, 0) for r in recalls.values())}
        rows = [t for t in order if t in supported] + sorted(t for t in supported if t not in order and t != OUTSIDE)
        if OUTSIDE in supported:
            rows.append(OUTSIDE)
        print(f"\n{name}: per-type recall (hits / truth rooms, summed over the {len(typed)} plans; most frequent error)\n")
        print("| truth type | " + " | ".join(label for label, _, _ in ablations) + " |")
        print("|---|" + "---|" * len(ablations))
        for t in rows:
            cells = []
            for _, key, _ in ablations:
                support, hits, errors = recalls[key]
                n = support.get(t, 0)
                if n == 0:
                    cells.append("-")
                    continue
                top = errors[t].most_common(1)
                err = f"; -> {top[0][0]} {top[0][1]}" if top else ""
                cells.append(f"{hits[t] / n:.3f} ({hits[t]}/{n}{err})")
            print(f"| {t} | " + " | ".join(cells) + " |")
        vocabularies = {key: results[key][typed[0]]["types"] for _, key, _ in ablations} if typed else {}
        for label, key, _ in ablations:
            if key in vocabularies and "other" not in vocabularies[key] and recalls[key][0].get(OUTSIDE):
                print(f"\n(the {label} maps' vocabulary has no 'other': their truth 'other' rooms are the row "
                      f"{OUTSIDE} and always count as wrong)")
        if failures:
            reasons = collections.Counter(r for _, r in failures)
            print(f"\n{name}: {len(failures)} failures")
            for r, n in reasons.most_common():
                print(f"- {n} x {r}")
            for plan, r in failures[:20]:
                print(f"  - {plan}: {r}")
        total = time.monotonic() - t_set
        print(f"\n| time | step | total |\n|---|---|---|")
        for step, values in sorted(timings.items()):
            print(f"| time | {step} | {sum(values):.1f} s ({mean(values):.2f} s each, {len(values)} runs) |")
        print(f"| time | wall time of the set | {total:.1f} s |")
        sys.stdout.flush()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sets", nargs="+", choices=["synthetic", "r2v", "cubicasa"],
                        default=["synthetic", "r2v", "cubicasa"])
    parser.add_argument("--limit", type=int, default=60, help="plans per set (synthetic: at most its 20 seeds)")
    parser.add_argument("--workdir", default=os.path.join(os.environ.get("TMPDIR") or "/tmp", "openplace-types"))
    parser.add_argument("--build", default="build")
    parser.add_argument("--shape-prior", help="build the shape-prior ablations with this prior instead of the shipped one")
    parser.add_argument("--openings", action="store_true",
                        help="CubiCasa plans imported with their drawn doors and windows (import cubicasa --openings)")
    parser.add_argument("--open-boundaries", action=argparse.BooleanOptionalAction, default=True,
                        help="CubiCasa plans imported with open connections where rooms meet without a wall "
                             "(import cubicasa --open-boundaries; the default, as the calibrations and "
                             "tools/eval_select.py do): their scans have no wall there, as the building")
    args = parser.parse_args()
    runner = Runner(args.build, args.workdir, args.limit, args.shape_prior, args.openings, args.open_boundaries)
    binary = runner.op
    stamp = os.path.getmtime(binary)
    t0 = time.monotonic()
    print(f"openplace: {binary} (modified {time.ctime(stamp)}); work directory {args.workdir}")
    for name in args.sets:
        runner.run_set(name)
    print(f"\ntotal wall time: {time.monotonic() - t0:.1f} s")
    if os.path.getmtime(binary) != stamp:
        print(f"WARNING: {binary} changed during the run (modified {time.ctime(os.path.getmtime(binary))})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
