"""Frequency-wavenumber (FK) reference seismograms of LOH.1, and their comparison with spm.

    python3 tests/python/loh1_fk.py [compute] --out loh1_fk.npz [--dt 0.005] [--t-end 9]
            [--stf brune --T 0.1 | --stf gaussian --omega W --t0 T0 | --stf gaussian --f0 F0]
            [--receiver NAME,X,Y[,DEPTH]] ... [--frame z-down|z-up] [--plot FILE.png]
    python3 tests/python/loh1_fk.py compare --spm OUT --fk loh1_fk.npz [--fmax 1.0]
    python3 tests/python/loh1_fk.py selftest

Needs pyfk (an opt-in dependency, not in tests/python/requirements.txt): run
`bash tests/python/install_fk.sh` once, then put target/pydeps-fk (it holds numpy, scipy,
obspy, matplotlib and pyfk) on PYTHONPATH:

    bash tests/python/install_fk.sh
    PYTHONPATH=target/pydeps-fk python3 tests/python/loh1_fk.py selftest

The `compare` subcommand alone needs only numpy, scipy and obspy (target/pydeps).

The benchmark (Day & Bradley 2001, "Memory-efficient simulation of anelastic wave
propagation", BSSA 91, 520-531; Day, Bielak, Dreger, Graves, Larsen, Olsen & Pitarka 2003,
"Tests of 3D elastodynamic codes: final report for lifelines project 1A02", PEER; the SCEC
LOH.1 problem): a layer 0-1000 m deep (c_p 4000 m/s, c_s 2000 m/s, rho 2600 kg/m3) over a
half-space (c_p 6000, c_s 3464, rho 2700), no attenuation; a point double couple
M_xy = M0 = 1e18 N m at 2000 m depth below the epicentre (0, 0); receivers on the free
surface, station 1 at (x, y) = (600, 800) m and station 10 at (6000, 8000) m (SW4's
examples/llnl-cig-tutorial/LOH-1/LOH.1-h50.in puts the source at (15000, 15000, 2000) and
the stations at (15600, 15800, 0) and (21000, 23000, 0)). The benchmark's moment history is
M(t) = M0 [1 - (1 + t/T) e^{-t/T}], T = 0.1 s (moment rate M0 t/T^2 e^{-t/T}); its
reference solution is itself a frequency-wavenumber one (Apsel & Luco 1983).

The FK engine is pyfk 0.2.0 (Xi, Zhu & Zhan, https://github.com/ziyixi/pyfk, PyPI `pyfk`), a
Python/Cython port of Zhu & Rivera's FK (Zhu & Rivera 2002, "A note on the dynamic and
static displacements from a point source in multilayered media", GJI 148, 619-627; Haskell
propagator matrices, discrete wavenumber integration with a complex frequency). It shares
no code with spm.

Frames and conversions (each tested by `selftest`)
---------------------------------------------------
* The LOH.1 frame: x, y horizontal, z DOWN (SeisSol's LOH1 page: x north, y east, z down),
  right-handed. pyfk's frame is the same north-east-down one: its 7-value mechanism
  [M0, Mxx, Mxy, Mxz, Myy, Myz, Mzz] is in (x = north, y = east, z = down), and a
  station's azimuth is measured from north (x) clockwise towards east (y): az = atan2(y, x).
* pyfk's units: km, km/s, g/cm3 for the model (so 4.0, 2.0, 2.6 / 6.0, 3.464, 2.7); M0 in
  dyne cm (1 N m = 1e7 dyne cm, so 1e18 N m -> 1e25); the mechanism's six entries are
  M_ij / M0. Its Green's functions (pyfk.calculate_gf, projected by calculate_sync) are in
  cm per unit moment history as DISPLACEMENTS FOR AN IMPULSE (delta) moment, i.e.
  velocities for a step (calculate_sync's docstring says "displacements" for its
  trapezoid, a moment rate: convolving with a rate gives the velocity of the history).
  `selftest` (a) settles it: u = G * X matches Aki & Richards' displacement, static offset
  included, and v = G * X' their velocity. Components Z (UP), R (radial, away from the
  epicentre) and T (transverse, azimuth az + 90 degrees, clockwise seen from above). Each
  trace starts at b = t_P - 50 dt (the SAC header `b`; t_P, the first P arrival, is `t1`),
  time measured from the origin time.
* To the LOH.1 frame: u_x = u_R cos(az) - u_T sin(az), u_y = u_R sin(az) + u_T cos(az),
  u_z(down) = -u_Z; times 0.01 (cm -> m).
* To spm's frame: x and y are LOH.1's. spm puts its free surface on either z face: its
  scenes and SAC files use `boundary.z_min = "free"` with z increasing into the medium
  (docs/lamb-analytic.md, crates/spm-run/src/sac_files.rs): `--frame z-down` (the default),
  z_spm = z_min + depth, components unchanged. A scene with `boundary.z_max = "free"` has z
  up: `--frame z-up`, z_spm = z_max - depth, v_z flips sign. The moment tensor is
  unchanged by the reflection z -> -z except M_xz and M_yz (M_xy stays M0), and the
  receivers' x, y are unchanged. `compare` reads the run's scene.toml, finds the free face
  and converts whatever frame the npz is in.
* pyfk 0.2.0 refuses pmax > 1 (slowness in units of 1/c_s at the source); LOH.1's source is
  in the half-space (c_s 3464) under a slower layer (c_s 2000), whose trapped waves have
  slownesses up to 1/2000: this script sets the Config's pmax to 2.5 (1/1386 m/s) after
  construction (`--fk-pmax`), and `selftest` checks that 2.0 -> 2.5 changes nothing.
* Attenuation: Q_s = Q_p = 1e8 (pyfk always uses Q; 1/Q enters its complex speeds).
* The discrete wavenumber sum (step dk) is the field of sources repeated every L = 2 pi/dk;
  pyfk's complex frequency sigma = 2 / (npt dt) smooths the integrand but does not remove
  them, and converges only with dk well below sigma / c: dk is set so that
  L = 4 (c_p,max (t_end + 1 s) + r_max) (FK_IMAGES; pyfk's default dk = 0.3 pi / x_max
  puts the images near 0.3 L and gave 5-60 % errors in the whole-space test), and
  `selftest` (c) checks that 8 changes nothing.

The source time function. X(t) = M(t)/M0, the moment history, and its derivative:
    brune     X = 1 - (1 + tau/T) e^{-tau/T}, tau = t - t0 >= 0 (spm's and SW4's `brune`
              with frequency = 1/T, delay = t0; LOH.1 with T = 0.1, t0 = 0)
    gaussian  moment RATE X' = omega/sqrt(2 pi) e^{-omega^2 (t - t0)^2 / 2} (SW4's
              `Gaussian` as a rate, X = SW4's `GaussianInt`); omega = 2 pi f0
    gaussian-moment
              X = omega/sqrt(2 pi) e^{-omega^2 (t - t0)^2 / 2} (spm's and SW4's `gaussian`
              as the moment history: its displacement is the `gaussian` rate's velocity)
The seismograms are v(t) = sum_j G(tau_j) [X(t - tau_j + h/2) - X(t - tau_j - h/2)] and
u(t) the same with X1, the integral of X (G the impulse response sampled at tau_j = b + j h, h the FK step): the
cell averages over [t - h/2, t + h/2] of the band-limited u and v, at any output time (no
interpolation; the average removes the sampling phase of v's jumps at the arrivals of a
Brune source, whose rate has a kink at t0).

The .npz (numpy.load)
---------------------
    t                     (T,) seconds, 0, dt, ..., t_end
    <name>_vx, _vy, _vz   (T,) particle velocity, m/s, in spm's frame (`frame`)
    <name>_ux, _uy, _uz   (T,) displacement, m, in the same frame
    receivers             (N,) names (default sta01, sta10)
    receiver_xyd          (N, 3) x, y relative to the epicentre and depth below the surface, m
    frame                 "z-down" or "z-up" (how z_spm relates to depth; x, y always LOH.1's)
    stf                   "brune", "gaussian" or "gaussian-moment"
    stf_params            JSON: T, omega, t0 (s, rad/s, s)
    m0                    N m (M_xy)
    source_depth          m
    model                 (2, 4) thickness (m; 0 = half-space), c_p, c_s (m/s), rho (kg/m3)
    fk_params             JSON: dt, npt, dk_max, images, pmax, kmax, taper, pyfk, seconds
    units                 "SI: m, s, m/s"
FK traces are band-limited by pyfk's cosine taper above 0.7 of FK dt's Nyquist (35 Hz at
the default 0.01 s) and averaged over FK dt: compare them below a few Hz.

Compare
-------
Reads OUT/receivers.npz (`t`, and per receiver NAME (T x 6): ux, uy, uz, vx, vy, vz, the
columns of OUT/receivers/NAME.csv; crates/spm-run/src/recorder.rs), or the CSVs if the npz
is missing, and OUT/scene.toml (the scene as run: free face, source position, moment and
time function, receiver positions). Each FK receiver is matched to the spm receiver of the
same name, else to the one at the same offset from the source (to 1 m); offsets and depths
are checked (to 1 m; a warning beyond). spm's v is put on the FK grid by a natural cubic
spline (as tests/python/run_misfits.py does), both are low-passed by the same zero-phase
Butterworth (order 4, scipy.signal.butter + sosfiltfilt) below --fmax, and for each
component the script prints the relative L2 misfit |spm - fk| / |fk|, the peak ratio
max|spm| / max|fk|, and Kristekova et al. (2006) envelope and phase misfits (obspy's
tf_misfit.em / pm, fmin = fmax / 10, nf = 100, w0 = 6, norm='global', st2_isref=True:
the FK trace is the reference, as in run_misfits.py). The FK traces are scaled by spm's
M_xy / m0 and compared in spm's frame. A plot of the three components of each station goes
to --plot (default OUT/loh1_fk_compare.png).

Selftest
--------
(a) pyfk in a homogeneous whole space (its top and bottom half-spaces the LOH.1 half-space,
no free surface) against Aki & Richards (2002) eq. 4.29 (the double couple's full Stokes
solution, near, intermediate and far terms; ported from crates/spm-analytic/src/stokes.rs)
for M_xy and M_xz, receivers above and below the source (pyfk's flip), u and v, Brune
T = 0.1, both low-passed below 4 Hz; (b) LOH.1's symmetries: v_z(45 deg) = -v_z(135 deg),
v_z = 0 on the x and y axes, v_x(x, y) = v_x(-x, y) (M_xy's mirror images); (c) the
numerical parameters: the window (npt) doubled with the images twice as far, the images
alone twice as far, pmax 2.5 -> 3 and the FK step halved each change station 10 by < 2e-3
(relative L2 of v below 4 Hz), and pyfk's own pmax = 1 changes it by more than 1e-3; (d) LOH.1 station 10's first P pulse against SW4's LOH.1 example output (h = 50 m,
Gaussian moment omega = 16.6667, t0 = 0.36; amplitude to 3 %, time to 0.01 s). Exits 1 on
any failure. Measured (pyfk 0.2.0, numpy 2.4, about 8 minutes on two cores): (a) u 0.12-0.78 %,
v 0.74-1.02 %, static u 0.04-0.40 %; (b) below 1e-15; (c) 6.9e-4, 6.5e-4, 6e-7, 5.3e-4
(pmax = 1: 2.4e-4); (d) 0.40 %, 0.58 %, 0.20 % (x, y, z), times within 0.002-0.008 s
(SW4's sampling 0.0084 s). Station 1 and 10 to 9 s: about 30 s.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np

# LOH.1 (Day et al. 2003), SI units.
LAYER = dict(h=1000.0, c_p=4000.0, c_s=2000.0, rho=2600.0)
HALF = dict(c_p=6000.0, c_s=3464.0, rho=2700.0)
SOURCE_DEPTH = 2000.0
M0 = 1e18
STATIONS = {"sta01": (600.0, 800.0, 0.0), "sta10": (6000.0, 8000.0, 0.0)}
Q_ELASTIC = 1e8
COMPONENTS = ("x", "y", "z")

# FK numerics (see the docstring; selftest (c) checks their sensitivity).
FK_DT = 0.01
FK_DK = 0.2
FK_PMAX = 2.5
FK_KMAX = 15.0
FK_TAPER = 0.3
FK_BEFORE = 50
FK_IMAGES = 4.0


# ---------------------------------------------------------------------------------------
# Source time functions: X(t) = M(t)/M0 and X'(t).
# ---------------------------------------------------------------------------------------
class Stf:
    def __init__(self, kind: str, T: float = 0.1, omega: float | None = None, t0: float = 0.0):
        if kind not in ("brune", "gaussian", "gaussian-moment"):
            raise ValueError(f"unknown source time function {kind!r}")
        if kind == "brune" and not T > 0:
            raise ValueError("brune needs T > 0")
        if kind != "brune" and not (omega and omega > 0):
            raise ValueError(f"{kind} needs omega > 0")
        self.kind, self.T, self.omega, self.t0 = kind, T, omega, t0

    def params(self) -> dict:
        if self.kind == "brune":
            return {"T": self.T, "t0": self.t0}
        return {"omega": self.omega, "t0": self.t0}

    def x1(self, t):
        """The integral of X from -infinity to t."""
        s = np.asarray(t, dtype=float) - self.t0
        if self.kind == "brune":
            sp = np.maximum(s, 0.0)
            T = self.T
            return np.where(s > 0, sp - 2 * T + (sp + 2 * T) * np.exp(-sp / T), 0.0)
        from scipy.special import ndtr

        z = self.omega * s
        phi = np.exp(-0.5 * z**2) / math.sqrt(2 * math.pi)
        if self.kind == "gaussian":
            return s * ndtr(z) + phi / self.omega
        return ndtr(z)

    def x(self, t):
        """M(t)/M0."""
        s = np.asarray(t, dtype=float) - self.t0
        if self.kind == "brune":
            a = np.maximum(s, 0.0) / self.T
            return np.where(s > 0, 1.0 - (1.0 + a) * np.exp(-a), 0.0)
        w = self.omega
        if self.kind == "gaussian":
            from scipy.special import erf

            return 0.5 * (1.0 + erf(w * s / math.sqrt(2.0)))
        return w / math.sqrt(2 * math.pi) * np.exp(-0.5 * (w * s) ** 2)

    def xdot(self, t):
        """dX/dt (the moment rate over M0)."""
        s = np.asarray(t, dtype=float) - self.t0
        if self.kind == "brune":
            a = np.maximum(s, 0.0) / self.T
            return np.where(s > 0, a / self.T * np.exp(-a), 0.0)
        w = self.omega
        g = w / math.sqrt(2 * math.pi) * np.exp(-0.5 * (w * s) ** 2)
        if self.kind == "gaussian":
            return g
        return -(w**2) * s * g

    def xddot(self, t):
        s = np.asarray(t, dtype=float) - self.t0
        if self.kind == "brune":
            a = np.maximum(s, 0.0) / self.T
            return np.where(s > 0, (1.0 - a) / self.T**2 * np.exp(-a), 0.0)
        w = self.omega
        g = w / math.sqrt(2 * math.pi) * np.exp(-0.5 * (w * s) ** 2)
        if self.kind == "gaussian":
            return -(w**2) * s * g
        return w**2 * ((w * s) ** 2 - 1.0) * g

    def nth(self, k, t):
        return (self.x, self.xdot, self.xddot)[k](t)

    def onset(self) -> float:
        """A time before which X' is negligible (1e-12 of its peak)."""
        if self.kind == "brune":
            return self.t0
        return self.t0 - 7.5 / self.omega


# ---------------------------------------------------------------------------------------
# pyfk
# ---------------------------------------------------------------------------------------
def import_pyfk():
    try:
        warnings.filterwarnings("ignore", category=UserWarning)
        import pyfk  # noqa: F401
    except ImportError as e:
        sys.exit(
            f"loh1_fk.py needs pyfk ({e}): run `bash tests/python/install_fk.sh` and put "
            "target/pydeps-fk on PYTHONPATH"
        )
    return pyfk


def layered_model(layers) -> np.ndarray:
    """pyfk's model array (km, km/s, g/cm3) from [(thickness m, c_p, c_s, rho SI)]."""
    return np.array(
        [[h / 1e3, cs / 1e3, cp / 1e3, rho / 1e3, Q_ELASTIC, Q_ELASTIC] for h, cp, cs, rho in layers]
    )


def loh1_layers():
    return [
        (LAYER["h"], LAYER["c_p"], LAYER["c_s"], LAYER["rho"]),
        (0.0, HALF["c_p"], HALF["c_s"], HALF["rho"]),
    ]


def mechanism(m: dict, m0: float) -> list:
    """pyfk's 7-value moment tensor [M0 dyne cm, Mxx, Mxy, Mxz, Myy, Myz, Mzz] (NED,
    normalised by M0) from M_ij in N m (keys xx, yy, zz, xy, xz, yz) and its scale m0."""
    g = lambda k: m.get(k, 0.0) / m0  # noqa: E731
    return [m0 * 1e7, g("xx"), g("xy"), g("xz"), g("yy"), g("yz"), g("zz")]


def fk_step_responses(layers, source_depth, receivers, moment, m0, fk_dt, npt, t_end,
                      dk=FK_DK, pmax=FK_PMAX, kmax=FK_KMAX, taper=FK_TAPER,
                      images=FK_IMAGES):
    """Step-moment velocity responses (m/s per unit X) in the LOH.1 (north-east-down) frame.

    receivers: [(x, y, depth)] in m relative to the epicentre (all at the same depth).
    The wavenumber step puts the discrete method's image sources (spatial period
    L = 2 pi / dk) at L >= images * (c_p,max (t_end + 1) + r_max), so that none is heard
    before t_end + 1 s; dk (pyfk's, in pi / x_max) is at most `dk`.
    Returns a list of (b, G) with G (3, npt): v_x, v_y, v_z(down) at b + j fk_dt."""
    pyfk = import_pyfk()
    from obspy import Trace

    depths = {d for _, _, d in receivers}
    assert len(depths) == 1, "one receiver depth per call"
    rdep = depths.pop()
    r = [math.hypot(x, y) for x, y, _ in receivers]
    if min(r) < 1e-3:
        raise ValueError("pyfk cannot put a receiver on the source's vertical axis (r = 0)")
    xmax = max(abs(source_depth - rdep), max(r))
    span = images * (max(l[1] for l in layers) * (t_end + 1.0) + max(r))
    dk = min(dk, 2.0 * xmax / span)
    model = pyfk.SeisModel(model=layered_model(layers))
    src = pyfk.SourceModel(sdep=source_depth / 1e3, srcType="dc",
                           source_mechanism=mechanism(moment, m0))
    cfg = pyfk.Config(model=model, source=src, receiver_distance=[x / 1e3 for x in r],
                      npt=npt, dt=fk_dt, dk=dk, taper=taper, kmax=kmax, rdep=rdep / 1e3,
                      samples_before_first_arrival=FK_BEFORE)
    # pyfk's Config refuses pmax > 1 (in 1/c_s at the source): set it after validation.
    cfg.pmax = pmax
    gf = pyfk.calculate_gf(cfg)
    delta = Trace(data=np.array([1.0]))  # a unit impulse: calculate_sync then only projects
    delta.stats.delta = fk_dt
    out = []
    for (x, y, _), g in zip(receivers, gf):
        az = math.degrees(math.atan2(y, x))
        zrt = pyfk.calculate_sync(g, cfg, az=float(az), source_time_function=delta)[0]
        b = float(zrt[0].stats.sac["b"])
        t1 = float(zrt[0].stats.sac["t1"])
        assert abs(t1 - b - FK_BEFORE * fk_dt) < 1e-6 * max(1.0, abs(t1)), (b, t1)
        uz_up, ur, ut = (np.array(tr.data, dtype=float) * 1e-2 for tr in zrt)  # cm -> m
        c, s = math.cos(math.radians(az)), math.sin(math.radians(az))
        G = np.array([ur * c - ut * s, ur * s + ut * c, -uz_up])
        out.append((b, G))
    return out


def convolve_stf(b, G, h, stf: Stf, t):
    """u(t), v(t) (3, T) from the impulse responses G (3, n) at b + j h (the docstring)."""
    tau = b + h * np.arange(G.shape[1])
    u = np.empty((3, len(t)))
    v = np.empty((3, len(t)))
    for lo in range(0, len(t), 512):
        s = t[lo:lo + 512, None] - tau[None, :]
        ku = stf.x1(s + h / 2) - stf.x1(s - h / 2)
        kv = stf.x(s + h / 2) - stf.x(s - h / 2)
        u[:, lo:lo + 512] = G @ ku.T
        v[:, lo:lo + 512] = G @ kv.T
    return u, v


def auto_npt(t_end, fk_dt, b_min=0.0):
    need = 2.0 * (t_end - min(b_min, 0.0) + 1.0) / fk_dt
    return int(2 ** math.ceil(math.log2(need)))


def fk_seismograms(receivers, stf: Stf, t, layers=None, source_depth=SOURCE_DEPTH,
                   moment=None, m0=M0, fk_dt=FK_DT, npt=None, **kw):
    """{index: (u, v)} in the LOH.1 frame (3, T each) for receivers [(x, y, depth)]."""
    layers = layers or loh1_layers()
    moment = moment or {"xy": m0}
    t_end = float(t[-1]) - min(stf.onset(), 0.0)
    npt = npt or auto_npt(t_end, fk_dt)
    if float(t[-1]) > 0.8 * npt * fk_dt:
        raise ValueError(f"t_end {t[-1]} too long for npt {npt} at fk dt {fk_dt}")
    res = {}
    by_depth = {}
    for i, rcv in enumerate(receivers):
        by_depth.setdefault(rcv[2], []).append(i)
    for d, idx in by_depth.items():
        sr = fk_step_responses(layers, source_depth, [receivers[i] for i in idx], moment, m0,
                               fk_dt, npt, t_end, **kw)
        for i, (b, G) in zip(idx, sr):
            res[i] = convolve_stf(b, G, fk_dt, stf, t)
    return res, npt


def to_spm(vec, frame):
    """A (3, T) LOH.1-frame (z down) field in spm's frame."""
    if frame == "z-down":
        return vec
    return np.array([vec[0], vec[1], -vec[2]])


# ---------------------------------------------------------------------------------------
# compute
# ---------------------------------------------------------------------------------------
def stf_from_args(a) -> Stf:
    if a.stf == "brune":
        return Stf("brune", T=a.T, t0=a.t0 or 0.0)
    omega = a.omega if a.omega else (2 * math.pi * a.f0 if a.f0 else None)
    if omega is None:
        sys.exit(f"--stf {a.stf} needs --omega or --f0")
    t0 = a.t0 if a.t0 is not None else 6.0 / omega
    return Stf(a.stf, omega=omega, t0=t0)


def parse_receiver(s: str):
    p = s.split(",")
    if len(p) not in (3, 4):
        raise argparse.ArgumentTypeError(f"--receiver NAME,X,Y[,DEPTH] (m), not {s!r}")
    return p[0], (float(p[1]), float(p[2]), float(p[3]) if len(p) == 4 else 0.0)


def cmd_compute(a):
    stf = stf_from_args(a)
    recs = dict(STATIONS) if not a.no_stations else {}
    for name, pos in a.receiver or []:
        recs[name] = pos
    if not recs:
        sys.exit("no receivers")
    names = list(recs)
    n = int(round(a.t_end / a.dt))
    t = a.dt * np.arange(n + 1)
    fk_dt = a.fk_dt or FK_DT
    t_start = time.time()
    res, npt = fk_seismograms([recs[k] for k in names], stf, t, m0=a.m0, fk_dt=fk_dt,
                              npt=a.fk_npt, dk=a.fk_dk, pmax=a.fk_pmax)
    seconds = time.time() - t_start
    pyfk = import_pyfk()
    out = {"t": t}
    for i, name in enumerate(names):
        u, v = res[i]
        for c, comp in enumerate(COMPONENTS):
            out[f"{name}_u{comp}"] = to_spm(u, a.frame)[c]
            out[f"{name}_v{comp}"] = to_spm(v, a.frame)[c]
    out.update(
        receivers=np.array(names),
        receiver_xyd=np.array([recs[k] for k in names]),
        frame=np.array(a.frame),
        stf=np.array(stf.kind),
        stf_params=np.array(json.dumps(stf.params())),
        m0=np.array(a.m0),
        source_depth=np.array(SOURCE_DEPTH),
        model=np.array([[h, cp, cs, rho] for h, cp, cs, rho in loh1_layers()]),
        fk_params=np.array(json.dumps(dict(dt=fk_dt, npt=npt, dk_max=a.fk_dk, images=FK_IMAGES,
                                           pmax=a.fk_pmax,
                                           kmax=FK_KMAX, taper=FK_TAPER,
                                           pyfk=getattr(pyfk, "__version__", "?"),
                                           seconds=round(seconds, 2)))),
        units=np.array("SI: m, s, m/s"),
    )
    np.savez(a.out, **out)
    print(f"{a.out}: {len(names)} receivers, {len(t)} samples at dt {a.dt:g} s to {t[-1]:g} s, "
          f"stf {stf.kind} {stf.params()}, frame {a.frame}; FK dt {fk_dt:g} npt {npt}, "
          f"{seconds:.1f} s")
    for name in names:
        peaks = ", ".join(f"v{c} {np.max(np.abs(out[f'{name}_v{c}'])):.4e}" for c in COMPONENTS)
        print(f"  {name} {recs[name]}: peak |v| (m/s) {peaks}")
    if a.plot:
        plot_traces(a.plot, t, {n: {c: out[f"{n}_v{c}"] for c in COMPONENTS} for n in names},
                    None, f"LOH.1 FK ({stf.kind} {stf.params()}), velocity, frame {a.frame}")
        print(f"  plot: {a.plot}")


def plot_traces(path, t, fk, spm, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(fk)
    fig, axes = plt.subplots(len(names), 3, figsize=(13, 2.6 * len(names) + 0.6),
                             squeeze=False, sharex=True)
    for i, n in enumerate(names):
        for c, comp in enumerate(COMPONENTS):
            ax = axes[i][c]
            ax.plot(t, fk[n][comp], "k-", lw=1.2, label="FK (pyfk)")
            if spm is not None:
                ts, s = spm[n][comp]
                ax.plot(ts, s, "r--", lw=1.0, label="spm")
            ax.set_title(f"{n} v{comp}", fontsize=9)
            ax.grid(alpha=0.3)
            if c == 0:
                ax.set_ylabel("m/s")
            if i == len(names) - 1:
                ax.set_xlabel("t (s)")
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
# compare
# ---------------------------------------------------------------------------------------
def lowpass(x, fmax, dt, order=4):
    from scipy.signal import butter, sosfiltfilt

    sos = butter(order, fmax, btype="low", fs=1.0 / dt, output="sos")
    return sosfiltfilt(sos, x)


def rel_l2(a, b):
    return float(np.sqrt(np.sum((a - b) ** 2) / np.sum(b**2)))


def read_spm_run(out: Path):
    """(scene dict, t, {name: (T, 6) ux uy uz vx vy vz})."""
    scene = tomllib.loads((out / "scene.toml").read_text())
    npz_path = out / "receivers.npz"
    if npz_path.exists():
        z = np.load(npz_path)
        t = z["t"]
        series = {k: z[k] for k in z.files if k != "t" and not k.endswith(".smoothed")}
    else:
        series, t = {}, None
        for csv in sorted((out / "receivers").glob("*.csv")):
            if csv.name.endswith(".smoothed.csv"):
                continue
            d = np.loadtxt(csv, delimiter=",", skiprows=1)
            t = d[:, 0]
            series[csv.stem] = d[:, 1:7]
    if not series:
        sys.exit(f"{out}: no receivers.npz nor receivers/*.csv")
    return scene, t, series


def scene_geometry(scene):
    """Free surface, its z, source, z sign (depth = sign * (z_surface - z))."""
    b = scene.get("boundary", {})
    dom = scene["domain"]
    if b.get("z_min") == "free":
        frame, z_surf = "z-down", float(dom["min"][2])
    elif b.get("z_max") == "free":
        frame, z_surf = "z-up", float(dom["max"][2])
    else:
        sys.exit("scene.toml: neither boundary.z_min nor boundary.z_max is free")
    srcs = scene.get("sources", [])
    mts = [s for s in srcs if s.get("type") == "moment_tensor"]
    if len(mts) != 1:
        sys.exit(f"scene.toml: expected one moment_tensor source, found {len(mts)}")
    return frame, z_surf, mts[0]


def depth_of(z, frame, z_surf):
    return z - z_surf if frame == "z-down" else z_surf - z


def cmd_compare(a):
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    from obspy.signal.tf_misfit import em, pm
    from scipy.interpolate import CubicSpline

    out = Path(a.spm)
    scene, ts, series = read_spm_run(out)
    fk = np.load(a.fk)
    t = fk["t"]
    dt = float(t[1] - t[0])
    fk_frame = str(fk["frame"])
    frame, z_surf, src = scene_geometry(scene)
    sx, sy, sz = (float(v) for v in src["position"])
    sdepth = depth_of(sz, frame, z_surf)
    moment = src.get("moment") or {}
    mxy = float(moment.get("xy", 0.0))
    others = {k: v for k, v in moment.items() if k != "xy" and v}
    if src.get("double_couple") or others or mxy == 0:
        print(f"WARNING: spm's source is not a pure M_xy ({src}); FK is M_xy only")
    scale = mxy / float(fk["m0"]) if mxy else 1.0
    print(f"spm run {out}: free surface {frame} at z = {z_surf:g}, source ({sx:g}, {sy:g}, "
          f"{sz:g}) depth {sdepth:g} m (FK {float(fk['source_depth']):g}), M_xy {mxy:g} "
          f"(FK x {scale:g}), time {src.get('time')}")
    print(f"FK {a.fk}: stf {fk['stf']} {fk['stf_params']}, frame {fk_frame}")
    if abs(sdepth - float(fk["source_depth"])) > 1.0:
        print("WARNING: source depths differ")
    # spm receivers: offset from the source and depth.
    spm_pos = {}
    for r in scene.get("receivers", []):
        x, y, z = (float(v) for v in r["position"])
        spm_pos[r["name"]] = (x - sx, y - sy, depth_of(z, frame, z_surf))
    names = [str(n) for n in fk["receivers"]]
    xyd = fk["receiver_xyd"]
    comps = {"u": 0, "v": 3}[a.spm_field]
    fmin = a.fmax / 10
    plot_fk, plot_spm = {}, {}
    failed = False
    print(f"low-pass: Butterworth order 4 zero-phase below {a.fmax:g} Hz; EM/PM fmin "
          f"{fmin:g} fmax {a.fmax:g} nf 100 w0 6; spm {a.spm_field} vs FK v")
    print(f"{'station':8} {'comp':4} {'relL2':>8} {'peak':>7} {'EM':>8} {'PM':>8}"
          f"   {'max|FK|':>10} {'max|spm|':>10}")
    for i, name in enumerate(names):
        match = name if name in series else None
        if match is None:
            for k, p in spm_pos.items():
                if k in series and np.allclose(p, xyd[i], atol=1.0):
                    match = k
        if match is None:
            print(f"{name:8} no spm receiver of that name or at {tuple(xyd[i])}")
            continue
        if match in spm_pos and not np.allclose(spm_pos[match], xyd[i], atol=1.0):
            print(f"WARNING: {match} is at offset/depth {spm_pos[match]}, FK {tuple(xyd[i])}")
        w = t <= min(t[-1], ts[-1]) + 1e-9
        plot_fk[name], plot_spm[name] = {}, {}
        for c, comp in enumerate(COMPONENTS):
            f = fk[f"{name}_v{comp}"] * scale
            if fk_frame != frame and comp == "z":
                f = -f
            s = CubicSpline(ts, series[match][:, comps + c], bc_type="natural")(t[w])
            fl = lowpass(f[w], a.fmax, dt)
            sl = lowpass(s, a.fmax, dt)
            args = dict(dt=dt, fmin=fmin, fmax=a.fmax, nf=100, w0=6, norm="global",
                        st2_isref=True)
            e = float(em(sl, fl, **args))
            p = float(pm(sl, fl, **args))
            r = rel_l2(sl, fl)
            peak = np.max(np.abs(sl)) / np.max(np.abs(fl))
            print(f"{name:8} v{comp:3} {r:8.4f} {peak:7.4f} {e:8.4f} {p:8.4f}   "
                  f"{np.max(np.abs(fl)):10.4e} {np.max(np.abs(sl)):10.4e}")
            plot_fk[name][comp] = fl
            plot_spm[name][comp] = (t[w], sl)
            bound = max_l2_of(a.max_l2, name)
            if bound is not None and not r <= bound:
                print(f"FAILED: {name} v{comp}: relative L2 {r:.4f} above {bound:g}")
                failed = True
    if plot_fk:
        path = a.plot or str(out / "loh1_fk_compare.png")
        tw = t[t <= min(t[-1], ts[-1]) + 1e-9]
        plot_traces(path, tw, plot_fk, plot_spm,
                    f"LOH.1: spm ({out.name}) vs FK, v low-passed below {a.fmax:g} Hz, "
                    f"spm frame {frame}")
        print(f"plot: {path}")
    if failed:
        sys.exit(1)


def max_l2_of(spec, name):
    """The L2 bound of station `name` from --max-l2 (None: no bound)."""
    if spec is None:
        return None
    if "=" not in spec:
        return float(spec)
    for item in spec.split(","):
        key, _, value = item.partition("=")
        if key.strip() == name:
            return float(value)
    return None


# ---------------------------------------------------------------------------------------
# selftest
# ---------------------------------------------------------------------------------------
def aki_richards_429(m, x, t, stf: Stf, alpha, beta, rho, field=0):
    """A&R (2002) eq. 4.29 for the moment tensor m (3x3, N m) at the origin, receiver at x
    (m, relative to the source), times t; field 0 displacement, 1 velocity. (3, T).
    The same terms as crates/spm-analytic/src/stokes.rs (MomentTerms)."""
    m = np.asarray(m, dtype=float)
    x = np.asarray(x, dtype=float)
    r = float(np.linalg.norm(x))
    g = x / r
    av = m @ g
    bv = m.T @ g
    gmg = g @ av
    tr = np.trace(m)
    c = 1.0 / (4 * math.pi * rho)
    k = field
    # near-field integral I(t) = int_{r/alpha}^{r/beta} tau X^{(k)}(t - tau) d tau
    xg, wg = np.polynomial.legendre.leggauss(48)
    panels = 64
    edges = np.linspace(r / alpha, r / beta, panels + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    half = 0.5 * (edges[1:] - edges[:-1])
    tau = (mid[:, None] + half[:, None] * xg[None, :]).ravel()
    wt = (half[:, None] * wg[None, :]).ravel()
    near_i = np.array([np.sum(wt * tau * stf.nth(k, tt - tau)) for tt in t])
    tp, ts = t - r / alpha, t - r / beta
    near = c * near_i / r**4
    pi_ = c * stf.nth(k, tp) / (alpha**2 * r**2)
    si = c * stf.nth(k, ts) / (beta**2 * r**2)
    pf = c * stf.nth(k + 1, tp) / (alpha**3 * r)
    sf = c * stf.nth(k + 1, ts) / (beta**3 * r)
    u = np.zeros((3, len(t)))
    for n in range(3):
        u[n] = ((15 * g[n] * gmg - 3 * g[n] * tr - 3 * bv[n] - 3 * av[n]) * near
                + (6 * g[n] * gmg - g[n] * tr - bv[n] - av[n]) * pi_
                - (6 * g[n] * gmg - g[n] * tr - bv[n] - 2 * av[n]) * si
                + g[n] * gmg * pf
                - (g[n] * gmg - av[n]) * sf)
    return u


def selftest(a):
    fails = []
    results = []

    def check(label, value, limit, cmp="<"):
        ok = value < limit if cmp == "<" else value > limit
        results.append(f"{'ok  ' if ok else 'FAIL'} {label}: {value:.3e} ({cmp} {limit:g})")
        print(results[-1], flush=True)
        if not ok:
            fails.append(label)

    fband = 4.0
    dt = 0.005
    t0 = time.time()

    # (a) whole space against A&R 4.29.
    al, be, rho = HALF["c_p"], HALF["c_s"], HALF["rho"]
    ws_layers = [(0.0, al, be, rho), (20000.0, al, be, rho), (0.0, al, be, rho)]
    sdep = 10000.0
    stf = Stf("brune", T=0.1)
    t = dt * np.arange(int(6.0 / dt) + 1)
    cases = [((3000.0, 4000.0, -2000.0), "above"), ((2500.0, -1500.0, 3000.0), "below")]
    for mname, mom in (("Mxy", {"xy": M0}), ("Mxz", {"xz": M0})):
        mt = np.zeros((3, 3))
        key = {"xy": (0, 1), "xz": (0, 2)}[next(iter(mom))]
        mt[key] = mt[key[::-1]] = M0
        for (x, y, dz), where in cases:
            recv = (x, y, sdep + dz)
            res, _ = fk_seismograms([recv], stf, t, layers=ws_layers, source_depth=sdep,
                                    moment=mom, m0=M0, npt=1024)
            u, v = res[0]
            xr = np.array([x, y, dz])
            for field, got in ((0, u), (1, v)):
                # FK's traces hold the cell averages of the rate over its step FK_DT (the
                # docstring): average A&R over the same cells (v jumps at the arrivals).
                offs = FK_DT * ((np.arange(10) + 0.5) / 10 - 0.5)
                ref = np.mean([aki_richards_429(mt, xr, t + o, stf, al, be, rho, field)
                               for o in offs], axis=0)
                e = rel_l2(np.concatenate([lowpass(got[c], fband, dt) for c in range(3)]),
                           np.concatenate([lowpass(ref[c], fband, dt) for c in range(3)]))
                check(f"(a) whole space {mname} receiver {where} ({x:g},{y:g},{dz:+g}) "
                      f"{'uv'[field]} vs A&R 4.29, rel L2 below {fband:g} Hz", e, 2e-2)
            # the static limit (step response): u at the end against A&R's static value
            ref_end = aki_richards_429(mt, xr, np.array([t[-1]]), stf, al, be, rho, 0)[:, 0]
            e = float(np.linalg.norm(u[:, -1] - ref_end) / np.linalg.norm(ref_end))
            check(f"(a) whole space {mname} {where}: static u at t = {t[-1]:g} s vs A&R", e, 1e-2)

    # (b) LOH.1 symmetries of M_xy (a short window).
    t = dt * np.arange(int(3.0 / dt) + 1)
    r = 2000.0
    pts = [(r * math.cos(math.radians(d)), r * math.sin(math.radians(d)), 0.0)
           for d in (45.0, 135.0, 0.0, 90.0)] + [(-600.0, 800.0, 0.0), (600.0, 800.0, 0.0)]
    res, _ = fk_seismograms(pts, stf, t, npt=512)
    v = [res[i][1] for i in range(len(pts))]
    peak = max(np.max(np.abs(x)) for x in v)
    check("(b) v_z(45 deg) + v_z(135 deg) over max|v|",
          np.max(np.abs(v[0][2] + v[1][2])) / peak, 1e-6)
    check("(b) v_z(45 deg) is not zero (over max|v|)", np.max(np.abs(v[0][2])) / peak, 0.05, ">")
    check("(b) v_z on the x axis over max|v|", np.max(np.abs(v[2][2])) / peak, 1e-6)
    check("(b) v_z on the y axis over max|v|", np.max(np.abs(v[3][2])) / peak, 1e-6)
    check("(b) v_x(-600,800) - v_x(600,800) over max|v|",
          np.max(np.abs(v[4][0] - v[5][0])) / peak, 1e-6)
    check("(b) v_y(-600,800) + v_y(600,800) over max|v|",
          np.max(np.abs(v[4][1] + v[5][1])) / peak, 1e-6)
    check("(b) v_z(-600,800) + v_z(600,800) over max|v|",
          np.max(np.abs(v[4][2] + v[5][2])) / peak, 1e-6)

    # (c) numerical parameters at station 10 (the most demanding offset).
    t = dt * np.arange(int(9.0 / dt) + 1)
    st10 = [STATIONS["sta10"]]
    base, npt0 = fk_seismograms(st10, stf, t)
    vb = np.concatenate([lowpass(x, fband, dt) for x in base[0][1]])
    for label, kw in (("npt x2 with images 4 -> 8", dict(npt=2 * npt0, images=8.0)),
                      ("images 4 -> 8", dict(images=8.0)),
                      ("pmax 2.5 -> 3.0", dict(pmax=3.0)), ("fk dt 0.01 -> 0.005", dict(fk_dt=0.005))):
        alt, _ = fk_seismograms(st10, stf, t, **kw)
        va = np.concatenate([lowpass(x, fband, dt) for x in alt[0][1]])
        check(f"(c) station 10, {label}: rel L2 change of v below {fband:g} Hz", rel_l2(va, vb), 2e-3)
    low, _ = fk_seismograms(st10, stf, t, pmax=1.0)
    vl = np.concatenate([lowpass(x, fband, dt) for x in low[0][1]])
    print(f"info (c) station 10, pyfk's own pmax = 1: rel L2 change {rel_l2(vl, vb):.3e} below "
          f"{fband:g} Hz (kmax / h_s = 7.5 rad/km covers the layer's waves below ~2 Hz)")

    # (d) LOH.1 against SW4's example output (see SW4_LOH1 below).
    d_checks(check, dt)

    print(f"selftest: {len(results) - len(fails)} passed, {len(fails)} failed "
          f"({time.time() - t0:.0f} s)")
    if fails:
        sys.exit(1)


# Numbers read off SW4's LOH.1 example output (geodynamics/sw4,
# examples/llnl-cig-tutorial/LOH-1/LOH.1-h50.out/sta10.txt, SW4 at h = 50 m: Gaussian moment
# omega = 16.6667 rad/s, t0 = 0.36 s, M_xy = 1e18 N m, displacement in m, z down, sampled
# every 0.008388 s): the extreme of the first P pulse (t in [1.9, 2.26] s) of each component,
# (value, time). A Gaussian moment's displacement is the Gaussian rate's velocity (SW4's
# "the Gaussian time function gives the velocities directly").
SW4_STA10_P = {"x": (0.42202, 2.1808), "y": (0.58824, 2.1892), "z": (-0.82633, 2.1808)}


def d_checks(check, dt):
    stf = Stf("gaussian-moment", omega=16.6667, t0=0.36)
    dt = 0.001
    t = dt * np.arange(int(9.0 / dt) + 1)
    res, _ = fk_seismograms([STATIONS["sta10"]], stf, t)
    u = res[0][0]
    w = (t >= 1.9) & (t <= 2.26)
    for c, comp in enumerate(COMPONENTS):
        pv, pt = SW4_STA10_P[comp]
        j = int(np.argmax(np.abs(u[c][w])))
        val, at = u[c][w][j], t[w][j]
        check(f"(d) sta10 u{comp} first P pulse (Gaussian moment): FK {val:+.5f} m at {at:.4f} s,"
              f" SW4 h=50 {pv:+.5f} at {pt:.4f} s: relative difference", abs(val - pv) / abs(pv),
              0.03)
        check(f"(d) sta10 u{comp} first P pulse: time difference (s)", abs(at - pt), 0.0101)


def main():
    argv = sys.argv[1:]
    if argv and argv[0] in ("compare", "selftest", "compute"):
        cmd, argv = argv[0], argv[1:]
    else:
        cmd = "compute"
    if cmd == "compute":
        p = argparse.ArgumentParser(prog="loh1_fk.py [compute]",
                                    description="FK (pyfk) seismograms of LOH.1")
        p.add_argument("--out", default="loh1_fk.npz")
        p.add_argument("--dt", type=float, default=0.005, help="output step (s)")
        p.add_argument("--t-end", type=float, default=9.0, help="last output time (s)")
        p.add_argument("--stf", choices=("brune", "gaussian", "gaussian-moment"), default="brune")
        p.add_argument("--T", type=float, default=0.1, help="brune: time constant (s)")
        p.add_argument("--omega", type=float, help="gaussian: omega (rad/s)")
        p.add_argument("--f0", type=float, help="gaussian: omega = 2 pi f0 (Hz)")
        p.add_argument("--t0", type=float, help="delay (s); gaussian default 6/omega, brune 0")
        p.add_argument("--m0", type=float, default=M0, help="M_xy (N m)")
        p.add_argument("--receiver", action="append", type=parse_receiver,
                       help="NAME,X,Y[,DEPTH]: m from the epicentre, depth below the surface")
        p.add_argument("--no-stations", action="store_true", help="only the --receiver ones")
        p.add_argument("--frame", choices=("z-down", "z-up"), default="z-down",
                       help="spm's z: z-down (free z_min, the default) or z-up (free z_max)")
        p.add_argument("--plot", help="PNG of the velocities")
        p.add_argument("--fk-dt", type=float, help=f"FK step (default {FK_DT}; any --dt is served by the exact convolution)")
        p.add_argument("--fk-npt", type=int, help="FK samples (default: 2 x the window)")
        p.add_argument("--fk-dk", type=float, default=FK_DK)
        p.add_argument("--fk-pmax", type=float, default=FK_PMAX)
        cmd_compute(p.parse_args(argv))
    elif cmd == "compare":
        p = argparse.ArgumentParser(prog="loh1_fk.py compare")
        p.add_argument("--spm", required=True, help="spm run directory")
        p.add_argument("--fk", required=True, help="npz from loh1_fk.py compute")
        p.add_argument("--fmax", type=float, default=1.0, help="low-pass (Hz)")
        p.add_argument("--spm-field", choices=("v", "u"), default="v",
                       help="spm's quantity compared with FK's v (u: a gaussian-moment "
                            "run's displacement against FK's gaussian rate)")
        p.add_argument("--plot", help="PNG (default SPM/loh1_fk_compare.png)")
        p.add_argument("--max-l2", help="exit 1 if a relative L2 exceeds it: one number for "
                       "every station, or NAME=X,NAME=X per station")
        cmd_compare(p.parse_args(argv))
    else:
        p = argparse.ArgumentParser(prog="loh1_fk.py selftest")
        selftest(p.parse_args(argv))


if __name__ == "__main__":
    main()
