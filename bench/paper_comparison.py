#!/usr/bin/python3
"""The paper's Table VI and its 54-cluster findings next to SonoDEM's.

Usage: paper_comparison.py GAMMA02.h5 GAMMA20.h5

Reads two results of the `paper` example (gamma = 0.2 and 2.0 J/m2, e.g.
the main job's out/paper-gamma0.2.h5 and out/paper-gamma2.0.h5) and prints,
as Markdown:

1. Table VI: each valley and peak of the paper's cluster-23 dR/dt trace
   (Manoylov et al. 2017, Table VI, 0.12-0.25 ms) beside SonoDEM's
   valley-to-peak pair with the largest swing whose valley lies within
   +-2 us of the paper's valley (the result's own dr_dt_valley, dr_dt_peak,
   dr_dt_swing series of cluster 23), and when each gamma breaks there;
2. the cluster matrix: which of the 54 clusters break at each gamma, laid
   out as the grid (rows 1 cm apart from 1 cm below the tip, columns 0.5 cm
   apart from the axis), with the first breakup time per column.

The paper's numbers are typed in from its Table VI; nothing here is fitted.
"""
import json
import sys

import h5py
import numpy as np

# Manoylov et al. 2017, Table VI: valley (time ms, dR/dt m/s), peak (time ms,
# dR/dt m/s), p - v (m/s).
PAPER_TABLE_VI = [
    ("v1", 0.123, 0.57, "p1", 0.125, 2.2, 1.53),
    ("v2", 0.127, -2.32, "p2", 0.128, 0.53, 2.85),
    ("v3", 0.142, -2.29, "p3", 0.144, 1.42, 3.71),
    ("v4", 0.149, -0.5, "p4", 0.152, 3.68, 4.18),
    ("v5", 0.181, -2.13, "p5", 0.183, 4.52, 6.65),
    ("v6", 0.188, 1.71, "p6", 0.190, 3.60, 1.89),
    ("v7", 0.232, -5.57, "p7", 0.234, 10.96, 16.53),
    ("v8", 0.235, -17.4, "p8", 0.237, 1.33, 18.73),
]
# What the paper says of cluster 23 (Section IV B, Fig. 8 and 9).
PAPER_BREAKUP = {0.2: "at p3 (0.144 ms, after surviving p1 and p2)", 2.0: "at p8 (0.237 ms)"}
WINDOW_US = 2.0


def series(f, group, name):
    g = f[f"observables/{group}/{name}"]
    return np.asarray(g["time"]), np.asarray(g["value"])


def breakup_time(f, group):
    t, n = series(f, group, "subclusters")
    later = np.nonzero(n > n[0])[0]
    return t[later[0]] if later.size else None


def scene_of(f):
    return json.loads(f["parameters/scene"][()])


def table_vi(f02, f20):
    tv, v = series(f02, "cluster_0023", "dr_dt_valley")
    tp, p = series(f02, "cluster_0023", "dr_dt_peak")
    _, s = series(f02, "cluster_0023", "dr_dt_swing")
    print("| paper valley | t (ms) | dR/dt (m/s) | peak | t (ms) | dR/dt (m/s) | swing (m/s) "
          "| SonoDEM: largest swing with its valley within 2 us: valley t (ms), dR/dt | peak t (ms), dR/dt | swing (m/s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name_v, t_v, val_v, name_p, t_p, val_p, swing in PAPER_TABLE_VI:
        near = np.nonzero(np.abs(tv * 1e3 - t_v) <= WINDOW_US * 1e-3)[0]
        if near.size:
            k = near[np.argmax(s[near])]
            ours = f"{tv[k] * 1e3:.4f}, {v[k]:.2f} | {tp[k] * 1e3:.4f}, {p[k]:.2f} | {s[k]:.2f}"
        else:
            ours = "none | | "
        print(f"| {name_v} | {t_v:.3f} | {val_v:.2f} | {name_p} | {t_p:.3f} | {val_p:.2f} | {swing:.2f} | {ours} |")
    release = scene_of(f02).get("particles", {}).get("release_time_s", 0.0)
    inside = tv >= release
    big = s[inside]
    print()
    if big.size:
        print(f"SonoDEM's trace at cluster 23 from the release ({release * 1e3:g} ms) to the end: {big.size} "
              f"valley-to-peak pairs, {np.count_nonzero(big > 1.0)} of them above 1 m/s, the largest {big.max():.2f} m/s "
              f"at {tv[inside][np.argmax(big)] * 1e3:.4f} ms; median rise {np.median((tp - tv)[inside]) * 1e6:.2f} us "
              f"(the paper's: 1-3 us).")
    else:
        print(f"SonoDEM's trace at cluster 23 has no valley-to-peak pair from the release ({release * 1e3:g} ms) on.")
    print()
    for gamma, f in ((0.2, f02), (2.0, f20)):
        t = breakup_time(f, "cluster_0023")
        ours = f"breaks at {t * 1e3:.4f} ms" if t is not None else "holds to the end"
        print(f"- gamma = {gamma:g} J/m2: cluster 23 {ours} in SonoDEM; in the paper it breaks {PAPER_BREAKUP[gamma]}.")


def matrix(f02, f20):
    scene = scene_of(f02)
    grid = scene["clusters"]["grid"]
    rows, cols = grid["rows"], grid["columns"]
    x0, y0 = grid.get("first_column_x_m", 0.0), grid.get("first_row_y_m", 0.0)
    dx, dy = grid["column_spacing_m"], grid["row_spacing_m"]
    print()
    print("Cluster matrix (B broken at the end, . intact; rows from 1 cm below the tip down, columns from the axis out):")
    print()
    header = " ".join(f"{(x0 + c * dx) * 100:4.1f}" for c in range(cols))
    print("```")
    for gamma, f in ((0.2, f02), (2.0, f20)):
        print(f"gamma = {gamma:g} J/m2      x (cm): {header}")
        broken = 0
        for r in range(rows):
            marks = []
            for c in range(cols):
                group = f"cluster_{r * cols + c + 1:04d}"
                _, n = series(f, group, "subclusters")
                b = n[-1] > n[0]
                broken += b
                marks.append("   B" if b else "   .")
            print(f"  y = {(y0 - r * dy) * 100:5.1f} cm            " + " ".join(marks))
        print(f"  {broken} of {rows * cols} broken")
        print()
    print("```")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with h5py.File(sys.argv[1], "r") as f02, h5py.File(sys.argv[2], "r") as f20:
        for f, gamma in ((f02, 0.2), (f20, 2.0)):
            got = scene_of(f)["particles"]["surface_energy_j_m2"]
            if abs(got - gamma) > 1e-12:
                sys.exit(f"{f.filename}: gamma is {got}, expected {gamma} (order: gamma 0.2 first, then 2.0)")
        table_vi(f02, f20)
        matrix(f02, f20)


if __name__ == "__main__":
    main()
