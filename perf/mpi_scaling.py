#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Strong and weak MPI scaling of the domain-decomposed scenes, measured on this
machine with the real binary under `mpiexec -n R`, with no output inside the time loop:

  * --scene advect (default): `granflow run cases/advect_box.yaml` made 3D (a box of NX*NY*NZ
    cells, solid-body rotation about z, MUSCL/van Leer, SSP-RK2, two size classes) for a fixed
    number of steps;
  * --scene bin: `granflow run cases/hopper3d_large.yaml` (the paper's bin as a 3D O-grid of
    2,022,400 cells by default: kinematic flow, avalanches, segregation, upwind transport) over
    the first --bin-end-s seconds; weak scaling stacks R times the layers (--bin-mesh NZ) in the
    same bin, so the step count changes and the rows compare rates per rank.

    python3 perf/mpi_scaling.py --build build/release                 # 128^3 = 2.1 M cells, 1 -> 2 ranks
    python3 perf/mpi_scaling.py --build build/release --cells 64 64 64 --ranks 1 2 4
    python3 perf/mpi_scaling.py --build build/release --scene bin --repeat 1

Figures are read from each run's summary.json: `time_loop_wall_s` (barrier to the slowest rank's
end of the loop; mesh build, partition and the initial output are outside it) and
`cell_steps_per_s`. The limit each figure is compared with is measured in the same invocation:

  * strong scaling (same mesh on R ranks): efficiency = T(1) / (R * T(R)), against perfect
    division of the 1-rank run measured here;
  * weak scaling (R times the cells on R ranks, the z extent stretched): efficiency = T(1) / T(R);
  * the memory-bandwidth ceiling: STREAM triad of R concurrent 1-thread processes over that of
    one (bench_transport --stream-only). The transport is bandwidth-bound, so a strong-scaling
    speedup T(1)/T(R) near that ratio is the most R ranks can give on this machine.

Each row is the best of --repeat runs. On a 2-core machine R = 2 uses both cores with one Kokkos
thread per rank (OMP_NUM_THREADS=1 for OpenMP builds); R > cores is oversubscribed and says
nothing about scaling. The load average printed with each row tells whether others were running.
Python standard library only; exits non-zero when a run fails.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
CASE = os.path.join(HERE, "..", "cases", "advect_box.yaml")
BIN_CASE = os.path.join(HERE, "..", "cases", "hopper3d_large.yaml")


def command(args, ranks, cells, zmax, out):
    nx, ny, nz = cells
    if args.scene == "bin":
        case = BIN_CASE
        end = args.bin_end_s
        sets = [f"mesh.n_core={nx}", f"mesh.n_ring={ny}", f"mesh.nz={nz}", f"time.end_s={end}",
                f"time.output_interval_s={end}", "time.field_times_s=[]", "checkpoint.interval_wall_s=0"]
    else:
        case = CASE
        dt_est = 0.8 * (1.0 / max(nx, ny)) / (0.5 * 2 ** 0.5 * 6.283185307179586)  # CFL step of the corners
        end = dt_est * args.steps
        sets = [f"mesh.cells=[{nx},{ny},{nz}]", f"mesh.upper=[1,1,{zmax}]", f"time.end_s={end}",
                f"time.output_interval_s={end}", "boundaries.zmin.type=wall", "boundaries.zmax.type=wall",
                f"checkpoint.interval_wall_s=0"]
    cmd = [os.path.join(args.build, "granflow"), "--log-level", "warn", "run", case, "--quiet", "--no-figures",
           "--overwrite", "--out", out]
    for s in sets:
        cmd += ["--set", s]
    env = dict(os.environ, OMP_NUM_THREADS=str(args.threads), OMPI_ALLOW_RUN_AS_ROOT="1",
               OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_btl_vader_single_copy_mechanism="none")
    if ranks > 1 or args.launcher_for_one:
        cmd = [args.mpiexec, "-n", str(ranks), "--oversubscribe", "--bind-to", "core" if ranks <= os.cpu_count() else "none"] + cmd
    return cmd, env


def finish(cmd, rc, stdout, stderr, out):
    if rc != 0:
        sys.exit(f"mpi_scaling: {' '.join(cmd)} failed (exit {rc}):\n{stdout[-1500:]}{stderr[-1500:]}")
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def run_once(args, ranks, cells, zmax, out):
    cmd, env = command(args, ranks, cells, zmax, out)
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    return finish(cmd, p.returncode, p.stdout, p.stderr, out)


def run_copies(args, copies, cells, zmax, tmp, tag):
    """`copies` independent 1-rank runs of the same job at once, one pinned to each core: the
    throughput this machine gives `copies` cores doing this work with no communication at all."""
    procs = []
    for i in range(copies):
        out = os.path.join(tmp, f"{tag}_copy{i}")
        cmd, env = command(args, 1, cells, zmax, out)
        cmd = ["taskset", "-c", str(i % os.cpu_count())] + cmd
        procs.append((cmd, out, subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)))
    runs = []
    for cmd, out, p in procs:
        so, se = p.communicate()
        runs.append(finish(cmd, p.returncode, so, se, out))
    return runs


def stream_aggregate(args, procs):
    """STREAM triad summed over `procs` concurrent single-thread processes (bench_transport
    --stream-only): the memory-bandwidth ceiling of `procs` ranks on this machine."""
    exe = os.path.join(args.build, "perf", "bench_transport")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    ps = [subprocess.Popen([exe, "--stream-only"], env=env, stdout=subprocess.PIPE, text=True) for _ in range(procs)]
    total = 0.0
    for p in ps:
        out, _ = p.communicate()
        if p.returncode != 0:
            sys.exit(f"mpi_scaling: {exe} --stream-only failed (exit {p.returncode})")
        for line in out.splitlines():
            if "STREAM triad" in line:
                total += float(line.split(":")[1].split()[0])
    return total


def best(args, ranks, cells, zmax, tmp):
    runs = [run_once(args, ranks, cells, zmax, os.path.join(tmp, f"r{ranks}_{i}")) for i in range(args.repeat)]
    return min(runs, key=lambda s: s["time_loop_wall_s"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(HERE, "..", "build", "release"), help="granflow build folder")
    ap.add_argument("--scene", choices=["advect", "bin"], default="advect")
    ap.add_argument("--cells", type=int, nargs=3, default=[128, 128, 128], metavar=("NX", "NY", "NZ"),
                    help="advect: strong-scaling mesh (default 128 128 128)")
    ap.add_argument("--bin-mesh", type=int, nargs=3, default=[32, 64, 200], metavar=("N_CORE", "N_RING", "NZ"),
                    help="bin: cylinder_bin resolution (default 32 64 200 = 2,022,400 cells)")
    ap.add_argument("--bin-end-s", type=float, default=0.0026,
                    help="bin: simulated seconds per run (default 0.0026: ~30 steps at the default mesh; dt drops to ~2e-5 s once the surface moves)")
    ap.add_argument("--weak-nz", type=int, default=0, help="cells in z per rank for weak scaling (default NZ/2)")
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=10, help="time steps per run (default 10)")
    ap.add_argument("--repeat", type=int, default=2, help="runs per row, the fastest counts (default 2)")
    ap.add_argument("--threads", type=int, default=1, help="Kokkos threads per rank (OpenMP builds)")
    ap.add_argument("--mpiexec", default=shutil.which("mpiexec") or "mpiexec")
    ap.add_argument("--launcher-for-one", action="store_true", help="run R = 1 under mpiexec too")
    ap.add_argument("--no-weak", action="store_true")
    ap.add_argument("--no-copies", action="store_true",
                    help="skip the machine-limit rows (R independent 1-rank copies at once)")
    args = ap.parse_args()
    if 1 not in args.ranks:
        sys.exit("mpi_scaling: --ranks must include 1 (the reference)")

    tmp = tempfile.mkdtemp(prefix="granflow_scaling_")
    try:
        what = f"{args.steps} steps" if args.scene == "advect" else f"bin over {args.bin_end_s} s"
        print(f"granflow MPI scaling ({args.scene}), build {os.path.abspath(args.build)}, {os.cpu_count()} cores, "
              f"{args.threads} thread(s) per rank, {what}, best of {args.repeat}")
        if os.path.exists(os.path.join(args.build, "perf", "bench_transport")):
            s1 = stream_aggregate(args, 1)
            line = f"STREAM triad, 1 process: {s1:.2f} GB/s"
            for r in sorted(args.ranks):
                if r > 1:
                    sr = stream_aggregate(args, r)
                    line += f"; {r} concurrent processes: {sr:.2f} GB/s (bandwidth ceiling of the speedup: {sr / s1:.2f})"
            print(line)
        hdr = f"{'mode':<7} {'ranks':>5} {'cells':>10} {'loop s':>9} {'Mcell-steps/s':>14} {'efficiency':>10} {'load':>5} {'B/cell':>7}"
        print(hdr)
        print("-" * len(hdr))
        cells = args.cells if args.scene == "advect" else args.bin_mesh
        nx, ny, nz = cells
        # Rounds of every rank count in turn (1, 2, 1, 2, ...), not all repeats of one count in a
        # row: this VM's speed drifts over minutes, and a drift then hits every count alike. Each
        # round also gives a paired efficiency from runs minutes apart.
        ranks = sorted(args.ranks)
        rounds = []
        for i in range(args.repeat):
            rounds.append({r: (os.getloadavg()[0], run_once(args, r, cells, 1.0, os.path.join(tmp, f"r{r}_{i}")))
                           for r in ranks})
        ref = None
        for r in ranks:
            load, s = min((x[r] for x in rounds), key=lambda ls: ls[1]["time_loop_wall_s"])
            # Per-rank rate over the 1-rank rate: T(1) / (R T(R)) for the same steps.
            if r == 1:
                ref = s["cell_steps_per_s"]
            eff = s["cell_steps_per_s"] / (r * ref)
            print(f"{'strong':<7} {r:>5} {s['cells']:>10} {s['time_loop_wall_s']:>9.3f} {s['cell_steps_per_s'] / 1e6:>14.3f} "
                  f"{eff:>10.3f} {load:>5.1f} {s['memory_bytes_per_cell']:>7.0f}")
        for r in ranks:
            if r == 1:
                continue
            paired = [x[r][1]["cell_steps_per_s"] / (r * x[1][1]["cell_steps_per_s"]) for x in rounds]
            print(f"  {r} ranks, efficiency of each round against that round's 1-rank run: "
                  + ", ".join(f"{e:.3f}" for e in paired))
        # The machine's own limit for R busy cores: R copies of the 1-rank job at once (no
        # communication); their mean rate over the rank-1 rate is the best efficiency R ranks
        # can reach here, whatever the decomposition does.
        if not args.no_copies and shutil.which("taskset"):
            for r in sorted(args.ranks):
                if r == 1 or r > os.cpu_count():
                    continue
                load = os.getloadavg()[0]
                best_copies = None
                for i in range(args.repeat):
                    runs = run_copies(args, r, cells, 1.0, tmp, f"c{r}_{i}")
                    rate = sum(x["cell_steps_per_s"] for x in runs) / r
                    if best_copies is None or rate > best_copies[0]:
                        best_copies = (rate, max(x["time_loop_wall_s"] for x in runs))
                rate, wall = best_copies
                print(f"{'copies':<7} {r:>5} {runs[0]['cells']:>10} {wall:>9.3f} {r * rate / 1e6:>14.3f} "
                      f"{rate / ref:>10.3f} {load:>5.1f} {'':>7}")
        if not args.no_weak:
            wnz = args.weak_nz or max(1, nz // 2)
            ref = None
            for r in sorted(args.ranks):
                load = os.getloadavg()[0]
                s = best(args, r, [nx, ny, wnz * r], float(wnz * r) / nz, tmp)
                # Rate per rank against the 1-rank rate (T(1) / T(R) for equal steps).
                if r == 1:
                    ref = s["cell_steps_per_s"]
                eff = s["cell_steps_per_s"] / (r * ref)
                print(f"{'weak':<7} {r:>5} {s['cells']:>10} {s['time_loop_wall_s']:>9.3f} {s['cell_steps_per_s'] / 1e6:>14.3f} "
                      f"{eff:>10.3f} {load:>5.1f} {s['memory_bytes_per_cell']:>7.0f}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
