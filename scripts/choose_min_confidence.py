#!/usr/bin/python3
"""Chooses DGRParameters::confidence.min_confidence from the calibration run, never from a test set.

  scripts/choose_min_confidence.py build/confidence_calibration/benchmark/results.csv

Refits the logistic confidence model (the same fit as pcl_dgr_benchmark --fit-confidence:
standardised features, L2 1.0 on them, Newton's method) in 10 folds grouped by pair, so that every
problem gets a confidence from a model that never saw it or its moved copy. Prints precision among
converged and right poses not trusted per threshold, overall and at 10-30 % / 10-50 % overlap, and
the lowest threshold at which the 10-50 % problems reach the target precision (--target, 0.97) and,
with --kind, every kind of data (rooms, objects, ...) reaches --kind-target (0.95) over all its
problems: one threshold serves every scale, so no kind may pay for the others.
"""
import argparse
import csv
import sys

import numpy as np


def fit(x, y, l2=1.0):
    mean, scale = x.mean(0), x.std(0)
    scale[scale < 1e-12] = 1.0
    z = np.c_[(x - mean) / scale, np.ones(len(x))]
    beta = np.zeros(z.shape[1])
    penalty = np.full(z.shape[1], l2)
    penalty[-1] = 0.0
    for _ in range(100):
        p = 1.0 / (1.0 + np.exp(-z @ beta))
        w = np.maximum(p * (1.0 - p), 1e-9)
        grad = z.T @ (p - y) + penalty * beta
        hess = z.T @ (z * w[:, None]) + np.diag(penalty + 1e-9)
        step = np.linalg.solve(hess, grad)
        beta -= step
        if np.abs(step).max() < 1e-10:
            break
    coef = beta[:-1] / scale
    return coef, beta[-1] - coef @ mean


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv", help="results.csv of the calibration run (pcl_dgr_benchmark, confidence.min_confidence=0)")
    ap.add_argument("--target", type=float, default=0.97, help="precision wanted at 10-50 %% overlap")
    ap.add_argument("--folds", type=int, default=10)
    ap.add_argument("--degenerate-constraint", type=float, default=1e-3)
    ap.add_argument("--kind", action="append", default=[], metavar="NAME:PROBLEMS",
                    help="the next PROBLEMS rows of the CSV (in its order) are of kind NAME; repeat per kind")
    ap.add_argument("--kind-target", type=float, default=0.95, help="precision every kind must reach")
    args = ap.parse_args()
    with open(args.csv, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["method"] == "dgr"]
    if not rows:
        sys.exit("choose_min_confidence.py: no 'dgr' rows in %s" % args.csv)
    names = [k for k in rows[0] if k.startswith("conf_")]
    x = np.array([[float(r[k]) for k in names] for r in rows])
    y = np.array([r["success"] == "1" for r in rows])
    overlap = np.array([float(r["overlap"]) for r in rows])
    # The constraint enters the model as its log (ConfidenceFeatures::values()).
    degenerate = x[:, names.index("conf_log_constraint")] < np.log(args.degenerate_constraint)
    rng = np.random.default_rng(0)
    fold_of = {p: rng.integers(0, args.folds) for p in sorted({r["pair"] for r in rows})}
    folds = np.array([fold_of[r["pair"]] for r in rows])
    conf = np.zeros(len(rows))
    for k in range(args.folds):
        train = folds != k
        coef, icpt = fit(x[train], y[train].astype(float))
        conf[~train] = 1.0 / (1.0 + np.exp(-(x[~train] @ coef + icpt)))
    conf[degenerate] = 0.0

    kinds = []
    start = 0
    for spec in args.kind:
        name, count = spec.rsplit(":", 1)
        m = np.zeros(len(rows), bool)
        m[start:start + int(count)] = True
        kinds.append((name, m))
        start += int(count)
    if kinds and start != len(rows):
        sys.exit("choose_min_confidence.py: --kind counts sum to %d, the CSV has %d dgr rows" % (start, len(rows)))

    def kinds_reach(t):
        for _, m in kinds:
            c = (conf >= t) & m
            if c.any() and y[c].mean() < args.kind_target:
                return False
        return True

    subsets = [("all", np.ones(len(rows), bool)), ("10-30 %", (overlap >= 0.1) & (overlap < 0.3)),
               ("10-50 %", (overlap >= 0.1) & (overlap < 0.5))]
    print("%d problems, %d right; %d-fold cross-validated confidence" % (len(rows), y.sum(), args.folds))
    print("| min_confidence | " + " | ".join("%s: precision (wrong) / right not trusted" % n for n, _ in subsets) + " |")
    print("|---|" + "---|" * len(subsets))
    chosen = None
    for t in np.round(np.arange(0.5, 0.951, 0.05), 2):
        cells = []
        for name, m in subsets:
            c = (conf >= t) & m
            prec = y[c].mean() if c.any() else float("nan")
            cells.append("%.1f %% (%d) / %d" % (100 * prec, (c & ~y).sum(), (m & y & ~c).sum()))
            if name == "10-50 %" and chosen is None and prec >= args.target and kinds_reach(t):
                chosen = t
        print("| %.2f | %s |" % (t, " | ".join(cells)))
    if chosen is None:
        sys.exit("no threshold up to 0.95 reaches %.1f %% at 10-50 %% overlap%s" %
                 (100 * args.target, " with every kind at %.1f %%" % (100 * args.kind_target) if kinds else ""))
    if kinds:
        print("\n| kind at %.2f | problems | right | converged | precision among converged | right poses converged |" % chosen)
        print("|---|---|---|---|---|---|")
        for name, m in kinds:
            c = (conf >= chosen) & m
            print("| %s | %d | %d | %d | %.1f %% | %.1f %% |" % (name, m.sum(), (m & y).sum(), c.sum(),
                  100 * y[c].mean() if c.any() else float("nan"), 100 * (c & y).sum() / max(1, (m & y).sum())))
    print("\nmin_confidence = %.2f (lowest threshold with >= %.1f %% right among converged at 10-50 %% overlap%s)"
          % (chosen, 100 * args.target,
             " and >= %.1f %% for every kind" % (100 * args.kind_target) if kinds else ""))


if __name__ == "__main__":
    main()
