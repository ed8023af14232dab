"""Writes gridded material models as numpy does (unit::models): ARGV[1]/plain.npz with
np.savez (float64) and ARGV[1]/compressed.npz with np.savez_compressed (rho as float32),
rho, c_p, c_s linear in x, y, z on uneven axes beyond the box [0, 7]^3."""
import sys

import numpy as np

out = sys.argv[1]
x = np.array([-0.5, 1.0, 3.2, 7.5])
y = np.linspace(0.0, 7.0, 3)
z = np.array([-1.0, 0.3, 0.9, 4.0, 8.0])
X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
rho = 2.0 + 0.1 * X - 0.05 * Y + 0.02 * Z
c_p = 3.0 + 0.2 * X + 0.1 * Y + 0.1 * Z
c_s = 1.5 + 0.05 * X + 0.03 * Y - 0.02 * Z
np.savez(f"{out}/plain.npz", x=x, y=y, z=z, rho=rho, c_p=c_p, c_s=c_s)
np.savez_compressed(
    f"{out}/compressed.npz", x=x, y=y, z=z, rho=rho.astype(np.float32), c_p=c_p, c_s=c_s
)
print("ok")
