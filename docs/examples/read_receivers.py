"""Reads a run's receivers with numpy: OUT/receivers.npz against OUT/receivers/*.csv.

    python3 docs/examples/read_receivers.py OUT

Prints, per receiver, its snapped particle and position (summary.json), the number of
samples, the peak |v_z|, and the largest difference between the .npz and the .csv values.
"""
import json
import sys
from pathlib import Path

import numpy as np

out = Path(sys.argv[1])
rec = np.load(out / "receivers.npz")  # t (T,), NAME (T x 6: ux uy uz vx vy vz)
summary = json.loads((out / "summary.json").read_text())
t = rec["t"]
worst = 0.0
for name, meta in summary["receivers"].items():
    a = rec[name]
    csv = np.loadtxt(out / "receivers" / f"{name}.csv", delimiter=",", skiprows=1)
    diff = max(np.abs(csv[:, 0] - t).max(), np.abs(csv[:, 1:] - a).max())
    worst = max(worst, diff)
    print(
        f"{name}: particle {meta['particle']} at {meta['position']}, {len(t)} samples, "
        f"peak |v_z| {np.abs(a[:, 5]).max():.4e}, npz - csv {diff:.1e}"
    )
print(f"largest npz - csv difference: {worst:.3e}")
