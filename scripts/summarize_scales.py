#!/usr/bin/env python3
"""The scale table from scripts/benchmark_scales.sh's runs: one row per (dataset, method).

Usage: scripts/summarize_scales.py OUT_DIR DATASET...
Reads OUT_DIR/DATASET/results.csv (in-process methods) and OUT_DIR/DATASET_cli/results.csv
(pcl_dgr_register from the files) and prints a Markdown table.
"""
import csv
import os
import statistics
import sys

LABELS = {
    "bunny": "Stanford bunny scans (real, 0.15 m)",
    "pcl_tutorial": "PCL tutorial pair chef/rs1 (real)",
    "redkitchen": "3DMatch redkitchen pairs (real room)",
    "synthetic_objects": "synthetic objects 0.1-0.6 m (seed 777)",
    "synthetic_clutter": "synthetic objects in clutter (seed 777)",
    "synthetic_rooms": "synthetic rooms (seed 777)",
    "velodyne": "Velodyne HDL-32 pair (real street)",
}


def rows_of(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def median(values):
    return statistics.median(values) if values else float("nan")


def describe(dataset, method, rows):
    n = len(rows)
    right = sum(r["success"] == "1" for r in rows)
    wrong_conv = sum(r["success"] == "0" and r["converged"] == "1" for r in rows)
    right_not = sum(r["success"] == "1" and r["converged"] == "0" for r in rows)
    conv = sum(r["converged"] == "1" for r in rows)
    precision = 100.0 * (conv - wrong_conv) / conv if conv else float("nan")
    if method in ("dgr", "dgr_cli"):
        dgr = sum(r["path"] == "dgr" for r in rows)
        guided = sum(r["path"] == "safeguard" and r["unguided"] == "0" for r in rows)
        unguided = sum(r["path"] == "safeguard" and r["unguided"] == "1" for r in rows)
        other = n - dgr - guided - unguided
        path = "%d / %d / %d" % (dgr, guided, unguided) + (" (+%d none/guess)" % other if other else "")
    else:
        path = "-"
    if method == "dgr_cli":
        seconds = median([float(r["time_s"]) for r in rows])
    else:
        seconds = median([float(r["total_time_s"]) for r in rows])
    voxel = median([float(r["voxel_size"]) for r in rows])
    return "| %s | %s | %d | %.4g | %.1f %% | %.1f %% | %d | %d | %s | %.3f |" % (
        LABELS.get(dataset, dataset), method, n, voxel, 100.0 * right / n, precision, wrong_conv, right_not, path, seconds)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out = sys.argv[1]
    print("| data | method | problems | working voxel (m, median) | recall | precision among converged "
          "| wrong, converged | right, not converged | DGR / guided / unguided safeguard | median time (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for dataset in sys.argv[2:]:
        rows = rows_of(os.path.join(out, dataset, "results.csv"))
        methods = []
        for r in rows:
            if r["method"] not in methods:
                methods.append(r["method"])
        cli = os.path.join(out, dataset + "_cli", "results.csv")
        for m in methods:
            print(describe(dataset, m, [r for r in rows if r["method"] == m]))
        if os.path.exists(cli):
            print(describe(dataset, "dgr_cli", rows_of(cli)))
    print()
    print("Times: in-process methods include both clouds' FPFH (shared voxels and features, timed once per "
          "cloud); dgr_cli is the pcl_dgr_register process from the two files with no option, start-up "
          "included. Success: RE < 15 deg and TE < 6 working voxels (the Velodyne pair: 5 deg / 0.6 m).")


if __name__ == "__main__":
    main()
