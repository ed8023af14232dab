"""Check spm's spectrum against numpy's for an exported operator.

    cargo run --release -- export --no-store --set lattice.n=5 --set domain.max=[2,2,2] \
        --set loads=[] --set receivers=[] --set 'reference.kind="none"' --out out/ex5
    cargo run --release -- spectrum --no-store --set lattice.n=5 --set domain.max=[2,2,2] \
        --set loads=[] --set receivers=[] --set 'reference.kind="none"' --out out/sp5
    python3 docs/examples/spectrum_exported.py out/ex5 out/sp5

Every eigenvalue of L/rho (rho = 1 here) from `numpy.linalg.eigvals` is matched to the
nearest one of spm's `spectrum.csv`; the script prints the largest distance relative to
max |lambda|.
"""
import sys

import numpy as np
import scipy.sparse as sp

ex, spd = (sys.argv[1], sys.argv[2]) if len(sys.argv) > 2 else ("out/ex5", "out/sp5")
L = sp.load_npz(f"{ex}/L.npz").toarray()
ours = np.loadtxt(f"{spd}/spectrum.csv", delimiter=",", skiprows=1)
ours = ours[:, 0] + 1j * ours[:, 1]
theirs = np.linalg.eigvals(L)
scale = np.abs(theirs).max()
worst = max(np.abs(ours - z).min() for z in theirs) / scale
print(f"{len(theirs)} eigenvalues, max |lambda| = {scale:.10g}; "
      f"largest distance to spm's spectrum: {worst:.2e} of max |lambda|")
print(f"complex (|Im| > 1e-8 max|lambda|): numpy {np.sum(np.abs(theirs.imag) > 1e-8 * scale)}, "
      f"spm {np.sum(np.abs(ours.imag) > 1e-8 * scale)}")
