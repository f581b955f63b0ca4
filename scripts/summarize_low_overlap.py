#!/usr/bin/env python3
"""Where DGR and its oracle differ at low overlap, and what compatibility consensus changes.

Reads the benchmark's results.csv files (columns correspondences, gt_inliers, pose_inliers) and
prints markdown: recall, converged and wrong-but-converged per run; then, for every problem the
oracle registers and the default does not, whether the true pose had more support than the
estimate (the search missed it) or less (the scoring preferred a wrong pose).

Usage: summarize_low_overlap.py [--no-oracle] [--names OFF,ON] OFF_DIR ON_DIR   (OFF_DIR holds the dgr
and, unless --no-oracle, the dgr_oracle rows; --names labels the two runs, by default
"dgr (default)" and "dgr + compatibility consensus")
"""
import csv
import statistics
import sys


def load(path, method):
    return [r for r in csv.DictReader(open(path + "/results.csv")) if r["method"] == method]


def row(name, rows):
    n = len(rows)
    right = sum(r["success"] == "1" for r in rows)
    rc = sum(r["success"] == "1" and r["converged"] == "1" for r in rows)
    wc = sum(r["success"] == "0" and r["converged"] == "1" for r in rows)
    t = statistics.median(float(r["time_s"]) for r in rows)
    print(f"| {name} | {n} | {right} ({100.0 * right / n:.1f} %) | {rc} | {wc} | {t:.3f} |")


args = sys.argv[1:]
with_oracle = "--no-oracle" not in args
names = ["dgr (default)", "dgr + compatibility consensus"]
if "--names" in args:
    i = args.index("--names")
    names = args[i + 1].split(",")
    del args[i : i + 2]
off_dir, on_dir = [a for a in args if a != "--no-oracle"]
default, on = load(off_dir, "dgr"), load(on_dir, "dgr")
oracle = load(off_dir, "dgr_oracle") if with_oracle else []
print("| run | problems | right | right and converged | wrong and converged | median time (s) |")
print("|---|---|---|---|---|---|")
row(names[0], default)
row(names[1], on)
changed = sum(a["re_deg"] != b["re_deg"] for a, b in zip(default, on))
if not with_oracle:
    print()
    print(f"Poses that differ: {changed} of {len(default)}.")
    sys.exit(0)
row("dgr with oracle weights", oracle)
search = scoring = 0
ratios = []
for d, o in zip(default, oracle):
    if o["success"] == "1" and d["success"] == "0":
        gt, pose = int(d["gt_inliers"]), int(d["pose_inliers"])
        ratios.append(gt / max(1, int(d["correspondences"])))
        if gt > pose:
            search += 1
        else:
            scoring += 1
gap = sum(o["success"] == "1" for o in oracle) - sum(d["success"] == "1" for d in default)
closed = sum(r["success"] == "1" for r in on) - sum(d["success"] == "1" for d in default)
print()
print(f"Oracle right, default wrong: {search + scoring} problems (median ground-truth inlier ratio "
      f"{100.0 * statistics.median(ratios) if ratios else 0.0:.2f} %): {search} where the true pose has more "
      f"support than the estimate (search), {scoring} where it has no more (scoring).")
print(f"Gap {names[0]} -> oracle: {gap} problems; {names[1]} closes {closed}.")
