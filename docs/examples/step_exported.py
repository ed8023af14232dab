"""Load operators exported by `spm export` with scipy, check the critical step, and step them.

    cargo run --release -- export --out out/export        # L.npz, dashpot.npy, points.csv
    python3 docs/examples/step_exported.py out/export

Central differences for u'' + c u' = L u / rho (the paper's eq. 23 with the dashpots of
eqs. 31-34, per unit mass in dashpot.npy), from a smooth initial bump at the centre of the
free surface, with the filter of eq. (35) after each step when the scene has one
(filter.npz: the paper's formulation, `--set formulation.variant=paper`), as `spm run` does it.
"""
import os
import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

d = sys.argv[1] if len(sys.argv) > 1 else "out/export"
L = sp.load_npz(f"{d}/L.npz").tocsr()            # 3N x 3N, unknown 3a + i
F = sp.load_npz(f"{d}/filter.npz").tocsr() if os.path.exists(f"{d}/filter.npz") else None
c = np.load(f"{d}/dashpot.npy")                  # 3N dashpot coefficients
pts = np.genfromtxt(f"{d}/points.csv", delimiter=",", names=True)
rho = 1.0
n = len(pts)
print(f"N = {n} particles, L: {L.shape}, {L.nnz} non-zeros")

# The critical step of central differences from the largest |eigenvalue| of L/rho.
lam = sla.eigs(L / rho, k=1, which="LM", return_eigenvectors=False, tol=1e-6)[0]
dt_c = 2.0 / np.sqrt(abs(lam))
dt = 0.5 * dt_c
print(f"max |eig(L/rho)| = {abs(lam):.6g}, dt_c = {dt_c:.6g}, dt = {dt:.6g}")

# Initial displacement: a Gaussian bump of u_z at the centre of x3 = 0.
x, y, z = pts["x"], pts["y"], pts["z"]
u = np.zeros(3 * n)
u[2::3] = np.exp(-((x - x.mean()) ** 2 + (y - y.mean()) ** 2 + z**2) / 0.5)
u_prev = u.copy()                                # zero initial velocity (to first order)
k = 0.5 * dt * c
for step in range(200):
    a = L @ u / rho
    u_next = (2 * u - u_prev + dt * dt * a + k * u_prev) / (1 + k)
    if F is not None:                            # N x N, acts on each component
        u_next = (F @ u_next.reshape(n, 3)).reshape(-1)
    u_prev, u = u, u_next
print(f"after 200 steps: max |u| = {np.abs(u).max():.6g} (started at 1), finite: {np.isfinite(u).all()}")
