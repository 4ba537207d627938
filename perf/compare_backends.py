#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Backend comparison: runs the same perf/ benchmarks from every granflow build given
and prints one table per benchmark, a column group per build.

    python3 perf/compare_backends.py build/release /opt/gf/build-omp [--threads 2] [--tiny]
    python3 perf/compare_backends.py serial=build/release omp2=/opt/gf/build-omp:2

A build is DIR, LABEL=DIR or LABEL=DIR:THREADS (THREADS sets OMP_NUM_THREADS and
--kokkos-threads for an OpenMP build; default --threads). For each build it runs
DIR/perf/bench_transport and DIR/perf/bench_bin_step and reads their text output:

  * transport: Mcell-upd/s, GB/s and the fraction of the STREAM triad bandwidth each run
    measures itself (so a ratio is always against its own machine's limit), per cell order and
    kernel (the fused pass and the gather ceiling, flux+gather and flux+atomic scatter, the steps),
    and the mesh's device bytes per cell;
  * bin step: cells/s of one bin time step (bulk velocity + drift + transport) per mesh size.

The last table gives the ratio of every build's rate to the first build's. Strong/weak scaling
over MPI ranks is not here yet (perf/mpi_scaling.py measures the ranks). Python standard library
only; exits non-zero when a benchmark fails or prints nothing it can read.
"""
import argparse
import os
import re
import subprocess
import sys


def parse_build(spec, threads):
    label, _, rest = spec.rpartition("=") if "=" in spec else ("", "", spec)
    path, _, t = rest.partition(":")
    label = label or os.path.basename(os.path.normpath(path))
    return label, path, int(t) if t else threads


def run(exe, threads, tiny):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OMP_PROC_BIND="spread", OMP_PLACES="threads")
    args = [exe, f"--kokkos-threads={threads}"] + (["--tiny"] if tiny else [])
    p = subprocess.run(args, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"compare_backends: {' '.join(args)} failed (exit {p.returncode}):\n{p.stderr[-2000:]}")
    return p.stdout


ROW = re.compile(r"^(?P<order>.{24}) (?P<kernel>.{30}) +(?P<mcell>[\d.]+)\s+(?P<gbs>[\d.]+)\s+(?P<frac>[\d.]+)"
                 r"\s+(?P<bupd>[\d.]+)\s+(?P<kernels>\d+)\+(?P<copies>\d+)\s*$")
MEM = re.compile(r"^(?P<order>.{24}) \(mesh build [\d.]+ s, (?P<bytes>\d+) device bytes/cell")
HEAD = re.compile(r"backend (?P<backend>\S+), (?P<threads>\d+) threads")
STREAM = re.compile(r"STREAM triad \(same process\): (?P<gbs>[\d.]+) GB/s")
BIN = re.compile(r"^bin step:\s+(?P<cells>\d+) cells\s+(?P<ms>[\d.]+) ms/step\s+(?P<rate>[\d.e+-]+) cells/s")


def parse_transport(text):
    out = {"rows": {}, "mem": {}}
    for line in text.splitlines():
        if m := HEAD.search(line):
            out["backend"], out["threads"] = m["backend"], int(m["threads"])
        elif m := STREAM.search(line):
            out["stream"] = float(m["gbs"])
        elif m := ROW.match(line):
            out["rows"][(m["order"].strip(), m["kernel"].strip())] = (float(m["mcell"]), float(m["gbs"]), float(m["frac"]))
        elif m := MEM.match(line):
            out["mem"][m["order"].strip()] = int(m["bytes"])
    if not out["rows"]:
        sys.exit("compare_backends: no rows in the transport benchmark's output:\n" + text[-2000:])
    return out


def parse_bin(text):
    rows = {int(m["cells"]): float(m["rate"]) for m in map(BIN.match, text.splitlines()) if m}
    if not rows:
        sys.exit("compare_backends: no rows in the bin-step benchmark's output:\n" + text[-2000:])
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("builds", nargs="+", help="DIR, LABEL=DIR or LABEL=DIR:THREADS")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--tiny", action="store_true", help="small sizes (a smoke test, not a measurement)")
    a = ap.parse_args()

    results = []
    for spec in a.builds:
        label, path, threads = parse_build(spec, a.threads)
        tr = parse_transport(run(os.path.join(path, "perf", "bench_transport"), threads, a.tiny))
        bn = parse_bin(run(os.path.join(path, "perf", "bench_bin_step"), threads, a.tiny))
        results.append((label, tr, bn))
        print(f"{label}: {path}: backend {tr.get('backend', '?')}, {tr.get('threads', threads)} threads, "
              f"STREAM {tr.get('stream', float('nan')):.2f} GB/s")

    print("\nTransport kernels: Mcell-upd/s | GB/s | fraction of the build's own STREAM")
    keys = list(results[0][1]["rows"].keys())
    head = f"{'cell order':<24} {'kernel':<30}" + "".join(f" | {lab[:26]:>26}" for lab, _, _ in results)
    print(head)
    for k in keys:
        cells = []
        for _, tr, _ in results:
            r = tr["rows"].get(k)
            cells.append(f"{r[0]:8.2f} {r[1]:7.2f} {r[2]:7.3f}" if r else f"{'-':>24}")
        print(f"{k[0]:<24} {k[1]:<30}" + "".join(f" | {c:>26}" for c in cells))
    print("\nMesh device memory (bytes/cell): " +
          ", ".join(f"{lab} {max(tr['mem'].values()) if tr['mem'] else '-'}" for lab, tr, _ in results))

    print("\nBin step (bulk velocity + drift + transport), cells/s")
    sizes = sorted(results[0][2].keys())
    print(f"{'cells':>8}" + "".join(f" | {lab[:12]:>12}" for lab, _, _ in results))
    for n in sizes:
        print(f"{n:>8}" + "".join(f" | {bn.get(n, float('nan')):12.4g}" for _, _, bn in results))

    if len(results) > 1:
        base = results[0]
        print(f"\nRatio to {base[0]} (rate / rate of the first build)")
        for lab, tr, bn in results[1:]:
            ratios = [tr["rows"][k][0] / base[1]["rows"][k][0] for k in keys if k in tr["rows"] and base[1]["rows"][k][0] > 0]
            bins = [bn[n] / base[2][n] for n in sizes if n in bn and base[2][n] > 0]
            print(f"{lab}: transport kernels {min(ratios):.2f}-{max(ratios):.2f}x, bin step {min(bins):.2f}-{max(bins):.2f}x")


if __name__ == "__main__":
    main()
