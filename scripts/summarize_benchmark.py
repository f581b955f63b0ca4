#!/usr/bin/python3
"""Tables that pcl_dgr_benchmark's results.md does not print, computed from its results.csv.

  scripts/summarize_benchmark.py benchmarks/results/3dmatch_redkitchen/results.csv

Prints Markdown:
  - recall, DGR / safeguard path split and precision among converged, unmoved sources (rotation
    column -1) against moved ones (rotation >= 0), per method;
  - recall by overlap bin and motion (when the CSV has overlaps);
  - the safeguard's median time where it ran (stage_safeguard > 0), per DGR variant and overlap bin.
"""
import argparse
import csv
import statistics
import sys
from collections import OrderedDict, defaultdict

BINS = [(0.1, 0.3), (0.3, 0.5), (0.5, 0.7), (0.7, 0.9)]


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("summarize_benchmark.py: %s has no rows" % path)
    for r in rows:
        r["moved"] = int(r["rotation"]) >= 0
        r["overlap"] = float(r["overlap"])
        r["success"] = r["success"] == "1"
        r["converged"] = r["converged"] == "1"
        r["stage_safeguard"] = float(r.get("stage_safeguard") or 0.0)
    return rows


def pct(num, den):
    return "%.1f %%" % (100.0 * num / den) if den else "-"


def by_method(rows):
    out = OrderedDict()
    for r in rows:
        out.setdefault(r["method"], []).append(r)
    return out


def motion_table(rows):
    print("| method | recall unmoved | recall moved | difference (points) | path unmoved (DGR / safeguard) "
          "| path moved | precision among converged, unmoved | moved |")
    print("|---|---|---|---|---|---|---|---|")
    for method, rs in by_method(rows).items():
        cells = []
        recalls = []
        paths = []
        precisions = []
        for moved in (False, True):
            sel = [r for r in rs if r["moved"] == moved]
            ok = sum(r["success"] for r in sel)
            recalls.append((ok, len(sel)))
            if any(r["path"] in ("dgr", "safeguard") for r in sel):
                paths.append("%d / %d" % (sum(r["path"] == "dgr" for r in sel),
                                          sum(r["path"] == "safeguard" for r in sel)))
            else:
                paths.append("-")
            conv = [r for r in sel if r["converged"]]
            precisions.append(pct(sum(r["success"] for r in conv), len(conv)))
        if recalls[0][1] == 0 or recalls[1][1] == 0:
            diff = "-"
        else:
            diff = "%+.1f" % (100.0 * (recalls[1][0] / recalls[1][1] - recalls[0][0] / recalls[0][1]))
        cells = [method, pct(*recalls[0]) + " (%d)" % recalls[0][1], pct(*recalls[1]) + " (%d)" % recalls[1][1],
                 diff, paths[0], paths[1], precisions[0], precisions[1]]
        print("| " + " | ".join(cells) + " |")


def overlap_table(rows):
    if all(r["overlap"] < 0 for r in rows):
        return
    print()
    print("| method | motion | " + " | ".join("%d-%d %%" % (lo * 100, hi * 100) for lo, hi in BINS) + " | all |")
    print("|---|---|" + "---|" * (len(BINS) + 1))
    for method, rs in by_method(rows).items():
        for moved in (False, True):
            sel = [r for r in rs if r["moved"] == moved]
            if not sel:
                continue
            cells = []
            for lo, hi in BINS:
                b = [r for r in sel if lo <= r["overlap"] < hi]
                cells.append("%.0f %%" % (100.0 * sum(r["success"] for r in b) / len(b)) if b else "-")
            cells.append(pct(sum(r["success"] for r in sel), len(sel)))
            print("| %s | %s | %s |" % (method, "moved" if moved else "unmoved", " | ".join(cells)))


def safeguard_table(rows):
    ran = defaultdict(list)
    for r in rows:
        if r["stage_safeguard"] > 0:
            ran[r["method"]].append(r)
    if not ran:
        return
    print()
    print("Safeguard time where it ran (median s, number of problems):")
    print()
    header = ["method", "all"]
    if any(r["overlap"] >= 0 for r in rows):
        header += ["%d-%d %%" % (lo * 100, hi * 100) for lo, hi in BINS]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for method, rs in ran.items():
        cells = [method, "%.4f (%d)" % (statistics.median(r["stage_safeguard"] for r in rs), len(rs))]
        if len(header) > 2:
            for lo, hi in BINS:
                b = [r["stage_safeguard"] for r in rs if lo <= r["overlap"] < hi]
                cells.append("%.4f (%d)" % (statistics.median(b), len(b)) if b else "-")
        print("| " + " | ".join(cells) + " |")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", help="results.csv written by pcl_dgr_benchmark")
    args = ap.parse_args()
    rows = load(args.csv)
    motion_table(rows)
    overlap_table(rows)
    safeguard_table(rows)


if __name__ == "__main__":
    main()
