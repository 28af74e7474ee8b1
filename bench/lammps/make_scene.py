#!/usr/bin/python3
"""The paper's triplet scene (docs/scene.md) as LAMMPS input data, for bench/vs_lammps.sh.

    /usr/bin/python3 bench/lammps/make_scene.py [--seed N] [--out DIR]

Writes into DIR (default: the current folder):
  data.triplets   atom_style sphere data: 3000 triplets, one per 0.8 um cell of the 8 x 8 x 24 um
                  box, orientation uniform on SO(3), at rest; a Molecules section (one molecule per
                  triplet) read through `fix property/atom mol`
  bodies.txt      the `fix rigid/small ... infile` of the same bodies: mass, centre of mass and
                  inertia tensor (box frame) of the union of each triplet's spheres
  massprops.txt   the union's mass properties, printed too

Mass properties: the union counts each large-small overlap (a lens) once, so it is three spheres
less two lenses; the lens is integrated in closed form as discs along its axis (the integrands
are polynomials). LAMMPS would otherwise take the sum of three full spheres (5 % too heavy).
The atoms' own masses are set so that they sum to the union's mass and their centroid is its
centre of mass: `fix gravity` on the atoms then gives M g through the centre, without a torque.
Needs numpy.
"""
import argparse
import math
import os

import numpy as np
from numpy.polynomial import Polynomial as P

A, B = 0.1e-6, 0.2e-6           # small and large radius [m]
D = 0.75 * (A + B)              # bond length [m]
THETA = 2.0 * math.pi / 3.0     # bond angle [rad]
RHO = 1672.91                   # density [kg/m^3]
BOX = np.array([8e-6, 8e-6, 24e-6])  # the walls: 0 and BOX on each axis [m]
CELL = 2.0 * (B + 2.0 * A)      # one triplet per cubic cell of this edge [m]
MARGIN = 0.2e-6                 # LAMMPS's box reaches this far beyond the walls [m]

# Body frame as grains' shapes::sigma2v_triplet: large sphere at the origin, the small ones in the
# x-y plane, symmetric about +x.
CENTRES = np.array([[0.0, 0.0, 0.0],
                    [D * math.cos(THETA / 2), D * math.sin(THETA / 2), 0.0],
                    [D * math.cos(THETA / 2), -D * math.sin(THETA / 2), 0.0]])
RADII = np.array([B, A, A])


def lens_moments():
    """Volume, first axial moment, second axial moment and second transverse moment (about one
    transverse axis through the large centre) of one large-small lens, s along the bond from the
    large centre: the small sphere's cap for s in [d - a, s0], the large one's for [s0, b]."""
    s0 = (D * D + B * B - A * A) / (2.0 * D)
    pieces = [(A * A - P([-D, 1.0]) ** 2, D - A, s0), (B * B - P([0.0, 1.0]) ** 2, s0, B)]
    s = P([0.0, 1.0])
    total = np.zeros(4)
    for rho2, lo, hi in pieces:
        for k, f in enumerate((rho2, s * rho2, s * s * rho2, rho2 * rho2 / 4.0)):
            g = (math.pi * f).integ()
            total[k] += g(hi) - g(lo)
    return total


def union_properties():
    """Mass [kg], centre of mass (body frame) [m], principal moments about it [kg m^2]."""
    v_lens, s1, s2, t2 = lens_moments()
    volume, first, second = 0.0, np.zeros(3), np.zeros((3, 3))  # integrals of 1, x, x x^T
    for c, r in zip(CENTRES, RADII):
        v = 4.0 / 3.0 * math.pi * r ** 3
        volume += v
        first += v * c
        second += v * (np.outer(c, c) + r * r / 5.0 * np.eye(3))
    for c in CENTRES[1:]:
        e = c / np.linalg.norm(c)
        volume -= v_lens
        first -= s1 * e
        second -= s2 * np.outer(e, e) + t2 * (np.eye(3) - np.outer(e, e))
    com = first / volume
    about_com = second - volume * np.outer(com, com)
    inertia = RHO * (np.trace(about_com) * np.eye(3) - about_com)
    return RHO * volume, com, inertia


def random_rotation(rng):
    """A rotation matrix uniform on SO(3): a normalised Gaussian quaternion."""
    w, x, y, z = (q := rng.normal(size=4)) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1, help="orientations' seed (default 1)")
    ap.add_argument("--out", default=".", help="output folder (default: the current one)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    mass, com, inertia = union_properties()
    moments = np.diag(inertia)
    off_diagonal = np.abs(inertia - np.diag(moments)).max()
    spheres = CENTRES - com  # sphere centres from the centre of mass, body frame
    # Atom masses: large m_l, small m_s each, with m_l + 2 m_s = M and centroid at the COM (on x).
    m_small = mass * com[0] / (2.0 * CENTRES[1, 0])
    atom_mass = np.array([mass - 2.0 * m_small, m_small, m_small])
    full = RHO * 4.0 / 3.0 * math.pi * (RADII ** 3).sum()
    report = "\n".join([
        f"Sigma2v(2pi/3) triplet: a = {A:.4g} m, b = {B:.4g} m, d = {D:.4g} m, "
        f"theta = 2pi/3, rho = {RHO} kg/m^3",
        f"  union mass          {mass:.12e} kg (three full spheres: {full / mass - 1:+.2%})",
        f"  centre of mass      {com[0]:.12e} m from the large centre along the symmetry axis",
        f"  principal moments   {moments[0]:.12e} {moments[1]:.12e} {moments[2]:.12e} kg m^2 "
        f"(largest off-diagonal {off_diagonal:.1e})",
        f"  atom masses         large {atom_mass[0]:.6e} kg, small {atom_mass[1]:.6e} kg"])
    print(report)
    with open(os.path.join(args.out, "massprops.txt"), "w") as f:
        f.write(report + "\n")

    rng = np.random.default_rng(args.seed)
    cells = np.rint(BOX / CELL).astype(int)
    atoms, bodies = [], []
    for iz in range(cells[2]):
        for iy in range(cells[1]):
            for ix in range(cells[0]):
                centre = (np.array([ix, iy, iz]) + 0.5) * CELL
                rot = random_rotation(rng)
                body = len(bodies) + 1
                for k, p in enumerate(centre + spheres @ rot.T):
                    volume = math.pi / 6.0 * (2.0 * RADII[k]) ** 3
                    atoms.append((body, 1 if k == 0 else 2, 2.0 * RADII[k], atom_mass[k] / volume, p))
                bodies.append((body, centre, rot @ np.diag(moments) @ rot.T))

    with open(os.path.join(args.out, "data.triplets"), "w") as f:
        f.write(f"grains bench/lammps: {len(bodies)} Sigma2v(2pi/3) triplets, seed {args.seed}\n\n")
        f.write(f"{len(atoms)} atoms\n2 atom types\n\n")
        for axis, name in enumerate("xyz"):
            f.write(f"{-MARGIN:.6e} {BOX[axis] + MARGIN:.6e} {name}lo {name}hi\n")
        f.write("\nAtoms # sphere\n\n")
        for i, (_, kind, diameter, density, p) in enumerate(atoms, 1):
            f.write(f"{i} {kind} {diameter:.10e} {density:.10e} {p[0]:.12e} {p[1]:.12e} {p[2]:.12e}\n")
        f.write("\nMolecules\n\n")
        f.writelines(f"{i} {body}\n" for i, (body, *_) in enumerate(atoms, 1))
    with open(os.path.join(args.out, "bodies.txt"), "w") as f:
        f.write("# ID masstotal xcm ycm zcm ixx iyy izz ixy ixz iyz vxcm vycm vzcm lx ly lz "
                "ixcm iycm izcm\n")
        f.write(f"{len(bodies)}\n")
        for body, c, i in bodies:
            f.write(f"{body} {mass:.10e} {c[0]:.12e} {c[1]:.12e} {c[2]:.12e} {i[0, 0]:.10e} "
                    f"{i[1, 1]:.10e} {i[2, 2]:.10e} {i[0, 1]:.10e} {i[0, 2]:.10e} {i[1, 2]:.10e} "
                    "0 0 0 0 0 0 0 0 0\n")
    print(f"wrote {len(atoms)} atoms of {len(bodies)} triplets to {args.out}/data.triplets, bodies.txt")


if __name__ == "__main__":
    main()
