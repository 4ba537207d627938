#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The process-chain report (cases/make_report.py), end to end: runs the chain with its figures,
then checks report.html against the run's summary.json (every paper-table row's value, unit and
status mark, recomputed here from the summary by the tolerance the row states), that no Python
dict/list repr or long unrounded number appears, that every image and link is local and exists,
and renders the page in headless Chromium at 1200 px and at a phone's 390 px to PNGs that must
be non-blank and of a plausible size.

Usage: test_report.py GRANFLOW_BINARY CASES_DIR      (ctest: Report.ProcessChain, label regression)
       test_report.py --existing CHAIN_OUT_DIR       (the page checks only, on a chain already run)
"""
import html.parser
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


class Page(html.parser.HTMLParser):
    """Tables (rows of cell texts, by table class), and every src/href."""

    def __init__(self):
        super().__init__()
        self.tables, self.refs = [], []
        self._table = self._row = self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag in ("img", "a", "link", "script"):
            for k in ("src", "href"):
                if k in a:
                    self.refs.append(a[k])
        if tag == "table":
            self._table = (a.get("class", ""), [])
        elif tag == "tr" and self._table is not None:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self._table[1].append(self._row)
            self._row = None
        elif tag == "table" and self._table is not None:
            self.tables.append(self._table)
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def first_number(text):
    """The first number in a cell, reading '×10^N' (rendered as '×10N' once tags are dropped)."""
    m = re.search(r"-?\d+(?:\.\d+)?(?:×10-?\d+)?", text.replace("−", "-"))
    if not m:
        return None
    s = m.group(0)
    if "×10" in s:
        mant, exp = s.split("×10")
        return float(mant) * 10 ** int(exp)
    return float(s)


def close_to_shown(shown, value, digits=3):
    """`shown` is `value` rounded to `digits` significant figures."""
    if shown is None or value is None:
        return False
    if value == 0:
        return shown == 0
    step = 10 ** (math.floor(math.log10(abs(value))) - digits + 1)
    return abs(shown - value) <= 0.51 * step


def paper_rows(page):
    rows = {}
    for cls, t in page.tables:
        if "paper" in cls:
            for r in t[1:]:
                rows[r[0]] = r
    return rows


def status(row):
    return "pass" if "✔" in row[4] else "fail" if "✘" in row[4] else "input" if "=" in row[4] else "?"


def check_report(out):
    top = json.load(open(os.path.join(out, "summary.json")))
    b, c, g = (top["stages"][k] for k in ("bin", "conveyor", "bag"))
    text = open(os.path.join(out, "report.html"), encoding="utf-8").read()
    page = Page()
    page.feed(text)
    rows = paper_rows(page)

    # No Python reprs, raw or escaped, and no long unrounded numbers.
    for bad in ("{'", "['", "{&#x27;", "[&#x27;", "{&#39;", "[&#39;", "{&quot;", "[&quot;"):
        check(bad not in text, f"a Python repr ({bad!r}) appears in the report")
    long_numbers = re.findall(r"\d\.\d{7,}", re.sub(r"<[^>]+>", " ", text))
    check(not long_numbers, f"unrounded numbers in the report: {long_numbers[:3]}")

    # Bin rows, recomputed from the summary.
    t = b["discharge_time_s"]
    r = rows.get("Discharge time")
    check(r is not None, "no 'Discharge time' row")
    if r:
        check(r[2].endswith(" s") and close_to_shown(first_number(r[2]), t), f"discharge time shown as {r[2]!r}, summary {t}")
        check(status(r) == ("pass" if abs(t - 60) <= 6 else "fail"), f"discharge time status {r[4]!r} for {t} s")
    r = rows.get("Channel reaches the top surface")
    check(r is not None, "no breakthrough row")
    if r:
        share = b["channel_breakthrough_time_s"] / t
        check(status(r) == ("pass" if share < 0.1 else "fail"), f"breakthrough status {r[4]!r} for {share}")
    r = rows.get("Final stagnant region's surface angle")
    check(r is not None, "no stagnant angle row")
    if r:
        check("°" in r[2] and close_to_shown(first_number(r[2]), b["stagnant_angle_deg"]), f"angle shown as {r[2]!r}")
    r = rows.get("Stagnant volume")
    check(r is not None, "no stagnant volume row")
    if r:
        v, cone = b["stagnant_volume_m3"], b["repose_cone_volume_m3"]
        check(" L" in r[2] and close_to_shown(first_number(r[2]), 1000 * v), f"stagnant volume shown as {r[2]!r}")
        check(status(r) == ("pass" if abs(v / cone - 1) <= 0.05 else "fail"), f"stagnant volume status {r[4]!r}")
    fine = "fine"
    r = rows.get(f"Outlet {fine} fraction over the discharge")
    check(r is not None, "no outlet trend row")
    if r:
        e, l = b["early_stage_outlet_mass_fraction_by_class"][fine], b["late_stage_outlet_mass_fraction_by_class"][fine]
        nums = [float(x) for x in re.findall(r"(\d+(?:\.\d+)?) % in the (?:first|last)", r[2])]
        check(len(nums) == 2 and close_to_shown(nums[0], 100 * e) and close_to_shown(nums[1], 100 * l),
              f"outlet trend shown as {r[2]!r} for {e}, {l}")
        check(status(r) == ("pass" if e - l >= 0.05 else "fail"), f"outlet trend status {r[4]!r}")
    r = rows.get("Late-stage outlet composition")
    check(r is not None, "no late-stage row")
    if r:
        coarse = b["late_stage_outlet_mass_fraction_by_class"]["coarse"]
        check(status(r) == ("pass" if abs(coarse - 0.7) <= 0.07 else "fail"), f"late-stage status {r[4]!r}")
        check("[1]" in r[1] and "[1] The paper's numbers disagree" in re.sub(r"<[^>]+>", "", text),
              "the late-stage row has no footnote with the fines budget")

    # Conveyor.
    r = rows.get("Dust (< 0.5 mm) at the outlet")
    check(r is not None, "no dust row")
    if r:
        d = c["dust_fraction_outlet"]
        check(r[2].endswith("%") and close_to_shown(first_number(r[2]), 100 * d), f"dust shown as {r[2]!r} for {d}")
        check(status(r) == ("pass" if d > 0.9 else "fail"), f"dust status {r[4]!r}")
    r = rows.get("Particles after the bends")
    check(r is not None, "no particle velocity row")
    if r:
        check(status(r) == ("pass" if c["max_particle_to_air_velocity_ratio"] < 1 else "fail"), "velocity ratio status")

    # Bag.
    r = rows.get("Hardest cake")
    check(r is not None, "no hardest-cake row")
    if r:
        check("kPa" in r[2] and close_to_shown(first_number(r[2]), g["max_caking_strength_pa"] / 1000),
              f"caking strength shown as {r[2]!r}")
        x = g["max_caking_strength_position_m"]
        check(" cm " in r[2] and re.search(r"at (\d+(?:\.\d+)?) cm", r[2]) is not None and
              close_to_shown(float(re.search(r"at (\d+(?:\.\d+)?) cm", r[2]).group(1)), 100 * x),
              f"cake position shown as {r[2]!r} for {x} m")
        import yaml
        length = yaml.safe_load(open(os.path.join(out, "bag", "case.resolved.yaml")))["geometry"]["length_m"]
        check(status(r) == ("pass" if x <= 0.1 * length else "fail"), f"hardest cake status {r[4]!r}")
    check(all(status(r) in ("pass", "fail", "input") for r in rows.values()), "a row without a status mark")
    check(len(rows) >= 12, f"only {len(rows)} paper-table rows")

    # Per-class tables carry class names and sizes.
    plain = re.sub(r"<[^>]+>", " ", text)
    for needle in ("2.60 mm", "5.20 mm", "dust < 0.5 mm", "3.90–5.20 mm"):
        check(html.escape(needle) in text or needle in plain, f"'{needle}' missing from the class tables")

    # Run facts: backend, stage wall times, links to each stage's files.
    check(top["backend"] in plain and "threads" in plain, "run facts lack the backend and threads")
    for key in ("bin", "conveyor", "bag"):
        for f in ("summary.json", "case.resolved.yaml"):
            check(f"{key}/{f}" in page.refs, f"no link to {key}/{f}")
    check("bin/fields.xdmf" in page.refs, "no link to the bin's fields.xdmf")

    # Self-contained: every reference is relative and exists.
    for ref in page.refs:
        check(not re.match(r"^[a-z]+:", ref) and not ref.startswith("//"), f"non-local reference {ref}")
        check(os.path.exists(os.path.join(out, ref)), f"reference {ref} does not exist")
    imgs = [r for r in page.refs if r.endswith(".png")]
    for fig in ("bin/figures/snapshots.png", "bin/figures/outlet_composition.png", "conveyor/figures/psd_after_bends.png",
                "conveyor/figures/velocities.png", "conveyor/figures/pressure.png", "bag/figures/bag_profiles.png"):
        check(fig in imgs, f"figure {fig} not in the report")
    check(text.count("<figcaption>") >= len(imgs), "a figure without a caption")


def render(out, width, height, png):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    check(exe is not None, "chromium is not installed (Debian package chromium, .ci/install-deps.sh)")
    if exe is None:
        return
    prof = tempfile.mkdtemp(prefix="granflow-chromium-")
    try:
        subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        "--hide-scrollbars", f"--user-data-dir={prof}", f"--window-size={width},{height}",
                        f"--screenshot={png}", "file://" + os.path.join(out, "report.html")],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=180, check=False)
    finally:
        shutil.rmtree(prof, ignore_errors=True)
    check(os.path.exists(png), f"chromium wrote no screenshot at {width} px")
    if not os.path.exists(png):
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mi
    im = mi.imread(png)
    check(im.shape[1] == width and im.shape[0] == height, f"screenshot is {im.shape[1]}x{im.shape[0]}, not {width}x{height}")
    check(os.path.getsize(png) > 20000, f"screenshot at {width} px is only {os.path.getsize(png)} bytes")
    grey = im[..., :3].mean(axis=2)
    check(float(grey.std()) > 0.05, f"screenshot at {width} px looks blank (std {float(grey.std()):.3f})")
    # Text and figures reach the right-hand part of the page at 1200 px (the layout uses the width).
    check(float(grey[:, width // 2:].std()) > 0.02, f"the right half of the {width} px page is empty")


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--existing":  # check a chain folder already run (development)
        check_report(sys.argv[2])
        print(f"{len(failures)} check(s) failed" if failures else "report checks passed")
        return 1 if failures else 0
    binary, cases = sys.argv[1], sys.argv[2]
    d = tempfile.mkdtemp(prefix="granflow-report-test-")
    try:
        out = os.path.join(d, "out")
        p = subprocess.run([binary, "run", os.path.join(cases, "process_chain.yaml"), "--out", out, "--quiet"],
                           capture_output=True, text=True, timeout=900)
        check(p.returncode == 0, f"the chain failed (exit {p.returncode}):\n{p.stdout}\n{p.stderr}")
        check("figure script failed" not in p.stdout + p.stderr, "a figure script failed:\n" + p.stdout + p.stderr)
        if p.returncode == 0:
            check_report(out)
            render(out, 1200, 3000, os.path.join(d, "report_1200.png"))
            render(out, 390, 2400, os.path.join(d, "report_390.png"))
    finally:
        shutil.rmtree(d, ignore_errors=True)
    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    print("report checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
