#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""report.html for a process-chain run: runs each stage's figure script, then writes one
self-contained HTML page (relative images, no network resources) that sets granflow's results
beside what the paper reports (Christakis et al. §3, Figures 2-5), with units, tolerances and a status
mark for every quantity, per-class tables, the figures with captions, and the run's facts.

Usage: make_report.py OUT_DIR   (OUT_DIR holds summary.json and the bin/, conveyor/, bag/ folders)
"""
import html
import json
import math
import os
import subprocess
import sys

try:
    import yaml
except ImportError:  # the resolved cases are then read for nothing but the class table
    yaml = None

HERE = os.path.dirname(os.path.abspath(__file__))
STAGES = [
    ("bin", "plot_bin.py", "Bin discharge with size segregation"),
    ("conveyor", "plot_conveyor.py", "Pneumatic conveying with degradation"),
    ("bag", "plot_bag.py", "Moisture-migration caking in the bag"),
]
OK, BAD, INPUT = "pass", "fail", "input"
MARK = {OK: "✔ within", BAD: "✘ outside", INPUT: "= input"}


# ---- formatting: every number with its unit and 3-4 significant figures ------------------------

def num(v, digits=4):
    """A number with `digits` significant figures, in plain notation between 1e-3 and 1e6."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    v = float(v)
    if v == 0:
        return "0"
    a = abs(v)
    if 1e-3 <= a < 1e6:
        decimals = max(0, digits - 1 - int(math.floor(math.log10(a))))
        return f"{v:.{decimals}f}"
    m, e = f"{v:.{digits - 1}e}".split("e")
    return f"{m}×10<sup>{int(e)}</sup>"


def pct(v, digits=3):
    return "n/a" if v is None else num(100.0 * v, digits) + " %"


def with_unit(v, unit, digits=4):
    return num(v, digits) + (" " + unit if unit else "")


def esc(s):
    return html.escape(str(s))


def table(header, rows, cls=""):
    out = [f"<div class='scroll'><table class='{cls}'><tr>" + "".join(f"<th>{h}</th>" for h in header) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>")
    out.append("</table></div>")
    return "\n".join(out)


def status_cell(status):
    return f"<span class='st {status}'>{MARK[status]}</span>"


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def read_yaml(path):
    if yaml is None:
        return {}
    try:
        with open(path) as f:
            return yaml.safe_load(f) or {}
    except (OSError, yaml.YAMLError):
        return {}


# ---- paper versus granflow, per stage ---------------------------------------------------------

def bin_rows(s, case, notes):
    rows = []
    classes = case.get("classes", [])
    names = [c["name"] for c in classes]
    fine = min(classes, key=lambda c: c["diameter_m"])["name"] if classes else None
    t = s.get("discharge_time_s")
    if t is not None:
        ok = abs(t - 60.0) <= 6.0
        rows.append(["Discharge time", "about 60 s (§3.2)", with_unit(t, "s", 3), "60 s ± 10 %", status_cell(OK if ok else BAD)])
    tb = s.get("channel_breakthrough_time_s")
    if tb is not None and t:
        share = tb / t
        rows.append(["Channel reaches the top surface", "in less than 10 % of the emptying time (§3.2)",
                     with_unit(tb, "s", 3) + f" ({pct(share)} of it)", "< 10 %", status_cell(OK if share < 0.10 else BAD)])
    ang, repose = s.get("stagnant_angle_deg"), case.get("material", {}).get("angle_of_repose_deg")
    if ang is not None and repose is not None:
        rows.append(["Final stagnant region's surface angle", "at the material's angle of repose (§3.2, Fig. 2c)",
                     with_unit(ang, "°", 3), f"{num(repose, 3)}° ± 2°", status_cell(OK if abs(ang - repose) <= 2 else BAD)])
    vs, vc = s.get("stagnant_volume_m3"), s.get("repose_cone_volume_m3")
    if vs is not None and vc:
        rows.append(["Stagnant volume", "the cone at the angle of repose (§3.2, Fig. 2c)",
                     with_unit(vs * 1000, "L", 3) + f" (cone {with_unit(vc * 1000, 'L', 3)})", "cone ± 5 %",
                     status_cell(OK if abs(vs / vc - 1) <= 0.05 else BAD)])
    early = s.get("early_stage_outlet_mass_fraction_by_class", {})
    late = s.get("late_stage_outlet_mass_fraction_by_class", {})
    if fine in early and fine in late:
        drop = early[fine] - late[fine]
        rows.append([f"Outlet {esc(fine)} fraction over the discharge",
                     "drops quickly: coarse driven to the high-shear centre (§3.2, Fig. 3)",
                     f"{pct(early[fine])} in the first 20 % of the mass → {pct(late[fine])} in the last 20 %",
                     "a drop of ≥ 5 points", status_cell(OK if drop >= 0.05 else BAD)])
        coarse = [n for n in names if n != fine]
        if coarse:
            c = coarse[0]
            rows.append(["Late-stage outlet composition", "about 70 % coarse, 30 % fine (§3.3) <sup>[1]</sup>",
                         f"{pct(late.get(c))} {esc(c)}, {pct(late[fine])} {esc(fine)}", "70 % ± 7 % coarse",
                         status_cell(OK if abs(late.get(c, 0) - 0.70) <= 0.07 else BAD)])
            notes.append(late_stage_footnote(s, case, fine))
    return rows


def late_stage_footnote(s, case, fine):
    """The paper's late-stage 70/30 against its own fill: the fines budget, from this run's numbers."""
    m = s.get("fill_mean_mass_fraction_by_class", {}).get(fine)
    sf = s.get("stagnant_fraction")
    xs = s.get("stagnant_mass_fraction_by_class", {}).get(fine)
    axis = case.get("fill", {}).get("axis")
    names = [c["name"] for c in case.get("classes", [])]
    if m is None or sf is None or xs is None:
        return "[1] The fines budget cannot be evaluated: the summary lacks the fill or residue composition."
    late_share = 0.2 * (1 - sf)            # the last 20 % of the discharged mass, as a share of the fill
    first_share = 0.8 * (1 - sf)
    need = (m - 0.30 * late_share - sf * xs) / first_share
    richest = axis[names.index(fine)] if axis and fine in names else None
    text = (f"[1] The paper's numbers disagree with each other. The fill holds {pct(m)} {esc(fine)} (mass). "
            f"The retained cone is {pct(sf)} of the fill, at {pct(xs)} {esc(fine)} in this run. "
            f"A last 20 % of the discharge at 30 % {esc(fine)} carries {num(0.30 * late_share, 3)} of the fill's mass "
            f"in {esc(fine)}. The first 80 % ({num(first_share, 3)} of the fill) must then carry the rest, "
            f"({num(m, 3)} − {num(0.30 * late_share, 3)} − {num(sf, 3)} × {num(xs, 3)}) / {num(first_share, 3)} "
            f"= {pct(need)} {esc(fine)} on average")
    if richest is not None:
        text += (f", more than the richest material in the bin ({pct(richest)} on the axis): "
                 "a mass-conserving model cannot reach the paper's late stage with the paper's fill")
    return text + "."


def conveyor_rows(s, case):
    rows = []
    air = case.get("air", {})
    solids = case.get("solids", {})
    pipe = case.get("pipe", {})
    if "volumetric_flow_m3_s" in air:
        rows.append(["Air flow at the inlet", "0.041 m³/s (§3.3)", with_unit(air["volumetric_flow_m3_s"], "m³/s", 3),
                     "the case", status_cell(INPUT)])
    if "mass_flow_kg_s" in solids:
        rows.append(["Solids flow", "0.61 kg/s (§3.3)", with_unit(solids["mass_flow_kg_s"], "kg/s", 3), "the case",
                     status_cell(INPUT)])
    if "diameter_m" in pipe:
        rows.append(["Pipe and bend diameter", "5.3 cm (§3.3)", with_unit(pipe["diameter_m"] * 100, "cm", 3), "the case",
                     status_cell(INPUT)])
    d = s.get("dust_fraction_outlet")
    if d is not None:
        rows.append(["Dust (< 0.5 mm) at the outlet", "more than 90 % of the mass (§3.3, Fig. 4a)", pct(d), "> 90 %",
                     status_cell(OK if d > 0.90 else BAD)])
    r = s.get("max_particle_to_air_velocity_ratio")
    if r is not None:
        rows.append(["Particles after the bends", "re-accelerate but stay below the air velocity (§3.3, Fig. 4b)",
                     f"largest particle/air velocity ratio {num(r, 3)}", "< 1", status_cell(OK if r < 1 else BAD)])
    return rows


def bag_rows(s, case):
    rows = []
    length = case.get("geometry", {}).get("length_m")
    x = s.get("max_caking_strength_position_m")
    if x is not None and length:
        rows.append(["Hardest cake", "adjacent to the bag lining (§3.4, Fig. 5c)",
                     f"{with_unit(s.get('max_caking_strength_pa', 0) / 1000, 'kPa', 3)} at {with_unit(x * 100, 'cm', 3)} "
                     "from the bag-air interface", f"within the first 10 % of the strip ({num(length * 10, 3)} cm)",
                     status_cell(OK if x <= 0.1 * length else BAD)])
    dT = s.get("centre_temperature_change_k")
    if dT is not None:
        rows.append(["Bag centre", "no detectable change in temperature towards the centre (§3.4)",
                     f"temperature change {with_unit(abs(dT), 'K', 3)}", "< 0.5 K", status_cell(OK if abs(dT) < 0.5 else BAD)])
    w = s.get("water_balance_rel_error")
    if w is not None:
        rows.append(["Total water content", "constant: the bag is impermeable (§3.4)", f"relative balance error {num(w, 3)}",
                     "< 10<sup>-9</sup>", status_cell(OK if abs(w) < 1e-9 else BAD)])
    init = case.get("initial", {})
    if "temperature_c" in init:
        rows.append(["Initial state", "18 °C, 0.068 % moisture (§3.4)",
                     f"{with_unit(init['temperature_c'], '°C', 3)}, {with_unit(init.get('moisture_percent', float('nan')), '%', 3)}",
                     "the case", status_cell(INPUT)])
    return rows


# ---- per-class tables ----------------------------------------------------------------------------

def bin_class_table(s, case):
    classes = case.get("classes", [])
    keys = [("fill_mean_mass_fraction_by_class", "fill (mean)"),
            ("early_stage_outlet_mass_fraction_by_class", "outlet, first 20 %"),
            ("late_stage_outlet_mass_fraction_by_class", "outlet, last 20 %"),
            ("outlet_mass_fraction_by_class", "outlet, whole discharge"),
            ("stagnant_mass_fraction_by_class", "stagnant residue")]
    rows = []
    for c in classes:
        rows.append([esc(c["name"]), with_unit(c["diameter_m"] * 1000, "mm", 3)] +
                    [pct(s.get(k, {}).get(c["name"])) for k, _ in keys])
    return table(["class", "diameter"] + [h for _, h in keys], rows)


def conveyor_class_table(s, case):
    names = s.get("class_names", [])
    classes = case.get("classes", [])
    inlet = case.get("solids", {}).get("inlet_mass_fractions", [])
    outlet = s.get("outlet_mass_fraction_by_class", [])
    if isinstance(outlet, dict):
        outlet = [outlet.get(n) for n in names]
    rows = []
    for i, n in enumerate(names):
        c = classes[i] if i < len(classes) else {}
        size = (f"{num(c['lower_m'] * 1000, 3)}–{num(c['upper_m'] * 1000, 3)} mm" if "lower_m" in c and "upper_m" in c
                else "")
        rows.append([esc(n), size, pct(inlet[i] if i < len(inlet) else None), pct(outlet[i] if i < len(outlet) else None)])
    return table(["class", "size range", "inlet", "outlet"], rows)


# ---- the page ------------------------------------------------------------------------------------

FIGURES = {
    "bin": [("snapshots.png", "Material (top), flow/no-flow (middle) and fines fraction (bottom) at 2, 30 and 60 s: "
                              "the paper's Figure 2, with the fines field it does not show."),
            ("outlet_composition.png", "Outlet composition against the discharged mass, with the fill's axis, mean and "
                                       "wall compositions as reference lines: the paper's Figure 3.")],
    "conveyor": [("psd_after_bends.png", "Size distribution at the inlet and after each bend: the paper's Figure 4a."),
                 ("velocities.png", "Air and particle velocities along the line (bends in grey): the paper's Figure 4b."),
                 ("pressure.png", "Air pressure along the line (bends in grey).")],
    "bag": [("bag_profiles.png", "Temperature, solids moisture and caking strength along the strip at the output "
                                 "times: the paper's Figure 5.")],
}

CSS = ("body{font-family:system-ui,sans-serif;max-width:1150px;margin:1.5em auto;padding:0 1em;color:#222;line-height:1.45}"
       "table{border-collapse:collapse;margin:0.6em 0;font-size:0.95em}td,th{border:1px solid #bbb;padding:4px 8px;"
       "text-align:left;vertical-align:top}th{background:#f2f2f2}.scroll{overflow-x:auto}"
       "img{max-width:100%;height:auto;border:1px solid #ddd}figure{margin:1em 0}figcaption{font-size:0.9em;color:#444}"
       ".st{white-space:nowrap;font-weight:600}.st.pass{color:#16702e}.st.fail{color:#b3261e}.st.input{color:#555}"
       ".note{font-size:0.9em;color:#333}h2{margin-top:1.8em;border-bottom:1px solid #ddd}"
       "@media (max-width:600px){body{margin:0.5em auto}td,th{padding:3px 4px;font-size:0.85em}}")


def main(out):
    top = read_json(os.path.join(out, "summary.json"))
    stages = top.get("stages", {})
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
             "<meta name='viewport' content='width=device-width, initial-scale=1'>",
             "<title>granflow process chain report</title>", f"<style>{CSS}</style></head><body>",
             "<h1>granflow: bin → pneumatic conveyor → bag</h1>",
             "<p>The paper's complete example (a binary mixture discharged from a flat-bottomed bin in core flow, "
             "conveyed through five 90° bends, stored 24 h in a bag under a 40 °C / 10 °C day-night cycle), run by "
             "granflow. Each stage's table sets what the paper reports beside granflow's value, the tolerance or "
             "expectation used, and whether the value is within it.</p>"]
    ok = True
    notes = []
    summary_rows = []
    for key, script, title in STAGES:
        sub = os.path.join(out, key)
        if not os.path.isdir(sub):
            continue
        rc = subprocess.call([sys.executable, os.path.join(HERE, script), sub])
        if rc != 0:
            print(f"make_report: {script} failed with exit {rc}", file=sys.stderr)
            ok = False
        s = stages.get(key, read_json(os.path.join(sub, "summary.json")))
        case = read_yaml(os.path.join(sub, "case.resolved.yaml"))
        parts.append(f"<h2 id='{key}'>{esc(title)}</h2>")
        if key == "bin":
            rows = bin_rows(s, case, notes)
        elif key == "conveyor":
            rows = conveyor_rows(s, case)
        else:
            rows = bag_rows(s, case)
        summary_rows += [(title, r) for r in rows]
        parts.append("<h3>Paper versus granflow</h3>")
        parts.append(table(["quantity", "paper", "granflow", "tolerance / expectation", "status"], rows, "paper"))
        if key == "bin" and case:
            parts.append("<h3>Composition by class (mass fractions)</h3>" + bin_class_table(s, case))
        if key == "conveyor":
            parts.append("<h3>Size classes (mass fractions)</h3>" + conveyor_class_table(s, case))
        if key == "bag":
            parts.append(f"<p>Material {esc(s.get('material', ''))}, Sauter mean particle diameter "
                         f"{with_unit(s.get('particle_diameter_m', float('nan')) * 1000, 'mm', 3)}; "
                         f"energy balance error {num(s.get('energy_balance_rel_error'), 3)}.</p>")
        for name, caption in FIGURES.get(key, []):
            rel = f"{key}/figures/{name}"
            if os.path.exists(os.path.join(out, rel)):
                parts.append(f"<figure><img src='{esc(rel)}' alt='{esc(caption)}'><figcaption>{esc(caption)}"
                             "</figcaption></figure>")
    if notes:
        parts.append("<h3>Notes</h3>" + "".join(f"<p class='note'>{n}</p>" for n in notes))

    # Run facts.
    parts.append("<h2 id='facts'>Run facts</h2>")
    facts = [["chain case", f"<code>{esc(top.get('case', ''))}</code>"],
             ["backend", f"{esc(top.get('backend', ''))}, {esc(top.get('threads', 'n/a'))} threads, "
                         f"{esc(top.get('ranks', 1))} rank(s)"],
             ["wall time", with_unit(top.get("wall_time_s", float("nan")), "s", 3)],
             ["worst stage mass balance error", num(top.get("mass_balance_rel_error"), 3)]]
    parts.append(table(["", ""], facts))
    rows = []
    for key, _, title in STAGES:
        s = stages.get(key)
        if s is None:
            continue
        links = " · ".join(f"<a href='{key}/{f}'>{f}</a>" for f in ("summary.json", "case.resolved.yaml", "fields.xdmf")
                           if os.path.exists(os.path.join(out, key, f)))
        rows.append([esc(key), f"<code>{esc(s.get('case', ''))}</code>", esc(s.get("cells", "")), esc(s.get("steps", "")),
                     with_unit(s.get("wall_time_s", float("nan")), "s", 3), num(s.get("mass_balance_rel_error"), 3), links])
    parts.append(table(["stage", "case", "cells", "steps", "wall time", "mass balance error", "files"], rows))
    warnings = list(top.get("log_warnings", []))
    for key, _, _ in STAGES:
        warnings += [f"{key}: {w}" for w in stages.get(key, {}).get("warnings", []) if isinstance(w, str)]
    parts.append("<h3>Warnings raised during the run</h3>")
    parts.append("<ul>" + "".join(f"<li>{esc(w)}</li>" for w in warnings) + "</ul>" if warnings else "<p>None.</p>")
    h = top.get("handoff", {})
    if h:
        names = h.get("conveyor_class_names", [])
        fr = h.get("conveyor_inlet_mass_fractions", [])
        rows = [[esc(n), pct(fr[i]) if i < len(fr) else ""] for i, n in enumerate(names)]
        parts.append(f"<h3>Hand-off: bin → conveyor ({esc(h.get('bin_product', ''))} product)</h3>" +
                     table(["conveyor class", "inlet mass fraction"], rows))
        if "bag_particle_diameter_m" in h:
            parts.append(f"<p>Conveyor → bag: Sauter mean diameter "
                         f"{with_unit(h['bag_particle_diameter_m'] * 1000, 'mm', 3)} of the outlet distribution.</p>")
    parts.append("</body></html>")
    tmp = os.path.join(out, f"report.html.tmp.{os.getpid()}")
    with open(tmp, "w") as f:
        f.write("\n".join(parts))
    os.replace(tmp, os.path.join(out, "report.html"))
    print(f"report: {os.path.join(out, 'report.html')}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
