#!/usr/bin/env python3
"""Markdown tables of the rotation-target experiment (scripts/rotation_experiment.sh).

Reads OUT/runs/<model>-<variant>-<split>-s<seed>.json (handretarget-train --metrics) and
OUT/ref/<model>-<target>-files-s<seed>.json (rot6d_reference.py --json) and prints, per split and
model, the mean +- sample std over seeds of the Euler MAE, geodesic mean, p95 and worst joint, the
paired per-seed difference to euler-sincos (same seed, same split), and the geodesic smoothness.
Standard library only.
"""
import glob
import json
import os
import re
import statistics
import sys
from collections import Counter, defaultdict

VARIANTS = ["euler-sincos", "rot6d", "quat", "rot6d-geodesic"]


def ms(values, digits=2):
    if not values:
        return "–"
    if len(values) == 1:
        return f"{values[0]:.{digits}f}"
    return f"{statistics.mean(values):.{digits}f} ± {statistics.stdev(values):.{digits}f}"


def load(pattern, parse):
    out = defaultdict(dict)  # (model, variant, split) -> seed -> figures
    for path in glob.glob(pattern):
        m = re.match(r"(fcnn|transformer)-(.+)-(files|random)-s(\d+)\.json$", os.path.basename(path))
        if not m:
            continue
        with open(path) as f:
            out[(m.group(1), m.group(2), m.group(3))][int(m.group(4))] = parse(json.load(f))
    return out


def ours(j):
    # smoothness is null where the test rows are not consecutive frames (random split)
    num = lambda k: float("nan") if j.get(k) is None else j[k]
    return {"mae": j["mae_deg"], "geod": j["geod_deg"], "p95": j["geod_deg_p95"],
            "worst": j["geod_deg_worst"], "worst_name": j["geod_deg_worst_joint"],
            "sm_pred": num("geod_smoothness_pred_deg"), "sm_true": num("geod_smoothness_true_deg"),
            "esm_pred": num("smoothness_pred_deg"), "esm_true": num("smoothness_true_deg"),
            "epoch": j["best_epoch"], "s_per_epoch": j["s_per_epoch"], "epochs": j["epochs"]}


def reference(j):
    (t,) = j["test"].values()  # one pooled test file
    return {"mae": t["euler_mae_mean"], "geod": t["geod_mean"], "p95": t["geod_p95"],
            "worst": t["geod_worst_joint"], "worst_name": t["geod_worst_joint_name"],
            "epoch": j["best_epoch"], "s_per_epoch": j["train_s"] / j["epochs"], "epochs": j["epochs"]}


def paired(runs, base, key):
    seeds = sorted(set(runs) & set(base))
    if not seeds:
        return "–"
    d = [runs[s][key] - base[s][key] for s in seeds]
    sign = "all lower" if all(x < 0 for x in d) else ("all higher" if all(x > 0 for x in d) else "mixed")
    return " / ".join(f"{x:+.2f}" for x in d) + f" ({sign})"


def table(rows, title, smooth):
    head = ("| model | target | seeds | Euler MAE (°) | geodesic mean (°) | geodesic p95 (°) | worst joint (°) "
            "| Δ geodesic vs euler-sincos, per seed | Δ Euler MAE, per seed |")
    sep = "|---|---|---|---|---|---|---|---|---|"
    if smooth:
        head += " frame-to-frame change, geodesic: predicted (recorded) (°) | Euler: predicted (recorded) (°) |"
        sep += "---|---|"
    head += " best epoch | s/epoch |"
    sep += "---|---|"
    print(f"\n### {title}\n")
    print(head)
    print(sep)
    for label, model, variant, runs, base in rows:
        v = list(runs.values())
        names = Counter(r["worst_name"] for r in v).most_common(1)[0][0]
        line = (f"| {label} | {variant} | {len(v)} | {ms([r['mae'] for r in v])} | {ms([r['geod'] for r in v])} "
                f"| {ms([r['p95'] for r in v], 1)} | {ms([r['worst'] for r in v])} ({names}) "
                f"| {paired(runs, base, 'geod') if variant != 'euler-sincos' else '–'} "
                f"| {paired(runs, base, 'mae') if variant != 'euler-sincos' else '–'} |")
        if smooth:
            line += (f" {ms([r['sm_pred'] for r in v])} ({ms([r['sm_true'] for r in v])}) |"
                     f" {ms([r['esm_pred'] for r in v])} ({ms([r['esm_true'] for r in v])}) |"
                     if "sm_pred" in v[0] else " – | – |")
        line += f" {ms([float(r['epoch']) for r in v], 0)} of {v[0]['epochs']} | {ms([r['s_per_epoch'] for r in v])} |"
        print(line)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "/tmp/rotation-experiment"
    runs = load(os.path.join(out, "runs", "*.json"), ours)
    ref = load(os.path.join(out, "ref", "*.json"), reference)
    for split, title in [("files", "By-file split: train hand_dataset_3_fingers.csv, test every row of "
                                   "hand_dataset_4.csv + hand_dataset_5.csv"),
                         ("random", "Random split of hand_dataset_3_fingers.csv (80/20, 10% of training for validation)")]:
        rows = []
        for model in ["fcnn", "transformer"]:
            base = runs.get((model, "euler-sincos", split), {})
            for variant in VARIANTS:
                if (model, variant, split) in runs:
                    rows.append((model, model, variant, runs[(model, variant, split)], base))
            rbase = ref.get((model, "euler-sincos", split), {})
            for variant in VARIANTS:
                if (model, variant, split) in ref:
                    rows.append((f"{model} (PyTorch ref.)", model, variant, ref[(model, variant, split)], rbase))
        if rows:
            table(rows, title, smooth=split == "files")


if __name__ == "__main__":
    main()
