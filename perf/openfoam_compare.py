#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Side-by-side: granflow's transport step against OpenFOAM's explicit step on the same mesh.

Both advance a scalar (OpenFOAM) or 5 size classes (granflow, perf/bench_transport) on an N^3 box
of unit side (N = 100: 1 M hexahedra) in the uniform flow u = (1, 0.5, 0.25) m/s at Courant 0.5
(dt = 0.5 h / 1.75), inflow through the three min faces and outflow through the three max ones,
with two schemes: first-order upwind with forward Euler, and a van Leer TVD face value with the
two-stage SSP Runge-Kutta. The OpenFOAM side is a small explicit solver written here,
T -= dt fvc::div(phi, T) per stage (fvSchemes `div(phi,T) Gauss upwind` or `Gauss vanLeer`),
compiled against the OpenFOAM sources of the installed version, since Debian's package ships
neither headers nor wmake. The two codes run alternately, round after round, and the table gives
per-class-cell (granflow) and per-cell (OpenFOAM) updates per second, best of the rounds, and
their ratio; each round's own ratio is printed too (this VM's speed drifts over minutes).

OpenFOAM is used when `blockMesh` is on PATH (Debian: `apt-get install openfoam`, v1912). The
solver needs the matching source tree once: `apt-get source openfoam` (with a deb-src entry in
/etc/apt/sources.list.d) and `--foam-src DIR` pointing at the unpacked tree (the folder holding
src/OpenFOAM); the binary is then kept in the work folder. Without either, the script says what
is missing and exits 0 (skipped).

usage: python3 perf/openfoam_compare.py --build build/release [--n 100] [--steps 20]
           [--repeat 2] [--foam-src DIR] [--work DIR]
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import time

SOLVER = r"""
// granflowExplicitFoam: explicit transport of T by the face flux of a fixed U, forward Euler or
// two-stage SSP-RK2 (controlDict `stages`); prints the wall time of the time loop alone.
#include "fvCFD.H"
#include <chrono>

int main(int argc, char* argv[])
{
    #include "setRootCase.H"
    #include "createTime.H"
    #include "createMesh.H"
    const label stages = runTime.controlDict().lookupOrDefault<label>("stages", 2);
    volScalarField T
    (
        IOobject("T", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::NO_WRITE),
        mesh
    );
    volVectorField U
    (
        IOobject("U", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::NO_WRITE),
        mesh
    );
    const surfaceScalarField phi("phi", fvc::flux(U));
    label steps = 0;
    const auto t0 = std::chrono::steady_clock::now();
    while (runTime.loop())
    {
        const dimensionedScalar dt = runTime.deltaT();
        if (stages == 1)
        {
            T -= dt*fvc::div(phi, T);
        }
        else
        {
            const volScalarField T0("T0", T);
            T -= dt*fvc::div(phi, T);
            T.correctBoundaryConditions();
            T = 0.5*T0 + 0.5*(T - dt*fvc::div(phi, T));
        }
        T.correctBoundaryConditions();
        ++steps;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Info<< "granflow-compare: cells " << mesh.nCells() << " steps " << steps << " seconds " << s
        << " sum " << gSum(T.primitiveField()) << endl;
    return 0;
}
"""

LIBS = ["OpenFOAM", "finiteVolume", "meshTools", "OSspecific/POSIX"]


def foam_env():
    env = dict(os.environ)
    if "WM_PROJECT_DIR" not in env:
        for d in ("/usr/share/openfoam", "/usr/lib/openfoam/openfoam1912"):
            if os.path.isfile(os.path.join(d, "etc", "controlDict")):
                env["WM_PROJECT_DIR"] = d
                break
    # glibc would return OpenFOAM's per-step temporaries to the system and fault them in again
    # every step (6.4 M/s instead of 82 M/s for upwind on this VM): keep them, as a tuned install would.
    env.setdefault("GLIBC_TUNABLES", "glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=17179869184")
    return env


def skip(why, how):
    print(f"openfoam_compare: skipped: {why}")
    print(f"  {how}")
    sys.exit(0)


def ln_include(src_root, lib, out):
    """What wmakeLnInclude does: every source and header file of a library, linked into one folder."""
    d = os.path.join(out, lib.replace("/", "_"))
    if os.path.isdir(d):
        return d
    os.makedirs(d + ".tmp", exist_ok=True)
    for root, _, files in os.walk(os.path.join(src_root, "src", lib)):
        if "lnInclude" in root.split(os.sep):
            continue
        for f in files:
            if re.search(r"\.(H|C|h|hxx|cxx|hpp|cpp)$", f):
                dst = os.path.join(d + ".tmp", f)
                if not os.path.exists(dst):
                    os.symlink(os.path.join(root, f), dst)
    os.rename(d + ".tmp", d)
    return d


def build_solver(src_root, work):
    exe = os.path.join(work, "granflowExplicitFoam")
    if os.path.isfile(exe):
        return exe
    if not src_root or not os.path.isdir(os.path.join(src_root, "src", "OpenFOAM")):
        skip("the explicit solver is not built and no OpenFOAM source tree was given",
             "apt-get source openfoam (needs a deb-src entry), then --foam-src <the unpacked folder>")
    inc = [ln_include(src_root, lib, os.path.join(work, "lnInclude")) for lib in LIBS]
    src = os.path.join(work, "granflowExplicitFoam.C")
    with open(src, "w") as f:
        f.write(SOLVER)
    cmd = ["g++", "-std=c++14", "-O3", "-m64", "-fPIC", "-DOPENFOAM=1912", "-DWM_DP", "-DWM_LABEL_SIZE=32",
           "-DNoRepository", "-ftemplate-depth-100", "-w"] + [f"-I{i}" for i in inc] + \
          [src, "-o", exe, "-Xlinker", "--no-as-needed", "-lfiniteVolume", "-lmeshTools", "-lOpenFOAM", "-lPstream", "-ldl", "-lm"]
    print("openfoam_compare: building the explicit solver (once) ...", flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stderr[-4000:])
        sys.exit("openfoam_compare: the explicit solver did not build (see above)")
    return exe


def write_case(d, n, steps, stages, scheme):
    h = 1.0 / n
    dt = 0.5 * h / 1.75
    for sub in ("system", "constant", "0"):
        os.makedirs(os.path.join(d, sub), exist_ok=True)
    head = lambda cls, obj: ("FoamFile\n{\n    version 2.0;\n    format ascii;\n    class %s;\n    object %s;\n}\n"
                             % (cls, obj))
    with open(os.path.join(d, "system", "blockMeshDict"), "w") as f:
        f.write(head("dictionary", "blockMeshDict") + f"""
convertToMeters 1;
vertices ((0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 1) (1 0 1) (1 1 1) (0 1 1));
blocks (hex (0 1 2 3 4 5 6 7) ({n} {n} {n}) simpleGrading (1 1 1));
boundary
(
    inlet {{ type patch; faces ((0 4 7 3) (0 1 5 4) (0 3 2 1)); }}
    outlet {{ type patch; faces ((1 2 6 5) (3 7 6 2) (4 5 6 7)); }}
);
""")
    with open(os.path.join(d, "system", "controlDict"), "w") as f:
        f.write(head("dictionary", "controlDict") + f"""
application granflowExplicitFoam;
startFrom startTime;
startTime 0;
stopAt endTime;
endTime {steps * dt!r};
deltaT {dt!r};
writeControl timeStep;
writeInterval {10 * steps};
stages {stages};
""")
    with open(os.path.join(d, "system", "fvSchemes"), "w") as f:
        f.write(head("dictionary", "fvSchemes") + f"""
ddtSchemes {{ default Euler; }}
gradSchemes {{ default Gauss linear; }}
divSchemes {{ default none; div(phi,T) Gauss {scheme}; }}
interpolationSchemes {{ default linear; }}
snGradSchemes {{ default corrected; }}
laplacianSchemes {{ default none; }}
""")
    with open(os.path.join(d, "system", "fvSolution"), "w") as f:
        f.write(head("dictionary", "fvSolution"))
    with open(os.path.join(d, "0", "T"), "w") as f:
        f.write(head("volScalarField", "T") + """
dimensions [0 0 0 0 0 0 0];
internalField uniform 0.1;
boundaryField { inlet { type fixedValue; value uniform 0.1; } outlet { type zeroGradient; } }
""")
    with open(os.path.join(d, "0", "U"), "w") as f:
        f.write(head("volVectorField", "U") + """
dimensions [0 1 -1 0 0 0 0];
internalField uniform (1 0.5 0.25);
boundaryField { inlet { type fixedValue; value uniform (1 0.5 0.25); } outlet { type fixedValue; value uniform (1 0.5 0.25); } }
""")


def run_foam(exe, case, env):
    r = subprocess.run([exe, "-case", case], capture_output=True, text=True, env=env)
    m = re.search(r"granflow-compare: cells (\d+) steps (\d+) seconds ([0-9.eE+-]+)", r.stdout)
    if r.returncode != 0 or not m:
        print(r.stdout[-3000:], r.stderr[-3000:])
        sys.exit(f"openfoam_compare: the OpenFOAM run in {case} failed")
    cells, steps, s = int(m.group(1)), int(m.group(2)), float(m.group(3))
    return cells * steps / s


def run_granflow(bench, n):
    r = subprocess.run([bench, "--n", str(n), "--natural"], capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout[-3000:], r.stderr[-3000:])
        sys.exit("openfoam_compare: bench_transport failed")
    nk = int(re.search(r"cells, (\d+) classes", r.stdout).group(1))
    rates = {}
    for key, label in (("upwind", r"step upwind/Euler\s"), ("vanLeer", r"step MUSCL/SSP-RK2\s")):
        m = re.search(r"natural \(lexicographic\)\s+" + label + r"\s*([0-9.]+)", r.stdout)
        rates[key] = float(m.group(1)) * 1e6 * nk  # class-cell updates per second
    return rates


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build/release", help="granflow build folder (holds perf/bench_transport)")
    ap.add_argument("--n", type=int, default=100, help="cells per side (100: 1 M cells)")
    ap.add_argument("--steps", type=int, default=20, help="OpenFOAM time steps per run")
    ap.add_argument("--repeat", type=int, default=2, help="rounds (granflow, OpenFOAM, granflow, ...)")
    ap.add_argument("--foam-src", default=os.environ.get("GRANFLOW_FOAM_SRC"), help="unpacked OpenFOAM source tree")
    ap.add_argument("--work", default=None, help="work folder (default: BUILD/openfoam_compare)")
    a = ap.parse_args()
    bench = os.path.join(a.build, "perf", "bench_transport")
    if not os.path.isfile(bench):
        sys.exit(f"openfoam_compare: {bench} not found: build granflow first")
    if not shutil.which("blockMesh"):
        skip("OpenFOAM is not installed (no blockMesh on PATH)",
             "Debian: apt-get install openfoam; the solver also needs the source once: apt-get source openfoam")
    env = foam_env()
    work = os.path.abspath(a.work or os.path.join(a.build, "openfoam_compare"))
    os.makedirs(work, exist_ok=True)
    exe = build_solver(a.foam_src, work)
    cases = {}
    for key, stages in (("upwind", 1), ("vanLeer", 2)):
        d = os.path.join(work, f"box{a.n}_{key}")
        write_case(d, a.n, a.steps, stages, key)
        if not os.path.isdir(os.path.join(d, "constant", "polyMesh")):
            r = subprocess.run(["blockMesh", "-case", d], capture_output=True, text=True, env=env)
            if r.returncode != 0:
                print(r.stdout[-3000:], r.stderr[-3000:])
                sys.exit("openfoam_compare: blockMesh failed")
        cases[key] = d
    best_g, best_f = {}, {}
    print(f"openfoam_compare: {a.n}^3 cells, {a.repeat} rounds; load average {os.getloadavg()[0]:.2f}")
    for rnd in range(a.repeat):
        g = run_granflow(bench, a.n)
        f = {k: run_foam(exe, d, env) for k, d in cases.items()}
        for k in cases:
            best_g[k] = max(best_g.get(k, 0), g[k])
            best_f[k] = max(best_f.get(k, 0), f[k])
        print(f"  round {rnd + 1}: " + ", ".join(f"{k} granflow/OpenFOAM {g[k] / f[k]:.2f}" for k in cases), flush=True)
    print(f"{'scheme':<28} {'granflow M/s':>13} {'OpenFOAM M/s':>13} {'ratio':>7}")
    names = {"upwind": "upwind / Euler", "vanLeer": "van Leer / SSP-RK2"}
    for k in cases:
        print(f"{names[k]:<28} {best_g[k] / 1e6:13.1f} {best_f[k] / 1e6:13.1f} {best_g[k] / best_f[k]:7.2f}")
    print("(granflow: class-cell updates/s of 5 classes; OpenFOAM: cell updates/s of one scalar; best of the rounds)")


if __name__ == "__main__":
    main()
