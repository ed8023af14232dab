"""A run's SAC files (output.sac = true) read by ObsPy and compared with its receivers.npz.

    python3 tests/python/sac_check.py OUT [OUT ...]

OUT is the output directory of an `spm run`; its load cases are OUT itself, or OUT/NAME for
each [[cases]] entry of OUT/scene.toml. For every receiver NAME of a case's receivers.npz,
each of sac/NAME.C.sac, C = ux uy uz vx vy vz (and no other file), is read with
obspy.read(path, format="SAC") and must hold

    data      the npz column of C as float32, exactly (both round the same f64 to nearest)
    delta     DELTA = output.record_every * dt (scene.toml, summary.json) = t[1] - t[0] as
              float32; stats.delta the same to 1e-6 (ObsPy rounds it to microseconds)
    npts, b   len(t) and t[0]; starttime 1970-01-01T00:00:00 + b (no reference date)
    station   NAME[:8]; channel C; network the receiver's network in scene.toml, or none
    idep      IDISP (6) for u, IVEL (7) for v; iftype ITIME (1); leven; nvhdr 6
    user0..2  the recorded position (summary.json), kuser0..2 "x", "y", "z"
    stdp      z - z_min and stel 0 when boundary.z_min is free

Prints one line per case and exits 1, naming every mismatch, if any.
"""

import json
import sys
import tomllib
import warnings
from pathlib import Path

try:
    import numpy as np
    import obspy
except ImportError as e:  # pragma: no cover - environment problem
    sys.exit(f"sac_check.py needs numpy and obspy (tests/python/requirements.txt): {e}")

COMPONENTS = ["ux", "uy", "uz", "vx", "vy", "vz"]
# ObsPy warns that it rounds DELTA to microseconds for its sampling rate; checked below.
warnings.filterwarnings("ignore", message="Sample spacing read from SAC file")


def close(a, b, rel=1e-6):
    return abs(a - b) <= rel * max(1.0, abs(b))


def check_case(case: Path, scene: dict, receivers: list, dt: float) -> list:
    bad = []
    npz = np.load(case / "receivers.npz")
    t = npz["t"]
    summary = json.loads((case / "summary.json").read_text())["receivers"]
    delta = scene.get("output", {}).get("record_every", 1) * dt
    free_top = scene.get("boundary", {}).get("z_min", "free") == "free"
    z_min = scene["domain"]["min"][2]
    networks = {r["name"]: r.get("network") for r in receivers}
    names = [n for n in npz.files if n != "t" and not n.endswith(".smoothed")]
    expected = {f"{n}.{c}.sac" for n in names for c in COMPONENTS}
    found = {p.name for p in (case / "sac").iterdir()}
    if found != expected:
        bad.append(f"{case}: sac/ holds {sorted(found ^ expected)} unexpectedly")
    for name in names:
        position = summary[name]["position"]
        for k, comp in enumerate(COMPONENTS):
            path = case / "sac" / f"{name}.{comp}.sac"
            st = obspy.read(str(path), format="SAC")
            tr = st[0]
            sac = tr.stats.sac
            what = f"{path}"
            want = npz[name][:, k].astype(np.float32)
            if tr.data.dtype != np.float32 or not np.array_equal(tr.data, want):
                diff = np.max(np.abs(tr.data.astype(np.float64) - want)) if len(want) else 0
                bad.append(f"{what}: data differ from receivers.npz as float32 (max {diff:e})")
            # DELTA itself, and as ObsPy gives it (rounded to microseconds, ObsPy #3408).
            if sac.delta != np.float32(delta) or not close(delta, t[1] - t[0], 1e-9):
                bad.append(f"{what}: DELTA {sac.delta} against {delta} and {t[1] - t[0]}")
            if abs(tr.stats.delta - delta) > 1e-6:
                bad.append(f"{what}: stats.delta {tr.stats.delta} against {delta}")
            if tr.stats.npts != len(t) or sac.npts != len(t):
                bad.append(f"{what}: npts {tr.stats.npts} against {len(t)}")
            if sac.b != np.float32(t[0]) or not close(sac.e, t[-1]):
                bad.append(f"{what}: b, e = {sac.b}, {sac.e} against {t[0]}, {t[-1]}")
            offset = tr.stats.starttime - obspy.UTCDateTime(0)
            if not close(offset, t[0]):
                bad.append(f"{what}: starttime offset {offset} against t[0] = {t[0]}")
            if tr.stats.station != name[:8] or tr.stats.channel != comp:
                bad.append(f"{what}: station, channel {tr.stats.station!r}, {tr.stats.channel!r}")
            if tr.stats.network != (networks.get(name) or ""):
                bad.append(f"{what}: network {tr.stats.network!r}, expected {networks.get(name)!r}")
            idep = 6 if comp.startswith("u") else 7
            header = (sac.idep, sac.iftype, bool(sac.leven), sac.nvhdr)
            if header != (idep, 1, True, 6):
                bad.append(f"{what}: idep, iftype, leven, nvhdr = {header}")
            user = [sac.user0, sac.user1, sac.user2]
            if not all(close(u, p) for u, p in zip(user, position)):
                bad.append(f"{what}: user0..2 {user} against the position {position}")
            labels = [sac.kuser0.strip(), sac.kuser1.strip(), sac.kuser2.strip()]
            if labels != ["x", "y", "z"]:
                bad.append(f"{what}: kuser0..2 {labels}")
            if free_top:
                if sac.get("stel") != 0.0 or not close(sac.get("stdp"), position[2] - z_min):
                    bad.append(f"{what}: stel, stdp {sac.get('stel')}, {sac.get('stdp')}")
            elif "stdp" in sac:
                bad.append(f"{what}: stdp set without a free z_min face")
    print(f"{case}: {len(names)} receivers, {len(t)} samples, delta {delta:.6e}: "
          f"{'ok' if not bad else 'MISMATCH'}")
    return bad


def main(outs: list) -> int:
    bad = []
    for out in map(Path, outs):
        scene = tomllib.loads((out / "scene.toml").read_text())
        dt = json.loads((out / "summary.json").read_text())["dt"]
        cases = scene.get("cases", [])
        if cases:
            for c in cases:
                bad += check_case(out / c["name"], scene, c.get("receivers", []), dt)
        else:
            bad += check_case(out, scene, scene.get("receivers", []), dt)
    for b in bad:
        print(b)
    if bad:
        return 1
    print("every SAC file agrees with receivers.npz")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
