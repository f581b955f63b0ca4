#!/usr/bin/python3
"""Plots for pcl_dgr_benchmark's results.csv (Debian's python3-matplotlib).

Writes into --out:
  recall_vs_rotation.png     recall as a function of the rotation threshold (TE threshold fixed)
  recall_vs_translation.png  recall as a function of the translation threshold (RE threshold fixed)
  time_per_stage.png         median time per stage and method, plus the shared features
  recall_vs_overlap.png      when the CSV has overlaps (synthetic pairs)
  time_vs_points.png         when the CSV has several voxel sizes (cost as a function of N)
  confidence_pr.png          precision of the converged poses against recall as the confidence
                             threshold varies (methods that report a confidence)
  confidence_reliability.png reliability diagram: share of right poses per confidence bin
"""
import argparse
import csv
import os
import statistics
import sys
from collections import OrderedDict, defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("plot_benchmark.py: %s has no rows" % path)
    for r in rows:
        for k in ("re_deg", "te_m", "time_s", "feature_time_s", "overlap", "voxel_size"):
            r[k] = float(r[k])
        r["confidence"] = float(r.get("confidence", -1) or -1)
        r["source_points"] = int(r["source_points"])
        for k in list(r):
            if k.startswith("stage_"):
                r[k] = float(r[k]) if r[k] else 0.0
    return rows


def by_method(rows):
    groups = OrderedDict()
    for r in rows:
        groups.setdefault(r["method"], []).append(r)
    return groups


def recall_curves(rows, out, re_thr, te_thr):
    groups = by_method(rows)
    for kind in ("rotation", "translation"):
        fig, ax = plt.subplots(figsize=(6, 4.2))
        xs = [re_thr * i / 60 for i in range(61)] if kind == "rotation" else [te_thr * i / 60 for i in range(61)]
        for name, rs in groups.items():
            if kind == "rotation":
                ys = [sum(r["re_deg"] < x and r["te_m"] < te_thr for r in rs) / len(rs) for x in xs]
            else:
                ys = [sum(r["te_m"] < x and r["re_deg"] < re_thr for r in rs) / len(rs) for x in xs]
            ax.plot(xs, ys, label=name)
        ax.set_xlabel("rotation error threshold (deg)" if kind == "rotation" else "translation error threshold (m)")
        ax.set_ylabel("recall")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        ax.set_title("Recall vs %s threshold (%s < %s)" % (kind, "TE" if kind == "rotation" else "RE",
                                                           "%g m" % te_thr if kind == "rotation" else "%g deg" % re_thr))
        fig.tight_layout()
        fig.savefig(os.path.join(out, "recall_vs_%s.png" % kind), dpi=120)
        plt.close(fig)


def time_per_stage(rows, out):
    groups = by_method(rows)
    stages = [k for k in rows[0] if k.startswith("stage_")]
    fig, ax = plt.subplots(figsize=(max(6, 0.9 * len(groups) + 2), 4.5))
    names = list(groups)
    bottoms = [0.0] * len(names)
    feat = [statistics.median(r["feature_time_s"] for r in groups[n]) for n in names]
    ax.bar(names, feat, label="features (shared)", color="#bbbbbb")
    bottoms = feat[:]
    for st in stages:
        vals = [statistics.median(r[st] for r in groups[n]) for n in names]
        if max(vals) <= 0:
            continue
        ax.bar(names, vals, bottom=bottoms, label=st[len("stage_"):])
        bottoms = [b + v for b, v in zip(bottoms, vals)]
    ax.set_ylabel("median time per pair (s)")
    ax.set_title("Time per stage")
    ax.tick_params(axis="x", rotation=35, labelsize=8)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "time_per_stage.png"), dpi=120)
    plt.close(fig)


def recall_vs_overlap(rows, out):
    rs = [r for r in rows if r["overlap"] >= 0]
    if not rs:
        return
    fig, ax = plt.subplots(figsize=(6, 4.2))
    bins = [(i / 10, (i + 1) / 10) for i in range(10)]
    for name, group in by_method(rs).items():
        xs, ys = [], []
        for lo, hi in bins:
            inside = [r for r in group if lo <= r["overlap"] < hi]
            if inside:
                xs.append((lo + hi) / 2)
                ys.append(sum(int(r["success"]) for r in inside) / len(inside))
        ax.plot(xs, ys, marker="o", label=name)
    ax.set_xlabel("overlap")
    ax.set_ylabel("recall")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Recall vs overlap (10 % bins)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "recall_vs_overlap.png"), dpi=120)
    plt.close(fig)


def time_vs_points(rows, out):
    if len({r["voxel_size"] for r in rows}) < 2:
        return
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for name, group in by_method(rows).items():
        per = defaultdict(list)
        for r in group:
            per[r["voxel_size"]].append(r)
        pts = sorted((statistics.median(x["source_points"] for x in v), statistics.median(x["time_s"] for x in v))
                     for v in per.values())
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("points per cloud after voxelisation (N)")
    ax.set_ylabel("median time per pair, features excluded (s)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    ax.set_title("Cost as a function of N")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "time_vs_points.png"), dpi=120)
    plt.close(fig)


def confidence_plots(rows, out):
    groups = [(n, rs) for n, rs in by_method(rows).items() if all(r["confidence"] >= 0 for r in rs)]
    groups = [(n, rs) for n, rs in groups if rs]
    if not groups:
        return
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for name, rs in groups:
        ranked = sorted(rs, key=lambda r: -r["confidence"])
        right, xs, ys = 0, [], []
        for k, r in enumerate(ranked, 1):
            right += int(r["success"])
            xs.append(right / len(rs))
            ys.append(right / k)
        ax.plot(xs, ys, label=name)
        # the operating point: what the method reported as converged
        conv = [r for r in rs if int(r["converged"])]
        if conv:
            ax.plot([sum(int(r["success"]) for r in conv) / len(rs)],
                    [sum(int(r["success"]) for r in conv) / len(conv)], "o", color=ax.lines[-1].get_color())
    ax.axhline(0.95, color="grey", ls="--", lw=0.8)
    ax.set_xlabel("recall (right poses above the threshold / all problems)")
    ax.set_ylabel("precision (right / above the threshold)")
    ax.set_ylim(0, 1.02)
    ax.set_xlim(0, 1.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Confidence as a detector of right poses (dot: converged)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "confidence_pr.png"), dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4.2))
    edges = [i / 10 for i in range(11)]
    for name, rs in groups:
        xs, ys, ns = [], [], []
        for lo, hi in zip(edges[:-1], edges[1:]):
            inside = [r for r in rs if lo <= r["confidence"] < hi or (hi == 1.0 and r["confidence"] == 1.0)]
            if inside:
                xs.append(sum(r["confidence"] for r in inside) / len(inside))
                ys.append(sum(int(r["success"]) for r in inside) / len(inside))
                ns.append(len(inside))
        ax.plot(xs, ys, marker="o", label=name)
        for x, y, n in zip(xs, ys, ns):
            ax.annotate(str(n), (x, y), fontsize=6, xytext=(2, 2), textcoords="offset points")
    ax.plot([0, 1], [0, 1], color="grey", ls="--", lw=0.8)
    ax.set_xlabel("mean confidence in the bin")
    ax.set_ylabel("share of right poses")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Reliability of the confidence (numbers: problems per bin)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "confidence_reliability.png"), dpi=120)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("csv")
    p.add_argument("--out", default=".")
    p.add_argument("--re-threshold", type=float, default=15.0)
    p.add_argument("--te-threshold", type=float, default=0.3)
    a = p.parse_args()
    rows = load(a.csv)
    os.makedirs(a.out, exist_ok=True)
    recall_curves(rows, a.out, a.re_threshold, a.te_threshold)
    time_per_stage(rows, a.out)
    recall_vs_overlap(rows, a.out)
    time_vs_points(rows, a.out)
    confidence_plots(rows, a.out)


if __name__ == "__main__":
    main()
