#!/usr/bin/env python3
"""Comparison of the branches of a parameter sweep (workflow/Snakefile, target `sweep`).

Reads the last checkpoint of each branch (docs/checkpoint.md) and writes one row per value:

    /usr/bin/python3 workflow/scripts/compare_sweep.py --key contact.friction --values 0.3 0.5 \\
        --windows 2 --checkpoints a/step-002.h5 b/step-002.h5 --table comparison.tsv \\
        --figure comparison.png

Table columns (tab-separated, SI units in the names): the key, steps (wear windows), the blade
volume lost over the branch (sum of /wear/history/volume_lost_m3 over the branch's windows, m3),
the largest cumulative wear depth (m), the mean blade power over its windows (W), and alpha (m/W).
The figure shows the volume lost and the largest depth against the value. On any error it prints
one line on stderr and exits 1.
"""

import argparse
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import h5py  # noqa: E402


def branch_row(path, windows):
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") not in (b"wearstep-checkpoint", "wearstep-checkpoint"):
            raise ValueError(f"{path}: not a wearstep checkpoint")
        h = f["/wear/history"]
        step = np.asarray(h["step"][()])
        lost = np.asarray(h["volume_lost_m3"][()])
        power = np.asarray(h["blade_power_W"][()])
        depth = np.asarray(h["max_depth_m"][()])
        # The coefficient of the law in use: the per-area one (format 7) where it is set.
        alpha_area = float(f["/wear/alpha_m3_per_W"][()]) if "/wear/alpha_m3_per_W" in f else 0.0
        alpha, unit = (alpha_area, "m^3/W") if alpha_area > 0 else (float(f["/wear/alpha_m_per_W"][()]), "m/W")
        step_index = int(f["/run/step_index"][()])
    # The branch's own windows: those after the lifespan step it started from. A forked branch
    # carries the lifespan's history before it; an init branch has only its own.
    first = step_index - windows + 1
    mine = step >= first
    return {
        "steps": int(mine.sum()),
        "volume_lost_m3": float(lost[mine].sum()),
        "max_depth_m": float(depth[-1]) if depth.size else 0.0,
        "mean_blade_power_W": float(power[mine].mean()) if mine.any() else float("nan"),
        "alpha": alpha,
        "alpha_unit": unit,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=__doc__.split("\n\n", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--key", required=True, help="the case key the sweep changes")
    p.add_argument("--values", nargs="+", required=True, help="its values, one per checkpoint")
    p.add_argument("--checkpoints", nargs="+", required=True, help="the last checkpoint of each branch")
    p.add_argument("--windows", type=int, required=True, help="wear windows each branch ran")
    p.add_argument("--table", required=True, help="TSV file to write")
    p.add_argument("--figure", required=True, help="PNG file to write")
    a = p.parse_args()
    if len(a.values) != len(a.checkpoints):
        raise ValueError(f"{len(a.values)} values but {len(a.checkpoints)} checkpoints")
    rows = [branch_row(c, a.windows) for c in a.checkpoints]
    cols = ["steps", "volume_lost_m3", "max_depth_m", "mean_blade_power_W", "alpha", "alpha_unit"]
    with open(a.table, "w") as out:
        out.write("\t".join([a.key] + cols) + "\n")
        for v, r in zip(a.values, rows):
            out.write("\t".join([v] + [repr(r[c]) for c in cols]) + "\n")
    try:
        x = [float(v) for v in a.values]
        labels = None
    except ValueError:
        x = list(range(len(a.values)))
        labels = a.values
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    axes[0].plot(x, [r["volume_lost_m3"] * 1e9 for r in rows], "o-", color="C0")
    axes[0].set_ylabel("blade volume lost over the branch [mm$^3$]")
    axes[1].plot(x, [r["max_depth_m"] * 1e3 for r in rows], "o-", color="C3")
    axes[1].set_ylabel("largest cumulative wear depth [mm]")
    for ax in axes:
        ax.set_xlabel(a.key)
        if labels:
            ax.set_xticks(x)
            ax.set_xticklabels(labels)
        ax.set_ylim(bottom=0.0)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"sweep of {a.key}: {rows[0]['steps']} wear windows per branch, alpha {rows[0]['alpha']:.4g} {rows[0]['alpha_unit']}")
    fig.savefig(a.figure, dpi=120)


if __name__ == "__main__":
    try:
        main()
    except (OSError, KeyError, ValueError) as e:
        print(f"compare_sweep.py: {e}", file=sys.stderr)
        sys.exit(1)
