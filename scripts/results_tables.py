#!/usr/bin/env python3
"""Prints the markdown tables of docs/results.md from the metrics JSON files that
scripts/real_data_results.sh writes. Standard library only.
    python3 scripts/results_tables.py build/results
"""
import json
import os
import sys


def load(d, name):
    p = os.path.join(d, name + ".json")
    return json.load(open(p)) if os.path.exists(p) else None


def fmt(v, nd=3):
    return "n/a" if v is None else f"{v:.{nd}f}"


def main_table(d):
    rows = [("FCNN", "fcnn-validation", "validation (ours)"),
            ("FCNN", "fcnn-published", "published (test set selects)"),
            ("Transformer", "transformer-validation", "validation (ours)")]
    print("| model | selection | test MSE (scaled) | MAE mean (deg) | MAE worst (deg) | SDK baseline MAE (deg) | best epoch | train rows | test rows | s/epoch |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for model, name, sel in rows:
        m = load(d, name)
        if m is None:
            continue
        print(f"| {model} | {sel} | {m['test_mse']:.4f} | {m['mae_deg']:.3f} | {m['mae_deg_worst']:.3f} | "
              f"{m['baseline']['mae_deg']:.3f} | {m['best_epoch']} | {m['train_rows']} | {m['rows']} | {m['s_per_epoch']:.3f} |")
    print()
    ms = [(n, load(d, n)) for _, n, _ in rows]
    ms = [(n, m) for n, m in ms if m is not None]
    if not ms:
        return
    print("Per-angle MAE (degrees), test rows:\n")
    print("| angle | " + " | ".join(n for n, _ in ms) + " | SDK baseline |")
    print("|---|" + "---|" * (len(ms) + 1))
    for i, e in enumerate(ms[0][1]["mae_deg_per_joint"]):
        vals = [f"{m['mae_deg_per_joint'][i]['mae_deg']:.3f}" for _, m in ms]
        base = ms[0][1]["baseline"]["mae_deg_per_joint"][i]["mae_deg"]
        print(f"| {e['joint']} | " + " | ".join(vals) + f" | {base:.3f} |")
    print()


def context_table(d):
    print("| model | split | context T | test MSE | MAE mean (deg) | MAE worst (deg) | geodesic mean (deg) "
          "| frame-to-frame change, geodesic: pred / recorded (deg) | Euler: pred / recorded (deg) | best epoch | s/epoch |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for model in ("fcnn", "transformer"):
        for split in ("random", "byfile"):
            for t in (1, 4, 8):
                m = load(d, f"ctx-{model}-{split}-T{t}")
                if m is None:
                    continue
                # by file: the saved model re-evaluated on every test row (eval-*.json) also
                # gives the geodesic figures for runs that predate them
                e = load(d, f"eval-ctx-{model}-{split}-T{t}") if split == "byfile" else None
                g = e if e is not None else m
                geod = f"{g['geod_deg']:.3f}" if split == "byfile" and g.get("geod_deg") is not None else "–"
                if split == "random":
                    sm = esm = "n/a (random rows)"
                else:
                    sm = f"{g['geod_smoothness_pred_deg']:.3f} / {g['geod_smoothness_true_deg']:.3f}"
                    esm = f"{m['smoothness_pred_deg']:.3f} / {m['smoothness_true_deg']:.3f}"
                print(f"| {model} | {'by file' if split == 'byfile' else 'random'} | {t} | {m['test_mse']:.4f} | "
                      f"{m['mae_deg']:.3f} | {m['mae_deg_worst']:.3f} | {geod} | {sm} | {esm} | {m['best_epoch']} | "
                      f"{m['s_per_epoch']:.3f} |")
    print()


def context_per_joint(d, split):
    runs = [(f"{m} T={t}", load(d, f"ctx-{m}-{split}-T{t}")) for m in ("fcnn", "transformer") for t in (1, 4, 8)]
    runs = [(n, r) for n, r in runs if r is not None]
    if not runs:
        return
    print("| angle | " + " | ".join(n for n, _ in runs) + " |")
    print("|---|" + "---|" * len(runs))
    for i, e in enumerate(runs[0][1]["mae_deg_per_joint"]):
        print(f"| {e['joint']} | " + " | ".join(f"{r['mae_deg_per_joint'][i]['mae_deg']:.2f}" for _, r in runs) + " |")
    print()


def anchor_table(d):
    """Ours against the PyTorch reference at the reference's set-up (published protocol, 30
    epochs, every seed 0-9 present): the anchor group of scripts/real_data_results.sh."""
    print("| model | seed | test MSE (scaled) ours / torch | MAE mean (deg) ours / torch "
          "| MAE worst (deg) ours / torch | s/epoch ours / torch |")
    print("|---|---|---|---|---|---|")
    for model in ("fcnn", "transformer"):
        rows = []
        for seed in range(10):
            o, t = load(d, f"anchor-{model}-s{seed}"), load(d, f"torch-{model}-s{seed}")
            if o is None or t is None:
                continue
            tb = t["best"]
            r = (o["test_mse"], tb["test_mse"], o["mae_deg"], tb["mae_mean_deg"], o["mae_deg_worst"],
                 tb["mae_max_deg"], o["s_per_epoch"], t["mean_train_s_per_epoch_2_to_N"])
            rows.append(r)
            print(f"| {model} | {seed} | {r[0]:.4f} / {r[1]:.4f} | {r[2]:.3f} / {r[3]:.3f} | "
                  f"{r[4]:.3f} / {r[5]:.3f} | {r[6]:.3f} / {r[7]:.3f} |")
        if rows:
            m = [sum(c) / len(rows) for c in zip(*rows)]
            sd = [(sum((x - mu) ** 2 for x in c) / max(1, len(rows) - 1)) ** 0.5 for c, mu in zip(zip(*rows), m)]
            print(f"| {model} | mean ± sd of {len(rows)} | {m[0]:.4f} ± {sd[0]:.4f} / {m[1]:.4f} ± {sd[1]:.4f} | "
                  f"{m[2]:.3f} ± {sd[2]:.3f} / {m[3]:.3f} ± {sd[3]:.3f} | "
                  f"{m[4]:.3f} / {m[5]:.3f} | {m[6]:.3f} / {m[7]:.3f} |")
    print()


if __name__ == "__main__":
    d = sys.argv[1] if len(sys.argv) > 1 else "build/results"
    print("### Published settings, random split\n")
    main_table(d)
    print("### Temporal context\n")
    context_table(d)
    print("#### Per-angle MAE (deg), by file\n")
    context_per_joint(d, "byfile")
    print("#### Per-angle MAE (deg), random split\n")
    context_per_joint(d, "random")
    print("### Against the PyTorch reference (30 epochs)\n")
    anchor_table(d)
