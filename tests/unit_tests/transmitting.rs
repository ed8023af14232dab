//! How well galerkin's transmitting faces absorb: the reflection coefficient of a plane P
//! and S wave at normal incidence on a transmitting face, and the late-time residual of the
//! Lamb test at x5 (what its transmitting faces send back after the Rayleigh pulse).
//!
//! **The plane waves.** galerkin refuses mirror faces, so the 1-D columns of the paper's
//! scenes (`column_p.toml`, `column_s.toml`) are not available; the plane wave is made by a
//! slab instead: a uniform traction T f(t) over the whole free top face z = 0 (f the
//! triangle rising to 1 at P = 1, back to 0 at 2P), free lateral faces, the bottom z = D
//! transmitting, a receiver on the axis at depth z. Away from the lateral faces the wave is
//! d'Alembert's v(z, t) = T f(t − z/c)/(ρc). With L = cP (the pulse's half length), z = L and
//! D = 3L, in every case the incident pulse passes the receiver over t ∈ [1, 3], the bottom's
//! reflection arrives over [5, 7] ((2D − z)/c = 5P) and its own reflection from the free top
//! face from 7 on ((2D + z)/c). The reflection coefficient is
//! R = max |v − v_exact| over the reflected window [4.5, 7] / (T/(ρc)), where v_exact, the
//! incident pulse, is zero: the window holds the reflection and whatever of the incident
//! pulse's dispersive tail is still there. The lattice has `ppw` points per wavelength
//! 2Pc of the pulse's dominant frequency 1/(2P) (dx = 2L/ppw).
//!
//! - S (λ = μ = ρ = 1, c_s = 1, traction [1, 0, 0]): the slab is wide in x (26 = 13 L each
//!   side of the axis: the earliest lateral-face arrival, a P wave from the top edge, reaches
//!   the receiver at √(13² + z²)/√3 = 7.53 (S) and 7.57 (P) > 7) and 4 dx thin in y: a plane S wave polarised
//!   along x has zero traction on the y faces (σ·e_y = 0), so free y faces are exact.
//! - P (traction [0, 0, 1], c_p = √3): on a lateral face a plane P wave has σ_nn = λ ε_zz, so
//!   with λ = μ = 1 the slab must be wide in x and y (26 × 26: 48 373 particles at 8 ppw,
//!   30 s). With λ = 0, μ = 1.5, ρ = 1 the P speed is the same √3 and every free lateral face
//!   is exact, so the test uses that material on the S slab's shape (x wide, y 4 dx thin).
//!   Measured at 8 ppw with Δt = 0.10451 in all three: R = 0.011082 (λ = μ, 26 × 26),
//!   0.011076 (λ = μ, 39 × 39, 107 653 particles) and 0.011115 here (0.011105 at this slab's
//!   own default Δt, 0.10454).
//!
//! A y width of 8 dx instead of 4 moves R by 0.3 % (P, 8 ppw) and 0.2 % (S, 12 ppw). Free
//! lateral faces perturb less than transmitting ones: on the thin slabs transmitting y faces
//! damp the wave itself (incident peak 0.52 for P, 0.21 for S), and transmitting x faces on
//! slabs too narrow for a clean window give R = 0.0997 against free faces' 0.0117 (S, 12
//! ppw, width 20) and 0.210 against 0.0111 (P, 8 ppw, width 12).
//!
//! Measured (the default galerkin: h/dx 0.65, reciprocal mass 0.13, generalized-α at
//! 0.65 Δt_c; R at W = 26 / W = 39 in x at the same Δt; "reflection only" is
//! max |v(D = 3L) − v(D = 6L)| over the window, the same run with the bottom twice as deep,
//! and "tail" max |v(D = 6L) − v_exact| there):
//!
//! | wave | ppw | R (W 26 / 39) | reflection only | tail | lumped mass (γ = 0): R / refl. |
//! |---|---|---|---|---|---|
//! | P | 8 | 0.011105 / 0.011105 | 0.011081 | 0.00028 | 0.0039 / 0.0039 |
//! | P | 12 | 0.0035749 / 0.0035749 | 0.0035727 | 0.00003 | 0.0021 / 0.0021 |
//! | P | 16 | 0.0018803 / 0.0018803 | 0.0018811 | 0.0000035 | 0.0011 / 0.0011 |
//! | S | 8 | 0.022439 / 0.022439 | 0.019212 | 0.012 | 0.013 / 0.010 |
//! | S | 12 | 0.011392 / 0.011392 | 0.011100 | 0.0012 | 0.0060 / 0.0049 |
//! | S | 16 | 0.0066313 / 0.0066313 | 0.0066423 | 0.0005 | 0.0034 / 0.0035 |
//!
//! The residual is the reflected pulse, not the incident pulse's tail, from 12 ppw on (P
//! from 8): it starts with the reflection's arrival and vanishes in the run with the deeper
//! bottom. The P reflection is shaped like the time derivative of the incident pulse
//! (positive while it rises, negative while it falls, largest at t ≈ 6.2, and a small
//! negative lobe ≈ 0.4P before the geometric arrival); the S reflection sits at the
//! triangle's three corners with weights ≈ +1 : −2 : +1 (largest just after the peak's
//! corner, t ≈ 6.15). At 8 ppw the S residual is half tail (the S pulse still rings at
//! 0.012 1.5P–4P after it has passed). The tests pin P at 8 and 12 ppw and S at 12 ppw.
//!
//! **Lamb.** After the Rayleigh pulse has passed x5 (t ≈ 2–4) the exact v_z there is zero, so
//! the RMS of v_z over t ∈ [6, 10] is what the transmitting faces reflect: relative to the
//! exact peak |v_z| at x5, with the recorded trace resampled onto the exact trace's grid
//! (0.005) by the natural cubic spline of the error metrics, 0.0919 at 15³ and 0.0394 at 29³
//! (linear interpolation gives 0.0906 and 0.0393). The runs are `unit::accuracy`'s.

use super::common::read_csv;
use spm::run::{run, RunOptions, Summary};
use spm::scene::spec::{SceneSpec, DEFAULT_SCENE_TOML};
use std::path::PathBuf;

/// Relative tolerance of a pinned value. The runs are deterministic (thread count does not
/// matter); what moves them is rounding-level changes of the assembly and of the automatic
/// step (0.65 of a critical step estimated by power iteration to ~1e-4; a 0.35 % change of
/// Δt moved R by 0.3 % at S, 8 ppw). A change of the dashpots, the mass or the integrator moves R by far more (the
/// lumped mass: 0.0039 against 0.0111 at P, 8 ppw).
const PINNED_TOLERANCE: f64 = 0.03;

/// The reflected window [t1 − P/2, t1 + 2P], t1 = (2D − z)/c = 5P, and the interval of the
/// reflected pulse itself.
const REFLECTED_WINDOW: [f64; 2] = [4.5, 7.0];
const REFLECTED_PULSE: [f64; 2] = [5.0, 7.0];
/// The incident pulse at the receiver, [z/c, z/c + 2P] = [1, 3], with P/2 either side.
const INCIDENT_WINDOW: [f64; 2] = [0.5, 3.5];

#[derive(Clone, Copy, Debug)]
enum Wave {
    P,
    S,
}

impl Wave {
    /// The wave speed: √3 for P (λ + 2μ = 3 in both materials), 1 for S.
    fn c(self) -> f64 {
        match self {
            Wave::P => 3f64.sqrt(),
            Wave::S => 1.0,
        }
    }
    /// The column of the loaded velocity component in `receivers/NAME.csv` (t,ux,uy,uz,vx,vy,vz).
    fn column(self) -> usize {
        match self {
            Wave::P => 6,
            Wave::S => 4,
        }
    }
}

/// `overrides` on the embedded (galerkin) scene, run quietly into scratch directory `name`.
fn run_scene(name: &str, overrides: &[String]) -> (Summary, PathBuf) {
    let spec = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, overrides)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let out = super::common::scratch(name);
    let mut opts = RunOptions::new(&out);
    opts.quiet = true;
    (run(&spec, &opts).unwrap(), out)
}

/// The slab of the module doc for `wave` at `ppw` points per wavelength, the bottom at depth
/// `depth`·L, the step `dt` (`None`: the default, 0.65 Δt_c). Returns the receiver's time
/// and loaded velocity component in units of d'Alembert's amplitude T/(ρc), and the summary.
fn plane_wave(
    name: &str,
    wave: Wave,
    ppw: usize,
    depth: usize,
    dt: Option<f64>,
) -> (Vec<f64>, Vec<f64>, Summary) {
    let c = wave.c();
    let l = c; // L = cP, P = 1
    let dx = 2.0 * l / ppw as f64;
    // 26 wide in x (13 either side of the axis: 13 L for S, 7.5 L for P), 4 dx in y, depth·L
    // deep; the receiver at depth L on the axis, on a particle.
    let nx = 2 * (13.0 / dx).round() as usize + 1;
    let (ny, nz) = (5, depth * ppw / 2 + 1);
    let (wx, wy, d) = (
        (nx - 1) as f64 * dx,
        (ny - 1) as f64 * dx,
        (nz - 1) as f64 * dx,
    );
    let traction = match wave {
        Wave::P => "[0,0,1]",
        Wave::S => "[1,0,0]",
    };
    let mut o: Vec<String> = vec![
        format!("domain.max=[{wx:?},{wy:?},{d:?}]"),
        format!("lattice.n=[{nx},{ny},{nz}]"),
        "boundary.x_min=\"free\"".into(),
        "boundary.x_max=\"free\"".into(),
        "boundary.y_min=\"free\"".into(),
        "boundary.y_max=\"free\"".into(),
        "boundary.z_min=\"free\"".into(),
        "boundary.z_max=\"transmitting\"".into(),
        format!(
            "loads=[{{type=\"traction\",face=\"z_min\",min=[0,0,0],max=[{wx:?},{wy:?},0],\
             traction={traction},time={{type=\"triangle\",peak_time=1.0}}}}]"
        ),
        format!(
            "receivers=[{{name=\"axis\",position=[{:?},{:?},{l:?}]}}]",
            wx / 2.0,
            wy / 2.0
        ),
        "reference.kind=\"none\"".into(),
        "output.plots=false".into(),
        "time.duration=7.25".into(),
    ];
    if let Wave::P = wave {
        // λ + 2μ = 3 as for λ = μ = 1, and σ_xx = σ_yy = λ ε_zz = 0: free lateral faces are
        // exact for the plane P wave.
        o.push("material.lambda=0".into());
        o.push("material.mu=1.5".into());
    }
    if let Some(dt) = dt {
        o.push(format!("time.dt={dt:?}"));
    }
    let (summary, out) = run_scene(name, &o);
    let rows = read_csv(&out.join("receivers/axis.csv"));
    let t = rows.iter().map(|r| r[0]).collect();
    let v = rows.iter().map(|r| r[wave.column()] * c).collect();
    (t, v, summary)
}

/// d'Alembert's incident pulse at the receiver in units of T/(ρc): f(t − z/c), z/c = P = 1.
fn incident(t: f64) -> f64 {
    (1.0 - (t - 2.0).abs()).max(0.0)
}

fn within(t: f64, w: [f64; 2]) -> bool {
    t >= w[0] && t <= w[1]
}

/// What one trace measures.
#[derive(Debug)]
struct Measured {
    /// max |v − v_exact| over the reflected window / (T/(ρc)).
    r: f64,
    /// Where that maximum is.
    t_r: f64,
    /// ‖v‖ / ‖v_exact‖ over the incident window (the pulse's RMS amplitude against d'Alembert's).
    l2_ratio: f64,
    /// ∫ t v dt / ∫ v dt over the incident window, against z/c + P = 2 (the arrival: c).
    centroid: f64,
    /// max v over the incident window / (T/(ρc)).
    peak: f64,
}

fn measure(t: &[f64], v: &[f64]) -> Measured {
    let mut m = Measured {
        r: 0.0,
        t_r: f64::NAN,
        l2_ratio: 0.0,
        centroid: 0.0,
        peak: f64::NEG_INFINITY,
    };
    let (mut vv, mut ee, mut tv, mut sv) = (0.0, 0.0, 0.0, 0.0);
    for (&t, &v) in t.iter().zip(v) {
        let e = incident(t);
        if within(t, REFLECTED_WINDOW) && (v - e).abs() > m.r {
            m.r = (v - e).abs();
            m.t_r = t;
        }
        if within(t, INCIDENT_WINDOW) {
            vv += v * v;
            ee += e * e;
            tv += t * v;
            sv += v;
            m.peak = m.peak.max(v);
        }
    }
    m.l2_ratio = (vv / ee).sqrt();
    m.centroid = tv / sv;
    m
}

/// The checks every plane-wave run passes: the incident pulse is d'Alembert's (RMS amplitude
/// within 3 %, measured 0.989–1.002; arrival centroid within 0.01 P of z/c + P = 2P, i.e. the
/// wave speed within 1 %, measured 0.0004–0.0011 P off; peak within 12 %,
/// measured 0.898 at P 8 ppw to 0.952 at S 12 ppw: the triangle's corner is rounded by the
/// lattice), and the window's largest residual lies in the reflected pulse's own interval
/// [(2D − z)/c, (2D − z)/c + 2P] (a leftover of the incident pulse would sit at the window's
/// start); then R pinned to `pinned` within [`PINNED_TOLERANCE`] and below `ceiling`.
fn check(label: &str, m: &Measured, pinned: f64, ceiling: f64) {
    eprintln!("{label}: {m:?}");
    assert!(
        (m.l2_ratio - 1.0).abs() <= 0.03,
        "{label}: incident RMS amplitude {} of d'Alembert's",
        m.l2_ratio
    );
    assert!(
        (m.centroid - 2.0).abs() <= 0.01,
        "{label}: incident centroid at t = {}, d'Alembert's at 2",
        m.centroid
    );
    assert!(
        m.peak > 0.88 && m.peak <= 1.0,
        "{label}: incident peak {} of T/(ρc)",
        m.peak
    );
    assert!(
        within(m.t_r, REFLECTED_PULSE),
        "{label}: the residual's maximum at t = {} is outside the reflected pulse {REFLECTED_PULSE:?}",
        m.t_r
    );
    assert!(
        (m.r / pinned - 1.0).abs() <= PINNED_TOLERANCE,
        "{label}: R = {} against the pinned {pinned}",
        m.r
    );
    assert!(m.r < ceiling, "{label}: R = {} above {ceiling}", m.r);
}

/// P at normal incidence, 8 and 12 points per wavelength: R = 0.011105 and 0.0035749 (module
/// doc). Ceilings: 2 % at 8 ppw, 0.5 % at 12 ppw — a dashpot that absorbs a resolved plane
/// wave to better than a percent. At 8 ppw the same slab with the bottom at 6L instead of 3L
/// (the same Δt) separates the reflection from the incident pulse's tail: the difference of
/// the two traces over the window is R to 0.2 % (measured 0.011081; allowed 2 %), and the
/// deep slab's own residual there, the tail, is 0.00028 (2.5 % of R; allowed 10 %).
#[test]
fn a_plane_p_wave_reflects_about_one_percent_at_8_points_per_wavelength() {
    let (t, v, s) = plane_wave("transmitting-p8", Wave::P, 8, 3, None);
    let m = measure(&t, &v);
    check("P, 8 ppw", &m, 0.011105, 0.02);

    let (t_deep, v_deep, _) = plane_wave("transmitting-p8-deep", Wave::P, 8, 6, Some(s.dt));
    let (mut reflection, mut tail) = (0.0f64, 0.0f64);
    for i in 0..t.len().min(t_deep.len()) {
        assert_eq!(t[i], t_deep[i], "the two runs share their steps");
        if within(t[i], REFLECTED_WINDOW) {
            reflection = reflection.max((v[i] - v_deep[i]).abs());
            tail = tail.max((v_deep[i] - incident(t[i])).abs());
        }
    }
    eprintln!("P, 8 ppw: reflection only {reflection}, tail {tail}");
    assert!(
        (reflection / m.r - 1.0).abs() <= 0.02,
        "reflection only {reflection} against R = {}",
        m.r
    );
    assert!(tail <= 0.1 * m.r, "tail {tail} against R = {}", m.r);

    let (t, v, _) = plane_wave("transmitting-p12", Wave::P, 12, 3, None);
    let m12 = measure(&t, &v);
    check("P, 12 ppw", &m12, 0.0035749, 0.005);
}

/// S at normal incidence, 12 points per wavelength: R = 0.011392 (reflection only 0.011100,
/// the incident pulse's tail 0.0012 there; module doc). Ceiling 2 %.
#[test]
fn a_plane_s_wave_reflects_about_one_percent_at_12_points_per_wavelength() {
    let (t, v, _) = plane_wave("transmitting-s12", Wave::S, 12, 3, None);
    check("S, 12 ppw", &measure(&t, &v), 0.011392, 0.02);
}

/// The RMS of v_z over t ∈ [6, 10] at x5 of a run of the default scene (the runs of
/// `unit::accuracy`), the recorded trace resampled onto the exact trace's grid by the natural
/// cubic spline of the error metrics, relative to the exact peak |v_z| at x5; and the exact
/// trace's largest |v_z| over the same window relative to that peak (so that the RMS is the
/// error).
fn lamb_late_rms(run: &str) -> (f64, f64) {
    let (s, out) = &super::accuracy::runs()[run];
    let exact = read_csv(&out.join("analytic/x5.csv"));
    let rec = read_csv(&out.join("receivers/x5.csv"));
    let ds = s.comparison.unwrap().sample_interval;
    let t: Vec<f64> = rec.iter().map(|r| r[0]).collect();
    let vz: Vec<f64> = rec.iter().map(|r| r[6]).collect();
    let end = exact.last().unwrap()[0];
    let v = spm::signal::resample(&t, &vz, ds, end).unwrap();
    let peak = exact.iter().fold(0.0f64, |m, r| m.max(r[2].abs()));
    let late: Vec<usize> = (0..exact.len())
        .filter(|&k| exact[k][0] >= 6.0 && exact[k][0] <= 10.0 + 1e-9)
        .collect();
    assert_eq!(
        late.len(),
        801,
        "the exact trace's grid covers [6, 10] at 0.005"
    );
    let sum: f64 = late.iter().map(|&k| v[k] * v[k]).sum();
    let exact_late = late.iter().fold(0.0f64, |m, &k| m.max(exact[k][2].abs()));
    ((sum / late.len() as f64).sqrt() / peak, exact_late / peak)
}

/// The Lamb test's default scene (galerkin, 15³): the late RMS at x5 is 0.0919 of the peak
/// (pinned ±3 %: it is the RMS of 801 interpolated samples, as stable as the README's
/// errors), below a ceiling of 0.10; the exact v_z there is zero (allowed 1e-3 of the peak).
#[test]
fn the_lamb_late_time_residual_at_x5_is_nine_percent_at_15() {
    let (rms, exact) = lamb_late_rms("galerkin 15³ (default)");
    eprintln!("Lamb 15³: late RMS at x5 {rms}, exact {exact}");
    assert!(
        exact <= 1e-3,
        "the exact v_z at x5 over [6, 10]: {exact} of the peak"
    );
    assert!(
        (rms / 0.0919 - 1.0).abs() <= PINNED_TOLERANCE,
        "late RMS {rms} against the pinned 0.0919"
    );
    assert!(rms < 0.10);
}

/// The same at 29³: 0.0394 of the peak (pinned ±3 %, ceiling 0.05); the reflection falls by
/// 2.3× from 15³ (asserted ≥ 2).
#[test]
fn the_lamb_late_time_residual_at_x5_is_four_percent_at_29() {
    let (rms, exact) = lamb_late_rms("galerkin 29³");
    eprintln!("Lamb 29³: late RMS at x5 {rms}, exact {exact}");
    assert!(
        exact <= 1e-3,
        "the exact v_z at x5 over [6, 10]: {exact} of the peak"
    );
    assert!(
        (rms / 0.0394 - 1.0).abs() <= PINNED_TOLERANCE,
        "late RMS {rms} against the pinned 0.0394"
    );
    assert!(rms < 0.05 && 0.0919 / rms >= 2.0);
}
