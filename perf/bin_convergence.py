#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Resolution study of a bin case: runs it at several wedge resolutions and prints, per mesh,
the step count (and its ratio to the previous mesh's: 2 per halving is a step set by the bulk
CFL), the discharge time, the stagnant cone, the outlet fines per tenth of the discharged mass,
and the mean absolute difference of that curve from the previous mesh's (what must shrink for
the composition to converge).

    python3 perf/bin_convergence.py --build build/release                 # 11x30 .. 44x120
    python3 perf/bin_convergence.py --build build/release --mesh 88x240   # adds 88 x 240 (~6 min)
    python3 perf/bin_convergence.py --build build/release --set segregation.shear_induced.enabled=false

Each run goes to OUT/<nr>x<nz> (default: a new temporary folder, removed at the end unless --keep).
"""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def fines_per_tenth(run_dir):
    with open(os.path.join(run_dir, "monitors.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    m = [float(r["discharged_mass_kg"]) for r in rows]
    fine = [float(r["discharged_mass_fine_kg"]) for r in rows]
    total = m[-1]

    def fine_at(x):
        for i in range(1, len(m)):
            if m[i] >= x:
                span = max(m[i] - m[i - 1], 1e-300)
                return fine[i - 1] + (fine[i] - fine[i - 1]) * (x - m[i - 1]) / span
        return fine[-1]

    tenth = total / 10
    return [(fine_at((k + 1) * tenth) - fine_at(k * tenth)) / tenth for k in range(10)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build", "release"), help="build folder with the granflow binary")
    ap.add_argument("--case", default=os.path.join(ROOT, "cases", "paper_bin.yaml"))
    ap.add_argument("--mesh", action="append", default=[], help="extra NRxNZ meshes after the default 11x30 22x60 44x120")
    ap.add_argument("--only", action="append", default=[], help="run only these NRxNZ meshes (repeatable)")
    ap.add_argument("--set", action="append", default=[], dest="overrides", help="key=value passed to every run")
    ap.add_argument("--out", help="folder for the runs (kept)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary run folders")
    a = ap.parse_args()

    exe = os.path.join(a.build, "granflow")
    if not os.access(exe, os.X_OK):
        sys.exit(f"bin_convergence: no granflow binary at {exe} (build first, or pass --build)")
    meshes = a.only or (["11x30", "22x60", "44x120"] + a.mesh)
    out = a.out or tempfile.mkdtemp(prefix="granflow_bin_convergence_")
    print(f"case {a.case}; runs in {out}")
    print(f"{'mesh':>8} {'cells':>6} {'steps':>7} {'ratio':>6} {'T [s]':>7} {'cone [m3]':>10} {'angle':>6} "
          f"{'wall [s]':>9} {'L1':>7}  outlet fines per tenth")
    prev_steps = prev_curve = None
    try:
        for mesh in meshes:
            nr, nz = mesh.lower().split("x")
            run = os.path.join(out, mesh)
            cmd = [exe, "run", a.case, "--out", run, "--overwrite", "--no-figures", "--quiet",
                   "--set", f"mesh.nr={int(nr)}", "--set", f"mesh.nz={int(nz)}", "--set", "time.field_times_s=[]"]
            for o in a.overrides:
                cmd += ["--set", o]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"bin_convergence: {mesh} failed (exit {r.returncode}):\n{r.stderr.strip()}")
            with open(os.path.join(run, "summary.json")) as f:
                s = json.load(f)
            curve = fines_per_tenth(run)
            ratio = f"{s['steps'] / prev_steps:6.2f}" if prev_steps else f"{'-':>6}"
            l1 = f"{sum(abs(x - y) for x, y in zip(curve, prev_curve)) / 10:7.4f}" if prev_curve else f"{'-':>7}"
            print(f"{mesh:>8} {s['cells']:>6} {s['steps']:>7} {ratio} {s['discharge_time_s']:7.2f} "
                  f"{s['stagnant_volume_m3']:10.5f} {s['stagnant_angle_deg']:6.1f} {s['wall_time_s']:9.1f} {l1}  "
                  + " ".join(f"{x:.3f}" for x in curve), flush=True)
            prev_steps, prev_curve = s["steps"], curve
    finally:
        if not a.out and not a.keep:
            shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
