"""Figures of a bin_discharge run: outlet composition vs time (paper Figure 3) and the
material/air + flow/no-flow snapshots at 2, 30 and 60 s (paper Figure 2).
Usage: /usr/bin/python3 cases/plot_bin.py <out_dir>"""
import csv
import glob
import os
import sys

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main(out):
    figs = os.path.join(out, "figures")
    os.makedirs(figs, exist_ok=True)
    rows = list(csv.DictReader(open(os.path.join(out, "monitors.csv"))))
    t = [float(r["time_s"]) for r in rows]
    names = [k[len("outlet_mass_fraction_"):] for k in rows[0] if k.startswith("outlet_mass_fraction_")]
    fig, ax = plt.subplots(figsize=(6, 4))
    for n in names:
        pts = [(float(r["time_s"]), 100 * float(r["outlet_mass_fraction_" + n])) for r in rows
               if float(r["outlet_mass_rate_kg_s"]) > 0]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], label=n)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("outlet mass fraction [%]")
    ax.set_ylim(0, 100)
    ax.legend()
    ax.set_title("Outlet composition during discharge")
    fig.tight_layout()
    fig.savefig(os.path.join(figs, "outlet_composition.png"), dpi=120)

    # One file per output (fields_NNNNNN.h5), or per-rank pieces (fields_NNNNNN.r<k>of<R>.h5)
    # whose cells together are the mesh's: the scatter plots need no cell order, so pieces are
    # concatenated.
    outputs = {}
    for f in sorted(glob.glob(os.path.join(out, "fields_*.h5"))):
        outputs.setdefault(os.path.basename(f)[len("fields_"):][:6], []).append(f)
    snaps = {}
    for files in outputs.values():
        with h5py.File(files[0], "r") as h:
            snaps[float(h["time"][0])] = files
    want = [2.0, 30.0, 60.0]
    fig, axes = plt.subplots(2, len(want), figsize=(4 * len(want), 7), squeeze=False)
    for j, tw in enumerate(want):
        if not snaps:
            break
        tt = min(snaps, key=lambda x: abs(x - tw))
        cols = {"cell_r": [], "cell_z": [], "phi": [], "flowing": []}
        for f in snaps[tt]:
            with h5py.File(f, "r") as h:
                for k in cols:
                    cols[k].append(h["fields/" + k][:])
        r, z, phi, flow = (np.concatenate(cols[k]) for k in ("cell_r", "cell_z", "phi", "flowing"))
        for i, (val, title, cmap) in enumerate(((phi / max(phi.max(), 1e-30), "material (red) / air (blue)", "coolwarm"),
                                                 (flow, "flowing (1) / stagnant (0)", "viridis"))):
            ax = axes[i][j]
            sc = ax.scatter(r, z, c=val, s=4, marker="s", cmap=cmap, vmin=0, vmax=1)
            ax.set_xlabel("r [m]")
            ax.set_ylabel("z [m]")
            ax.set_aspect("equal")
            ax.set_title(f"{title}\nt = {tt:.1f} s", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(figs, "snapshots.png"), dpi=110)


if __name__ == "__main__":
    main(sys.argv[1])
