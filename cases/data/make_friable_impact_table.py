#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Generates cases/data/friable_impact_tests.csv: an ILLUSTRATIVE (synthetic) impact-test table
for a very friable material, in the form a rotating-disc degradation tester gives (90 deg single
particle impacts, one narrow feed class per test, product sieved into the case's five classes).

NOT MEASURED DATA. The products are generated from a Vogel & Peukert (2003) breakage
probability S = 1 - exp(-f_mat x (v^2/2 - x_w_min/x)) and a Vogel-Peukert fragment distribution
Q(y; x) = 1/2 (y/x)^q [1 + tanh((y - y_min)/y_min)], with two "repeat" tests per velocity and
class whose broken fraction differs by +/- SCATTER (deterministic, to mimic test-to-test scatter so
that the regression has a non-zero residual), rounded to 4 decimals. The parameters below were
chosen [est] so that the paper's conveyor (Christakis et al. §3.2) turns > 90 % of its mass into < 0.5 mm dust,
the behaviour the paper reports for its (unnamed) material; they describe no real material.

Usage: python3 make_friable_impact_table.py > friable_impact_tests.csv
"""
import math

EDGES_MM = [5.2, 3.9, 2.6, 1.3, 0.5, 0.0]
DIAMETERS_MM = [math.sqrt(EDGES_MM[i] * EDGES_MM[i + 1]) for i in range(4)] + [0.25]
VELOCITIES = [5.0, 7.5, 10.0, 12.5, 15.0, 20.0, 25.0, 30.0, 40.0]
F_MAT = 12.0       # kg/(J m) [est, very friable]
X_W_MIN = 0.004    # J m/kg   [est]
Q = 0.25           # fragment exponent [est: shatter-like, much mass to dust]
Y_MIN_MM = 0.05    # smallest fragment, mm [est]
SCATTER = 0.03     # relative +/- on the broken fraction between the two repeats


def selection(x_mm, v):
    x = x_mm * 1e-3
    w = 0.5 * v * v - X_W_MIN / x
    return 0.0 if w <= 0 else 1.0 - math.exp(-F_MAT * x * w)


def cumulative(y_mm, x_mm):
    if y_mm <= 0:
        return 0.0
    r = min(1.0, y_mm / x_mm)
    return 0.5 * r ** Q * (1.0 + math.tanh((y_mm - Y_MIN_MM) / Y_MIN_MM))


def product(j, v, factor):
    n = len(DIAMETERS_MM)
    s = min(1.0, selection(DIAMETERS_MM[j], v) * factor)
    out = [0.0] * n
    frag = 0.0
    for i in range(j + 1, n):
        b = cumulative(EDGES_MM[i], DIAMETERS_MM[j]) - cumulative(EDGES_MM[i + 1], DIAMETERS_MM[j])
        out[i] = round(s * b, 4)
        frag += out[i]
    out[j] = round(1.0 - frag, 4)
    # close the row exactly in decimal through the finest class
    out[n - 1] = round(1.0 - sum(out[:n - 1]), 4)
    return out


def main():
    n = len(DIAMETERS_MM)
    print(__doc__.strip().replace("\n", "\n# ").join(["# ", ""]))
    print("# columns: impact velocity (m/s); feed mass fractions by class; product mass fractions by class")
    print("# classes (mm): " + ", ".join(f"{EDGES_MM[i]}-{EDGES_MM[i+1]}" for i in range(n)))
    print("velocity," + ",".join(f"feed_{i}" for i in range(n)) + "," + ",".join(f"product_{i}" for i in range(n)))
    for v in VELOCITIES:
        for j in range(n - 1):
            for factor in (1.0 - SCATTER, 1.0 + SCATTER):
                feed = [0.0] * n
                feed[j] = 1.0
                p = product(j, v, factor)
                print(f"{v:g}," + ",".join(f"{f:g}" for f in feed) + "," + ",".join(f"{x:.4f}" for x in p))


if __name__ == "__main__":
    main()
