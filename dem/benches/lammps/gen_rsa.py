#!/usr/bin/env python3
"""Writes a LAMMPS data file (atom_style sphere) of the dem bench scene: N spheres r = 0.27 um,
rho = 2500 kg/m^3 at phi = 0.3 in a cube L = (N 4/3 pi r^3 / phi)^(1/3), placed by random
sequential addition without overlap (centres in r <= y <= L - r: walls at y = 0, L; periodic x, z),
as dem::arrangement::random does, and velocities with each component uniform in [-1, 1] m/s,
omega = 0, as dem/benches/step.rs sets them. The RNG differs from ours (Python's), so the
configuration is statistically, not bitwise, the same.
Usage: gen_rsa.py N out.data [seed]"""
import math
import random
import sys

n = int(sys.argv[1])
out = sys.argv[2]
seed = int(sys.argv[3]) if len(sys.argv) > 3 else 1
r, rho, phi = 0.27e-6, 2500.0, 0.3
L = (n * 4.0 / 3.0 * math.pi * r**3 / phi) ** (1.0 / 3.0)
d = 2.0 * r
nc = max(1, int(L / d))
cs = L / nc
grid = {}
pos = []
rng = random.Random(seed)
ylo, yhi = r, L - r
tries = 0
while len(pos) < n:
    tries += 1
    if tries > 100000 * n:
        sys.exit(f"RSA placed only {len(pos)} of {n}")
    p = (rng.uniform(0, L), rng.uniform(ylo, yhi), rng.uniform(0, L))
    c = [min(int(p[k] / cs), nc - 1) for k in range(3)]
    ok = True
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            cy = c[1] + dy
            if cy < 0 or cy >= nc:
                continue
            for dz in (-1, 0, 1):
                key = ((c[0] + dx) % nc, cy, (c[2] + dz) % nc)
                for j in grid.get(key, ()):
                    q = pos[j]
                    ex = p[0] - q[0]
                    ex -= L * round(ex / L)
                    ey = p[1] - q[1]
                    ez = p[2] - q[2]
                    ez -= L * round(ez / L)
                    if ex * ex + ey * ey + ez * ez < d * d:
                        ok = False
                        break
                if not ok:
                    break
            if not ok:
                break
        if not ok:
            break
    if ok:
        grid.setdefault(tuple(c), []).append(len(pos))
        pos.append(p)

vrng = random.Random(seed + 8)
with open(out, "w") as f:
    f.write(f"dem bench scene N={n} phi={phi} r={r} (RSA seed {seed})\n\n")
    f.write(f"{n} atoms\n1 atom types\n\n")
    f.write(f"0 {L:.17g} xlo xhi\n0 {L:.17g} ylo yhi\n0 {L:.17g} zlo zhi\n\n")
    f.write("Atoms # sphere\n\n")
    for i, p in enumerate(pos):
        f.write(f"{i+1} 1 {d:.17g} {rho} {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}\n")
    f.write("\nVelocities\n\n")
    for i in range(n):
        v = [vrng.uniform(-1.0, 1.0) for _ in range(3)]
        f.write(f"{i+1} {v[0]:.17g} {v[1]:.17g} {v[2]:.17g} 0 0 0\n")
