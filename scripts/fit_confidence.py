#!/usr/bin/python3
"""Fits DGRParameters::confidence.out_of_domain_model over several calibration runs.

  scripts/fit_confidence.py RUN.csv [RUN.csv ...] --kind rooms:720 --kind objects:560 ...

The runs are pcl_dgr_benchmark results.csv files of the same problems in the same order (--kind
counts the rows of each kind in that order, as in choose_min_confidence.py) under different
settings: the network off, coarser automatic voxels. Only the rows the out-of-domain model serves
take part: no weights (conf_unweighted 1) or fewer than --min-voxels-across voxels across. The fit
is the one of choose_min_confidence.py (standardised features, L2 1.0, Newton's method) on every
conf_ column. Prints the 10-fold cross-validated precision among converged and the right poses not
trusted per threshold (folds grouped by pair, so no problem is scored by a model that saw it or its
moved copy in any run), the lowest threshold at which every kind reaches --kind-target (0.95)
precision (DGRParameters::confidence.out_of_domain_min_confidence) with the table per kind there, then the C++
initialiser of the model fitted on all of them.
"""
import argparse
import csv
import importlib.util
import os
import sys

import numpy as np

spec = importlib.util.spec_from_file_location(
    "choose_min_confidence", os.path.join(os.path.dirname(os.path.abspath(__file__)), "choose_min_confidence.py"))
choose = importlib.util.module_from_spec(spec)
spec.loader.exec_module(choose)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv", nargs="+", help="results.csv of calibration runs (min_confidence=0)")
    ap.add_argument("--kind", action="append", default=[], metavar="NAME:PROBLEMS",
                    help="the next PROBLEMS rows of each CSV are of kind NAME; repeat per kind")
    ap.add_argument("--min-voxels-across", type=float, default=30.0,
                    help="DGRParameters::confidence.min_voxels_across")
    ap.add_argument("--kind-target", type=float, default=0.95, help="precision every kind must reach")
    ap.add_argument("--folds", type=int, default=10)
    ap.add_argument("--degenerate-constraint", type=float, default=1e-3)
    args = ap.parse_args()
    rows, kinds = [], []
    for path in args.csv:
        with open(path, newline="") as f:
            run = [r for r in csv.DictReader(f) if r["method"] == "dgr"]
        names_of_run = []
        for spec_ in args.kind:
            name, count = spec_.rsplit(":", 1)
            names_of_run += [name] * int(count)
        if args.kind and len(names_of_run) != len(run):
            sys.exit("fit_confidence.py: --kind counts sum to %d, %s has %d dgr rows" % (len(names_of_run), path, len(run)))
        for k, r in enumerate(run):
            if float(r["conf_unweighted"]) == 1.0 or float(r["voxels_across"]) < args.min_voxels_across:
                rows.append(r)
                kinds.append(names_of_run[k] if args.kind else "all")
    if not rows:
        sys.exit("fit_confidence.py: no out-of-domain rows")
    names = [k for k in rows[0] if k.startswith("conf_")]
    x = np.array([[float(r[k]) for k in names] for r in rows])
    y = np.array([r["success"] == "1" for r in rows])
    kinds = np.array(kinds)
    degenerate = x[:, names.index("conf_log_constraint")] < np.log(args.degenerate_constraint)
    rng = np.random.default_rng(0)
    groups = sorted({(kinds[i], r["pair"]) for i, r in enumerate(rows)})
    fold_of = {g: rng.integers(0, args.folds) for g in groups}
    folds = np.array([fold_of[(kinds[i], r["pair"])] for i, r in enumerate(rows)])
    conf = np.zeros(len(rows))
    for k in range(args.folds):
        train = folds != k
        coef, icpt = choose.fit(x[train], y[train].astype(float))
        conf[~train] = 1.0 / (1.0 + np.exp(-(x[~train] @ coef + icpt)))
    conf[degenerate] = 0.0

    print("%d out-of-domain problems (%d unweighted), %d right; %d-fold cross-validated confidence" %
          (len(rows), int(x[:, names.index("conf_unweighted")].sum()), y.sum(), args.folds))
    print("| min_confidence | precision among converged (wrong) | right not trusted |")
    print("|---|---|---|")
    for t in np.round(np.arange(0.5, 0.951, 0.05), 2):
        c = conf >= t
        print("| %.2f | %.1f %% (%d) | %d of %d |" % (t, 100 * y[c].mean() if c.any() else float("nan"), (c & ~y).sum(),
                                                    (y & ~c).sum(), y.sum()))
    def kinds_reach(t):
        for name in dict.fromkeys(kinds):
            c = (conf >= t) & (kinds == name)
            if c.any() and y[c].mean() < args.kind_target:
                return False
        return True
    chosen = next((t for t in np.round(np.arange(0.5, 0.991, 0.01), 2) if kinds_reach(t)), None)
    if chosen is None:
        sys.exit("no threshold up to 0.99 gives every kind %.1f %% precision" % (100 * args.kind_target))
    t = chosen
    print("\nout_of_domain_min_confidence = %.2f (lowest threshold with >= %.1f %% right among converged for every kind)"
          % (t, 100 * args.kind_target))
    print("\n| kind at %.2f | problems | right | converged | precision among converged | right poses converged |" % t)
    print("|---|---|---|---|---|---|")
    for name in dict.fromkeys(kinds):
        m = kinds == name
        c = (conf >= t) & m
        print("| %s | %d | %d | %d | %.1f %% | %.1f %% |" % (name, m.sum(), (m & y).sum(), c.sum(),
              100 * y[c].mean() if c.any() else float("nan"), 100 * (c & y).sum() / max(1, (m & y).sum())))
    coef, icpt = choose.fit(x, y.astype(float))
    print("\n// features: " + " ".join(n[len("conf_"):] for n in names))
    print("m.coefficients = {%s};" % ", ".join("%.6g" % c for c in coef))
    print("m.intercept = %.6g;" % icpt)


if __name__ == "__main__":
    main()
