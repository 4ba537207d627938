#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Figure 5 of the paper for a bag_storage run: profiles along the strip of (a) temperature,
(b) solids moisture content and (c) caking strength at the output times.

Usage: python3 cases/plot_bag.py OUT_DIR   (reads OUT_DIR/profiles.csv,
writes OUT_DIR/figures/bag_profiles.png)
"""
import csv
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(out_dir):
    path = os.path.join(out_dir, "profiles.csv")
    if not os.path.exists(path):
        print(f"plot_bag.py: {path} not found (outputs.profiles_csv off?)", file=sys.stderr)
        return 1
    by_time = defaultdict(list)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            by_time[float(r["time_s"])].append(r)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    cmap = plt.get_cmap("viridis")
    times = sorted(by_time)
    for k, t in enumerate(times):
        rows = sorted(by_time[t], key=lambda r: float(r["distance_m"]))
        # On 2D/3D meshes several cells share a distance; plot the cells as points then.
        x = [float(r["distance_m"]) for r in rows]
        temp = [float(r["temperature_c"]) for r in rows]
        bulk = [r for r in rows if r["region"] == "bulk"]
        xb = [float(r["distance_m"]) for r in bulk]
        moist = [float(r["moisture_percent"]) for r in bulk]
        sigma = [float(r["caking_strength_pa"]) for r in bulk]
        style = dict(color=cmap(k / max(1, len(times) - 1)), label=f"{t / 3600:g} h", lw=1.4)
        axes[0].plot(x, temp, **style)
        axes[1].plot(xb, moist, **style)
        axes[2].plot(xb, sigma, **style)
    wall = [float(r["distance_m"]) for r in by_time[times[0]] if r["region"] == "wall"]
    for ax in axes:
        if wall:
            ax.axvspan(0, max(wall) * 2 - min(wall) if len(wall) > 1 else max(wall), color="0.85", lw=0)
        ax.set_xlabel("distance from bag-air interface (m)")
        ax.set_xlim(0, None)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("temperature (°C)")
    axes[1].set_ylabel("solids moisture content (% kg/kg)")
    axes[2].set_ylabel("caking strength (Pa)")
    axes[0].set_title("(a) temperature")
    axes[1].set_title("(b) solids moisture")
    axes[2].set_title("(c) caking strength")
    axes[2].legend(title="time", fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.join(out_dir, "figures"), exist_ok=True)
    dst = os.path.join(out_dir, "figures", "bag_profiles.png")
    tmp = dst + ".tmp.png"
    fig.savefig(tmp, dpi=130)
    os.replace(tmp, dst)
    print(dst)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
