#!/usr/bin/env python3
"""Figures and report.html for a process-chain run: runs each stage's figure script, then writes
one HTML page with the paper's Figures 2-5 equivalents and a table of the key numbers.

Usage: make_report.py OUT_DIR   (OUT_DIR holds summary.json and the bin/, conveyor/, bag/ folders)
"""
import html
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
STAGES = [
    ("bin", "plot_bin.py", "Bin discharge with size segregation (paper Figures 2 and 3)"),
    ("conveyor", "plot_conveyor.py", "Pneumatic conveying with degradation (paper Figure 4)"),
    ("bag", "plot_bag.py", "Moisture-migration caking in the bag (paper Figure 5)"),
]


def fmt(v, unit=""):
    if isinstance(v, float):
        s = f"{v:.4g}"
    elif isinstance(v, list):
        s = "[" + ", ".join(f"{x:.3g}" if isinstance(x, float) else str(x) for x in v) + "]"
    else:
        s = str(v)
    return s + (f" {unit}" if unit else "")


KEYS = {
    "bin": [("discharge_time_s", "s"), ("stagnant_volume_m3", "m³"), ("stagnant_angle_deg", "°"),
            ("channel_breakthrough_time_s", "s"), ("late_stage_outlet_mass_fraction_by_class", ""),
            ("outlet_mass_fraction_by_class", ""), ("mass_balance_rel_error", "")],
    "conveyor": [("dust_fraction_outlet", ""), ("outlet_mass_fraction_by_class", ""), ("pressure_drop_pa", "Pa"),
                 ("saltation_margin", ""), ("max_particle_to_air_velocity_ratio", ""), ("mass_balance_rel_error", "")],
    "bag": [("max_caking_strength_pa", "Pa"), ("max_caking_strength_position_m", "m"),
            ("water_balance_rel_error", ""), ("energy_balance_rel_error", "")],
}


def main(out):
    with open(os.path.join(out, "summary.json")) as f:
        top = json.load(f)
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>granflow process chain report</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;text-align:left}"
             "img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}h2{margin-top:2em}</style></head><body>",
             "<h1>granflow: bin → pneumatic conveyor → bag</h1>",
             f"<p>Case <code>{html.escape(str(top.get('case', '')))}</code>, backend {html.escape(str(top.get('backend', '')))}, "
             f"wall time {fmt(top.get('wall_time_s', 0.0), 's')}, worst stage mass balance error "
             f"{fmt(top.get('mass_balance_rel_error', 0.0))}.</p>"]
    h = top.get("handoff", {})
    if h:
        parts.append("<h2>Hand-offs between stages</h2><table>")
        for k, v in h.items():
            parts.append(f"<tr><th>{html.escape(k)}</th><td>{html.escape(fmt(v))}</td></tr>")
        parts.append("</table>")
    ok = True
    for key, script, title in STAGES:
        sub = os.path.join(out, key)
        if not os.path.isdir(sub):
            continue
        rc = subprocess.call([sys.executable, os.path.join(HERE, script), sub])
        if rc != 0:
            print(f"make_report: {script} failed with exit {rc}", file=sys.stderr)
            ok = False
        s = top.get("stages", {}).get(key, {})
        parts.append(f"<h2>{html.escape(title)}</h2><table><tr><th>quantity</th><th>value</th></tr>")
        for k, unit in KEYS[key]:
            if k in s:
                parts.append(f"<tr><td>{html.escape(k)}</td><td>{html.escape(fmt(s[k], unit))}</td></tr>")
        parts.append("</table>")
        figdir = os.path.join(sub, "figures")
        if os.path.isdir(figdir):
            for name in sorted(os.listdir(figdir)):
                if name.endswith(".png"):
                    rel = os.path.join(key, "figures", name)
                    parts.append(f"<figure><img src='{html.escape(rel)}' alt='{html.escape(name)}'>"
                                 f"<figcaption>{html.escape(name)}</figcaption></figure>")
    parts.append("</body></html>")
    tmp = os.path.join(out, f"report.html.tmp.{os.getpid()}")
    with open(tmp, "w") as f:
        f.write("\n".join(parts))
    os.replace(tmp, os.path.join(out, "report.html"))
    print(f"report: {os.path.join(out, 'report.html')}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
