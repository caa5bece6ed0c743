#!/usr/bin/python3
"""Writes one benchmark case for bench/compare_lammps.sh: the same adhesive
cluster(s) as a SonoDEM scene (explicit particles) and as a LAMMPS data file
for bench/lammps/cluster55.lmp.in.

The particle positions are SonoDEM's own: frame 0 of
/particles/cluster_0001/position/value of a run of the example scene `pulse`
without fluid (a 55-particle FCC cluster, centre + 4 shells, neighbours at the
zero-load JKR overlap delta0 = a0^2 / (3 R*)). The velocities are drawn here
(seeded), isotropic Gaussian with the given rms speed, with the cluster's
mean velocity removed so it does not drift; no spin. --copies N places N
copies of the cluster on a compact cubic lattice (--spacing apart, far more
than the distance a particle travels in the run, so the copies never
interact), each with its own velocities.

Both codes get the same time step, 0.1 T_R with
T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu))
(docs/physics.md section 4), and the same step count. The SonoDEM end time is
steps * dt exactly (its loop stops at t >= end - dt/2).

Usage:
  make_lammps_input.py --positions RUN.h5 --out-dir DIR --name NAME \
      --steps N [--speed 0.5] [--seed 1] [--copies 1] [--spacing 2e-4]
Writes DIR/NAME.data, DIR/NAME.scene.json and DIR/NAME.vars (shell
variables: DT, STEPS, END_TIME, N_PARTICLES, ...).
"""
import argparse
import json
import math
import os
import sys

import h5py
import numpy as np

# The example scene `pulse` (docs/physics.md section 1): R_p, E, nu, rho, eta, gamma.
RADIUS = 5e-6
YOUNG = 450e9
POISSON = 0.185
DENSITY = 2600.0
FRICTION = 0.3
GAMMA = 0.2          # surface energy of EACH surface [J/m2]; w = 2 gamma
TIME_STEP_FRACTION = 0.1
SKIN_FRACTION = 0.2  # SonoDEM's default neighbour skin, 0.2 R


def rayleigh_time(radius, young, poisson, density):
    shear = young / (2.0 * (1.0 + poisson))
    return math.pi * radius * math.sqrt(density / shear) / (0.1631 * poisson + 0.8766)


def lattice_offsets(copies, spacing):
    side = max(1, math.ceil(round(copies ** (1.0 / 3.0), 9)))
    out = []
    for k in range(copies):
        i, j, l = k % side, (k // side) % side, k // (side * side)
        out.append(np.array([i, j, l], dtype=float) * spacing)
    out = np.array(out)
    return out - out.mean(axis=0)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--positions", required=True, help="SonoDEM result file with frame 0 of cluster_0001")
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--name", required=True)
    ap.add_argument("--steps", type=int, required=True)
    ap.add_argument("--speed", type=float, default=0.5, help="rms particle speed [m/s]")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--copies", type=int, default=1)
    ap.add_argument("--spacing", type=float, default=2e-4, help="lattice spacing of the copies [m]")
    args = ap.parse_args()

    with h5py.File(args.positions, "r") as f:
        local = np.array(f["/particles/cluster_0001/position/value"][0], dtype=np.float64)
    local = local - local.mean(axis=0)
    n_local = len(local)

    rng = np.random.default_rng(args.seed)
    offsets = lattice_offsets(args.copies, args.spacing)
    positions, velocities = [], []
    for off in offsets:
        v = rng.normal(0.0, args.speed / math.sqrt(3.0), size=(n_local, 3))
        v -= v.mean(axis=0)
        positions.append(local + off)
        velocities.append(v)
    x = np.concatenate(positions)
    v = np.concatenate(velocities)
    n = len(x)

    dt = TIME_STEP_FRACTION * rayleigh_time(RADIUS, YOUNG, POISSON, DENSITY)
    end_time = args.steps * dt
    travel = float(np.linalg.norm(v, axis=1).max()) * end_time
    extent = float(np.linalg.norm(local, axis=1).max()) + RADIUS
    if args.copies > 1 and args.spacing < 2 * extent + 2 * travel + 4 * RADIUS:
        sys.exit(f"--spacing {args.spacing} too small: copies could touch (need > {2 * extent + 2 * travel + 4 * RADIUS:.3g} m)")

    os.makedirs(args.out_dir, exist_ok=True)
    base = os.path.join(args.out_dir, args.name)

    # LAMMPS data file, atom_style sphere: id type diameter density x y z.
    margin = extent + travel + 10 * RADIUS
    lo, hi = x.min(axis=0) - margin, x.max(axis=0) + margin
    with open(base + ".data", "w") as f:
        f.write(f"SonoDEM benchmark {args.name}: {args.copies} x {n_local}-particle FCC cluster, "
                f"seed {args.seed}, rms speed {args.speed} m/s\n\n")
        f.write(f"{n} atoms\n1 atom types\n\n")
        for k, ax in enumerate("xyz"):
            f.write(f"{lo[k]:.17g} {hi[k]:.17g} {ax}lo {ax}hi\n")
        f.write("\nAtoms # sphere\n\n")
        for k in range(n):
            f.write(f"{k + 1} 1 {2 * RADIUS:.17g} {DENSITY:.17g} {x[k, 0]:.17g} {x[k, 1]:.17g} {x[k, 2]:.17g}\n")
        f.write("\nVelocities\n\n")
        for k in range(n):
            f.write(f"{k + 1} {v[k, 0]:.17g} {v[k, 1]:.17g} {v[k, 2]:.17g} 0 0 0\n")

    # The same particles as a SonoDEM scene: contacts only (no fluid, no pulse,
    # no bubble), snapshots at the start and the end for the physics check.
    scene = {
        "name": f"bench-{args.name}",
        "description": f"LAMMPS comparison: {args.copies} x {n_local} particles (FCC cluster from `pulse`), "
                       f"random velocities (rms {args.speed} m/s, seed {args.seed}), contacts only, "
                       f"{args.steps} steps",
        "end_time_s": end_time,
        "effects": {
            "bubbles": "off",
            "dem": "on",
            "normal_contact": "jkr",
            "tangential_contact": "thornton_yin",
            "fluid_forces": [],
        },
        "particles": {
            "radius_m": RADIUS,
            "youngs_modulus_pa": YOUNG,
            "poisson_ratio": POISSON,
            "density_kg_m3": DENSITY,
            "friction_coefficient": FRICTION,
            "surface_energy_j_m2": GAMMA,
            "explicit_particles": [
                {"position_m": {"x": float(x[k, 0]), "y": float(x[k, 1]), "z": float(x[k, 2])},
                 "velocity_m_s": {"x": float(v[k, 0]), "y": float(v[k, 1]), "z": float(v[k, 2])}}
                for k in range(n)
            ],
        },
        "numerics": {"dem": {"time_step_fraction": TIME_STEP_FRACTION, "skin_fraction": SKIN_FRACTION,
                             "normal_damping_ratio": 0}},
        "outputs": {"snapshot_times_s": [0, end_time]},
    }
    with open(base + ".scene.json", "w") as f:
        json.dump(scene, f, indent=1)

    with open(base + ".vars", "w") as f:
        f.write(f"DT={dt!r}\nSTEPS={args.steps}\nEND_TIME={end_time!r}\nN_PARTICLES={n}\n"
                f"COPIES={args.copies}\nSKIN={SKIN_FRACTION * RADIUS!r}\nYOUNG={YOUNG!r}\n"
                f"POISSON={POISSON!r}\nGAMMA={GAMMA!r}\nFRICTION={FRICTION!r}\n")
    print(f"{args.name}: {n} particles, dt = {dt:.6e} s, {args.steps} steps, end = {end_time:.6e} s")


if __name__ == "__main__":
    main()
