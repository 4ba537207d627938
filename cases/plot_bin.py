# SPDX-License-Identifier: BSD-3-Clause
"""Figures of a bin_discharge run: outlet composition against the discharged mass with the fill's
axis, mean and wall compositions (paper Figure 3), and the material/air, flow/no-flow and fines
fraction fields at 2, 30 and 60 s (paper Figure 2).
Usage: /usr/bin/python3 cases/plot_bin.py <out_dir>"""
import csv
import glob
import json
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
    names = [k[len("outlet_mass_fraction_"):] for k in rows[0] if k.startswith("outlet_mass_fraction_")]
    case, summary = {}, {}
    try:
        import yaml
        case = yaml.safe_load(open(os.path.join(out, "case.resolved.yaml"))) or {}
    except Exception:  # noqa: BLE001 - the reference lines are optional
        pass
    try:
        summary = json.load(open(os.path.join(out, "summary.json")))
    except (OSError, ValueError):
        pass
    m_end = max(float(r["discharged_mass_kg"]) for r in rows) or 1.0
    fig, ax = plt.subplots(figsize=(7, 4.2))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    case_names = [c.get("name") for c in case.get("classes", [])]
    fill = case.get("fill", {})
    mean = summary.get("fill_mean_mass_fraction_by_class", {})
    for i, n in enumerate(names):
        col = colours[i % len(colours)]
        pts = [(100 * float(r["discharged_mass_kg"]) / m_end, 100 * float(r["outlet_mass_fraction_" + n])) for r in rows
               if float(r["outlet_mass_rate_kg_s"]) > 0]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color=col, label=f"outlet {n}")
        if n in case_names:
            k = case_names.index(n)
            for key, style, what in (("axis", ":", "axis"), ("wall", "-.", "wall")):
                if isinstance(fill.get(key), list) and k < len(fill[key]):
                    ax.axhline(100 * fill[key][k], color=col, ls=style, lw=0.9, label=f"fill {what} {n}")
        if n in mean:
            ax.axhline(100 * mean[n], color=col, ls="--", lw=0.9, label=f"fill mean {n}")
    ax.set_xlabel("discharged mass [% of the total discharged]")
    ax.set_ylabel("outlet mass fraction [%]")
    ax.set_xlim(0, 100)
    ax.set_ylim(0, 100)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("Outlet composition during discharge (paper Figure 3)")
    fig.tight_layout()
    fig.savefig(os.path.join(figs, "outlet_composition.png"), dpi=120)
    plt.close(fig)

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
    # The fines fraction: the finest class's share of the material in each cell.
    classes = case.get("classes", [])
    finest = min(classes, key=lambda c: c["diameter_m"])["name"] if classes else (names[0] if names else "")
    fig, axes = plt.subplots(3, len(want), figsize=(4 * len(want), 10), squeeze=False)
    for j, tw in enumerate(want):
        if not snaps:
            break
        tt = min(snaps, key=lambda x: abs(x - tw))
        keys = ["cell_r", "cell_z", "phi", "flowing", "f_" + finest]
        cols = {k: [] for k in keys}
        for f in snaps[tt]:
            with h5py.File(f, "r") as h:
                for k in keys:
                    if "fields/" + k in h:
                        cols[k].append(h["fields/" + k][:])
        r, z, phi, flow = (np.concatenate(cols[k]) for k in ("cell_r", "cell_z", "phi", "flowing"))
        ff = np.concatenate(cols["f_" + finest]) if cols["f_" + finest] else np.zeros_like(phi)
        share = np.where(phi > 1e-6, ff / np.maximum(phi, 1e-30), np.nan)
        panels = ((phi / max(phi.max(), 1e-30), "material (red) / air (blue)", "coolwarm"),
                  (flow, "flowing (1) / stagnant (0)", "viridis"),
                  (share, f"{finest} fraction of the material", "magma"))
        for i, (val, title, cmap) in enumerate(panels):
            ax = axes[i][j]
            sc = ax.scatter(r, z, c=val, s=4, marker="s", cmap=cmap, vmin=0, vmax=1)
            ax.set_xlabel("r [m]")
            ax.set_ylabel("z [m]")
            ax.set_xlim(float(r.min()), float(r.max()))  # the whole bin, also where a field is empty (air)
            ax.set_ylim(float(z.min()), float(z.max()))
            ax.set_aspect("equal")
            ax.set_title(f"{title}\nt = {tt:.1f} s", fontsize=9)
            if j == len(want) - 1:
                fig.colorbar(sc, ax=ax, fraction=0.046, pad=0.04)
    fig.tight_layout()
    fig.savefig(os.path.join(figs, "snapshots.png"), dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main(sys.argv[1])
