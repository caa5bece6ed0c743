#!/usr/bin/python3
"""Runs `sonodem-study accuracy --quick` and checks what it measured.

Usage: check_study_accuracy.py SONODEM_STUDY [OUT_DIR]

Without OUT_DIR a temporary directory is used and removed when every check
passes (kept, and named, when one fails). The checks can fail: each knob's
CSV must exist with the study's columns, every PNG must be a PNG, and the
convergence the study measures must be what the numerics promise:

- acoustic grid: the errors fall with h on the crucible mode and on the
  1-D standing wave; the order-6 stencil's observed order (RK4, spatial
  error alone) is 6 +- 0.3 (the band of tests/physics/test_acoustic_solver
  .cpp; measured 5.96), the production scheme's 2 +- 0.3 (measured 2.01);
- stencil order: at a fixed grid the spatial error falls by 10x or more
  from order 2 to 4 and from 4 to 6 (measured 80x and 60x);
- Courant fraction: the error falls with the step, order 2 +- 0.2 in dt
  (leapfrog; measured 2.00);
- bubble tolerance: the error never grows as the tolerance tightens (5%
  slack for rounding) and the tightest measured is at least 10x below the
  loosest on every case;
- DEM step: the Hertz contact-time error falls with every halving of the
  step and its observed order is 2 +- 0.3 (velocity Verlet; measured 2.00);
- every row of every knob has a finite positive wall time, every case a
  baseline with speed-up 1, and no run failed;
- the outcome knobs (the `paper` example cut to 3 positions and 10 us):
  a broken-or-not row per setting and gamma, its error a fraction of the
  clusters, and the per-cluster CSV with a row per cluster, setting and
  gamma;
- the quick study takes under 120 s (CI's budget; it takes ~20 s on the
  project's 2 shared cores).
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

KNOBS = ["acoustic_grid", "stencil_order", "courant_fraction", "bubble_tolerance", "bubble_model",
         "dem_time_step", "contact_law", "probe_sampling", "coupled", "outcome_grid", "outcome_courant",
         "outcome_bubble_model", "outcome_dem_step", "calibration"]
COLUMNS = ["knob", "case", "value", "value_number", "value_unit", "error", "error_metric", "reference", "wall_s",
           "speedup", "observed_order", "baseline", "is_reference", "pareto", "note"]

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
    return condition


def number(text):
    return float(text) if text not in ("", None) else math.nan


def read_csv(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [dict(zip(header, r)) for r in reader]
    return header, rows


def cases(rows, prefix):
    """Rows of the case whose name starts with prefix, in file order (coarse to fine)."""
    return [r for r in rows if r["case"].startswith(prefix)]


def errors(rows):
    return [number(r["error"]) for r in rows]


def falling(values, slack=1.0):
    return all(b < a * slack for a, b in zip(values, values[1:]))


def baseline_order(rows):
    for r in rows:
        if r["baseline"] == "1":
            return number(r["observed_order"])
    return math.nan


def measured(rows):
    """Rows that are not the reference run."""
    return [r for r in rows if r["is_reference"] != "1"]


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    study = sys.argv[1]
    keep = len(sys.argv) > 2
    out = sys.argv[2] if keep else tempfile.mkdtemp(prefix="sonodem-study-")
    proc = subprocess.run([study, "-o", "json", "accuracy", "--quick", "--out", out],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if not check(proc.returncode == 0, f"study exited {proc.returncode}: {proc.stderr[-2000:]}"):
        print("\n".join(failures))
        print(f"output kept in {out}")
        return 1
    summary = json.loads(proc.stdout)
    check(summary["quick"] is True, "the summary does not say quick")
    check(summary["failed"] == [], f"failed knobs: {summary['failed']}")
    check(summary["wall_s"] < 120, f"the quick study took {summary['wall_s']:.1f} s (budget 120 s)")

    knob_rows = {}
    for knob in KNOBS:
        path = os.path.join(out, knob + ".csv")
        if not check(os.path.exists(path), f"{path} missing"):
            continue
        header, rows = read_csv(path)
        check(header == COLUMNS, f"{knob}.csv columns {header}")
        check(len(rows) > 0, f"{knob}.csv has no rows")
        knob_rows[knob] = rows
        for r in rows:
            check(r["knob"] == knob, f"{knob}.csv holds a row of {r['knob']}")
            check(not r["note"].startswith("failed"), f"{knob} / {r['case']} / {r['value']}: {r['note']}")
            wall = number(r["wall_s"])
            check(math.isfinite(wall) and wall > 0, f"{knob} / {r['case']} / {r['value']}: wall time {r['wall_s']}")
        for case in dict.fromkeys(r["case"] for r in rows):
            base = [r for r in rows if r["case"] == case and r["baseline"] == "1"]
            if knob != "calibration":
                check(len(base) == 1 and abs(number(base[0]["speedup"]) - 1) < 1e-9,
                      f"{knob} / {case}: needs one baseline with speed-up 1")
        if knob != "calibration":
            png = os.path.join(out, knob + ".png")
            if check(os.path.exists(png), f"{png} missing"):
                with open(png, "rb") as f:
                    check(f.read(8) == b"\x89PNG\r\n\x1a\n", f"{png} is not a PNG")
    combined = os.path.join(out, "study_accuracy.csv")
    if check(os.path.exists(combined), "study_accuracy.csv missing"):
        header, rows = read_csv(combined)
        check(header == COLUMNS, f"study_accuracy.csv columns {header}")
        check(set(r["knob"] for r in rows) == set(KNOBS), "study_accuracy.csv lacks knobs")
    check(os.path.exists(os.path.join(out, "study_accuracy.txt")), "study_accuracy.txt missing")

    if "acoustic_grid" in knob_rows:
        rows = knob_rows["acoustic_grid"]
        mode = cases(rows, "crucible mode (1,1)")
        check(len(mode) >= 3 and falling(errors(mode)), f"crucible mode error does not fall with h: {errors(mode)}")
        order = baseline_order(mode)
        check(abs(order - 2) <= 0.3, f"crucible mode (production numerics) order {order}, expected 2 +- 0.3")
        column = cases(rows, "1-D standing wave: order 6, RK4")
        check(len(column) >= 3 and falling(errors(column)), f"standing-wave error does not fall: {errors(column)}")
        order = baseline_order(column)
        check(abs(order - 6) <= 0.3, f"order-6 stencil observed order {order}, expected 6 +- 0.3")
    if "stencil_order" in knob_rows:
        column = cases(knob_rows["stencil_order"], "1-D standing wave, 24 cells, RK4")
        e = errors(column)
        check(len(e) == 3 and e[1] < e[0] / 10 and e[2] < e[1] / 10, f"spatial error by order 2, 4, 6: {e}")
    if "courant_fraction" in knob_rows:
        rows = knob_rows["courant_fraction"]
        check(falling(errors(rows)), f"the Courant-fraction error does not fall with the step: {errors(rows)}")
        order = baseline_order(rows)
        check(abs(order - 2) <= 0.2, f"leapfrog observed order in dt {order}, expected 2 +- 0.2")
    if "bubble_tolerance" in knob_rows:
        rows = knob_rows["bubble_tolerance"]
        for case in dict.fromkeys(r["case"] for r in rows):
            e = errors(measured([r for r in rows if r["case"] == case]))
            check(falling(e, 1.05), f"bubble tolerance / {case}: error grows as the tolerance tightens: {e}")
            check(e[-1] < 0.1 * e[0], f"bubble tolerance / {case}: tightest {e[-1]} not 10x below loosest {e[0]}")
    if "dem_time_step" in knob_rows:
        hertz = cases(knob_rows["dem_time_step"], "Hertz impact")
        fractions = [number(r["value_number"]) for r in hertz]
        halvings = [r for r, f in zip(hertz, fractions) if f in (0.4, 0.2, 0.1, 0.05, 0.025, 0.0125, 0.00625)]
        check(len(halvings) >= 3 and falling(errors(halvings)),
              f"Hertz impact error does not fall with the step: {errors(halvings)}")
        order = baseline_order(hertz)
        check(abs(order - 2) <= 0.3, f"Hertz impact observed order {order}, expected 2 +- 0.3")
        clusters = [r for r in knob_rows["dem_time_step"] if r["case"].startswith("55-particle cluster")]
        check(len(clusters) >= 6, "the DEM knob lacks the cluster cases")
    # The outcome knobs: per gamma, each part of the outcome has a row per
    # setting, the broken-or-not error is a fraction of the clusters, the
    # reference differs from itself nowhere, and the per-cluster CSV has a
    # row per cluster, setting and gamma (the quick scene's 3 clusters).
    for knob, settings in (("outcome_grid", 3), ("outcome_courant", 2), ("outcome_bubble_model", 2),
                           ("outcome_dem_step", 3)):
        if knob not in knob_rows:
            continue
        for gamma in ("0.2", "2"):
            broken = [r for r in knob_rows[knob] if r["case"] == f"gamma {gamma}: which clusters break"]
            check(len(broken) == settings, f"{knob}: {len(broken)} broken-or-not rows for gamma {gamma}")
            for r in broken:
                e = number(r["error"])
                check(r["is_reference"] == "1" or 0 <= e <= 1, f"{knob} / {r['value']}: error {r['error']}")
        path = os.path.join(out, knob + "_clusters.csv")
        if check(os.path.exists(path), f"{path} missing"):
            header, rows = read_csv(path)
            check(header[:3] == ["gamma_j_m2", "setting", "cluster"], f"{knob}_clusters.csv columns {header}")
            check(len(rows) == 2 * settings * 3, f"{knob}_clusters.csv has {len(rows)} rows, not {2 * settings * 3}")
            check(all(r["broken"] in ("0", "1") for r in rows), f"{knob}_clusters.csv: broken is not 0 or 1")
    if "calibration" in knob_rows:
        for r in knob_rows["calibration"]:
            check(math.isfinite(number(r["error"])), f"calibration / {r['value']}: no prediction error")

    if failures:
        print("FAILED:\n  " + "\n  ".join(failures))
        print(f"output kept in {out}")
        return 1
    print(f"study accuracy --quick: {sum(len(v) for v in knob_rows.values())} rows over {len(knob_rows)} knobs, "
          f"{summary['wall_s']:.1f} s; all checks passed")
    if not keep:
        shutil.rmtree(out, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
