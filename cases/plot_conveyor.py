#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Figures of a pneumatic_conveyor run (the paper's Figure 4): writes
<out_dir>/figures/psd_after_bends.png (size distribution at the inlet and after each bend) and
<out_dir>/figures/velocities.png (air and particle velocities along the line) and
<out_dir>/figures/pressure.png (air pressure along the line).
Usage: python3 cases/plot_conveyor.py <out_dir>"""
import csv
import json
import os
import sys

try:
    import matplotlib
except ImportError:
    # Debian's python3-matplotlib lives with the system interpreter; a virtualenv/pyenv python
    # on PATH may not see it.
    if os.path.exists("/usr/bin/python3") and os.path.realpath(sys.executable) != os.path.realpath("/usr/bin/python3"):
        os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
    raise
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    summary = json.load(open(os.path.join(out, "summary.json")))
    names = summary.get("class_names", [])
    n = len(names)
    fig_dir = os.path.join(out, "figures")
    os.makedirs(fig_dir, exist_ok=True)

    # (a) PSD after each degradation event (bend).
    rows = read_csv(os.path.join(out, "psd_after_elements.csv"))
    events = [r for r in rows if r["element_type"] in ("inlet", "bend")]
    labels = ["inlet" if r["element_type"] == "inlet" else f"after bend {r['bend_number']}" for r in events]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    width = 0.8 / max(1, len(events))
    for k, r in enumerate(events):
        vals = [100.0 * float(r[f"mass_fraction_{i}"]) for i in range(n)]
        ax.bar([i + (k - (len(events) - 1) / 2) * width for i in range(n)], vals, width, label=labels[k])
    ax.set_xticks(range(n))
    ax.set_xticklabels(names)
    ax.set_xlabel("size class")
    ax.set_ylabel("mass fraction (%)")
    ax.set_title(f"Size distribution after each bend (outlet dust {100 * summary['dust_fraction_outlet']:.1f} %)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(fig_dir, "psd_after_bends.png"), dpi=120)
    plt.close(fig)

    # (b) Air and particle velocities along the line.
    prof = read_csv(os.path.join(out, "line_profile.csv"))
    x = [float(r["x_m"]) for r in prof]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(x, [float(r["air_velocity_m_s"]) for r in prof], "k-", lw=2, label="air")
    for i in range(n):
        ax.plot(x, [float(r[f"particle_velocity_{i}_m_s"]) for r in prof], lw=1, label=names[i])
    ax.plot(x, [float(r["mean_particle_velocity_m_s"]) for r in prof], "k--", lw=1, label="particles (mass mean)")
    for e in summary.get("elements", []):
        if e["type"] == "bend":
            ax.axvline(e["x_end_m"], color="0.8", lw=0.8, zorder=0)
    ax.set_xlabel("distance along the pipeline (m)")
    ax.set_ylabel("velocity (m/s)")
    ax.set_title("Air and particle velocities (grey lines: bends)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(fig_dir, "velocities.png"), dpi=120)
    plt.close(fig)

    # (c) Air pressure along the line.
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(x, [float(r["pressure_pa"]) / 1000.0 for r in prof], "k-", lw=1.5)
    for e in summary.get("elements", []):
        if e["type"] == "bend":
            ax.axvline(e["x_end_m"], color="0.8", lw=0.8, zorder=0)
    ax.set_xlabel("distance along the pipeline (m)")
    ax.set_ylabel("air pressure (kPa)")
    ax.set_title(f"Air pressure (drop {summary.get('pressure_drop_pa', 0) / 1000:.3g} kPa; grey lines: bends)")
    fig.tight_layout()
    fig.savefig(os.path.join(fig_dir, "pressure.png"), dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
