//! A manufactured solution in a smoothly varying medium: `galerkin` converges at order ≥ 1.5
//! with λ(x), μ(x), ρ(x) from a gridded model (`material.model`).
//!
//! u(x, t) = a(x) cos(ωt) on the free box [0, 1]³, a the two plane waves of the homogeneous
//! test (`unit::galerkin`), in the medium of density, P and S speeds linear in x —
//! ρ = 1 + 0.4x − 0.2y + 0.3z, c_p = 2.2 + 0.5x − 0.3y + 0.4z, c_s = 1 + 0.3x + 0.2y − 0.25z
//! (μ = ρc_s² from 0.73 to 2.7, λ from 0.58 to 12.6) — which a model of 2³ nodes holds exactly (trilinear
//! interpolation reproduces a linear field). The body force ρü − ∇·σ and the face tractions
//! σ·n are written in closed form here, ∇·σ by the product rule,
//! ∇·σ = (tr ε)∇λ + λ∇(tr ε) + 2ε∇μ + 2μ ∇·ε, independently of every operator.

use super::common::{scratch, write_model_npz};
use spm::assembly::galerkin::{self, Rk};
use spm::assembly::{assemble_scene, AssemblyParams, CubicSpline};
use spm::core::{Mat3, Par, Vec3};
use spm::scene::surface::FaceRect;
use spm::scene::{Face, SceneSpec};

const WAVES: [([f64; 3], [f64; 3], f64); 2] = [
    ([1.0, 0.5, -0.3], [2.1, 1.1, 1.4], 0.3),
    ([-0.4, 0.8, 0.6], [0.8, -1.7, 2.2], 1.1),
];
const OMEGA: f64 = 2.0;

/// (value, gradient) of ρ, c_p, c_s.
fn speeds(x: &Vec3) -> [(f64, Vec3); 3] {
    let lin = |c: f64, g: [f64; 3]| (c + Vec3::from(g).dot(x), Vec3::from(g));
    [
        lin(1.0, [0.4, -0.2, 0.3]),
        lin(2.2, [0.5, -0.3, 0.4]),
        lin(1.0, [0.3, 0.2, -0.25]),
    ]
}

/// λ, μ, ρ and the gradients of λ and μ (λ = ρ(c_p² − 2c_s²), μ = ρc_s²).
fn moduli(x: &Vec3) -> (f64, f64, f64, Vec3, Vec3) {
    let [(rho, g_rho), (cp, g_cp), (cs, g_cs)] = speeds(x);
    let lambda = rho * (cp * cp - 2.0 * cs * cs);
    let mu = rho * cs * cs;
    let g_lambda =
        g_rho * (cp * cp - 2.0 * cs * cs) + (g_cp * (2.0 * cp) - g_cs * (4.0 * cs)) * rho;
    let g_mu = g_rho * (cs * cs) + g_cs * (2.0 * rho * cs);
    (lambda, mu, rho, g_lambda, g_mu)
}

fn a(x: &Vec3) -> Vec3 {
    WAVES
        .iter()
        .map(|(amp, k, ph)| Vec3::from(*amp) * (Vec3::from(*k).dot(x) + ph).sin())
        .sum()
}

/// ε(a) at x.
fn strain(x: &Vec3) -> Mat3 {
    let g: Mat3 = WAVES
        .iter()
        .map(|(amp, k, ph)| {
            let (amp, k) = (Vec3::from(*amp), Vec3::from(*k));
            amp * k.transpose() * (k.dot(x) + ph).cos()
        })
        .sum();
    (g + g.transpose()) * 0.5
}

fn stress(x: &Vec3) -> Mat3 {
    let (lambda, mu, ..) = moduli(x);
    let e = strain(x);
    e * (2.0 * mu) + Mat3::identity() * (lambda * e.trace())
}

/// −ρω²a − ∇·σ(a) (the spatial factor of the body force per unit volume).
fn body(x: &Vec3) -> Vec3 {
    let (lambda, mu, rho, g_lambda, g_mu) = moduli(x);
    let e = strain(x);
    // ∇(tr ε) and ∇·ε of the plane waves.
    let (mut grad_tr, mut div_e) = (Vec3::zeros(), Vec3::zeros());
    for (amp, k, ph) in WAVES {
        let (amp, k) = (Vec3::from(amp), Vec3::from(k));
        let s = (k.dot(x) + ph).sin();
        grad_tr -= k * (amp.dot(&k) * s);
        div_e -= (amp * k.dot(&k) + k * amp.dot(&k)) * (0.5 * s);
    }
    let div_sigma = g_lambda * e.trace() + grad_tr * lambda + e * g_mu * 2.0 + div_e * (2.0 * mu);
    -a(x) * (rho * OMEGA * OMEGA) - div_sigma
}

/// ü = L u + g cos(ωt) (L holds each particle's ρ: the operator density is 1).
struct Forced<'a> {
    l: &'a spm::core::BlockCsr,
    g: &'a [f64],
}

impl spm::time::SecondOrderSystem for Forced<'_> {
    fn dofs(&self) -> usize {
        self.g.len()
    }
    fn apply(&self, u: &[f64], out: &mut [f64]) {
        self.l.mul_vec(u, out, Par::Rayon);
    }
    fn add_forcing(&self, t: f64, out: &mut [f64]) {
        let c = (OMEGA * t).cos();
        out.iter_mut().zip(self.g).for_each(|(o, g)| *o += g * c);
    }
    fn has_filter(&self) -> bool {
        false
    }
}

/// The relative L2 error of the nodal values at t = 1 on the n³ lattice, stepped with the
/// scene's generalized-α at `time.safety` · Δt_c from the exact u⁰ and v⁰ = 0.
fn varying_error(model: &str, n: usize) -> f64 {
    let sets = [
        "formulation.variant=galerkin".to_string(),
        format!("lattice.n={n}"),
        "domain.max=[1,1,1]".into(),
        "boundary={}".into(),
        format!("material={{model={model:?}}}"),
        "loads=[]".into(),
        "receivers=[]".into(),
        "reference.kind=none".into(),
    ];
    let spec = SceneSpec::parse_with_overrides(spm::scene::spec::DEFAULT_SCENE_TOML, &sets)
        .unwrap()
        .with_model(std::path::Path::new("."))
        .unwrap();
    let (p, ops) = assemble_scene(&spec, AssemblyParams::default()).unwrap();
    assert_eq!(spec.operator_density().unwrap(), 1.0);
    // The force per unit volume: the body force at the particles and ∫ψ_I σ·n dS / V_I.
    let mut f: Vec<f64> = p
        .positions
        .iter()
        .flat_map(|x| {
            let b = body(x);
            [b.x, b.y, b.z]
        })
        .collect();
    let rk = Rk::of(&spec);
    let rect = FaceRect {
        u: [0.0, 1.0],
        v: [0.0, 1.0],
    };
    for face in Face::ALL {
        let normal = face.normal();
        let t = |x: &Vec3| stress(x) * normal;
        let y = galerkin::traction_forcing(&p, &CubicSpline, ops.h, face, &rect, &t, rk).unwrap();
        f.iter_mut().zip(&y).for_each(|(a, b)| *a += b);
    }
    // ü = L u + ρ^{-1/2} R ρ^{-1/2} f, as L = −ρ^{-1/2} R ρ^{-1/2} V⁻¹K (ρ_I its cell's mean).
    let rho = galerkin::cell_densities(&p, &spec.material_field().unwrap()).unwrap();
    let scaled: Vec<f64> = f
        .iter()
        .enumerate()
        .map(|(k, v)| v / rho[k / 3].sqrt())
        .collect();
    let free = galerkin::transmitting_points(&p, &spec.boundary);
    let r = galerkin::Reciprocal::new(&p, spec.formulation.reciprocal_mass, &free).apply(&scaled);
    let g: Vec<f64> = r
        .iter()
        .enumerate()
        .map(|(k, v)| v / rho[k / 3].sqrt())
        .collect();
    let scheme = spm::run::scheme_of(&spec);
    let crit = spm::spectra::critical::critical_step(&ops.system, 1.0, 1e-4, 400, Par::Rayon)
        .for_scheme(scheme);
    let steps = (1.0 / (spec.time.safety * crit.dt_critical)).ceil() as usize;
    let exact = |t: f64| -> Vec<f64> {
        p.positions
            .iter()
            .flat_map(|x| {
                let u = a(x) * (OMEGA * t).cos();
                [u.x, u.y, u.z]
            })
            .collect()
    };
    let sys = Forced {
        l: &ops.system,
        g: &g,
    };
    let mut it = spm::time::Integrator::new(scheme, 1.0 / steps as f64, g.len());
    let mut s = it.start(&sys, exact(0.0), &vec![0.0; g.len()]);
    for _ in 0..steps {
        it.step(&sys, &mut s).unwrap();
    }
    let e = exact(1.0);
    let num: f64 = s.u.iter().zip(&e).map(|(u, v)| (u - v) * (u - v)).sum();
    let den: f64 = e.iter().map(|v| v * v).sum();
    (num / den).sqrt()
}

#[test]
fn a_manufactured_solution_in_a_varying_medium_converges_for_galerkin() {
    let dir = scratch("varying-media");
    let path = dir.join("linear.npz");
    let ax = [0.0, 1.0];
    write_model_npz(&path, [&ax, &ax, &ax], |x| {
        speeds(&Vec3::from(x)).map(|(v, _)| v)
    });
    let model = path.to_str().unwrap();
    let ns = [7, 11, 15];
    let e: Vec<f64> = ns.iter().map(|&n| varying_error(model, n)).collect();
    let order =
        |i: usize| (e[i] / e[i + 1]).ln() / ((ns[i + 1] - 1) as f64 / (ns[i] - 1) as f64).ln();
    eprintln!(
        "manufactured, varying medium, relative L2 at t = 1: {e:.4?} (orders {:.2}, {:.2})",
        order(0),
        order(1)
    );
    for i in 0..2 {
        assert!(order(i) >= 1.5, "order {} on {ns:?}: {e:?}", order(i));
    }
    // Measured 0.4356, 0.1580, 0.0809 (orders 1.99, 1.99). The bound is 10 % above the
    // 15³ value: the power iteration's 1e-4 on Δt_c moves the step count by at most one
    // (under 2 % of the ~60 steps), so a rise beyond it is a change of the operators or
    // the forcing, not of the time step.
    assert!(e[2] < 0.089, "error at 15³: {}", e[2]);
}
