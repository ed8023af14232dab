//! The discrete energy of central differences,
//! E^{n+½} = ½ Σ m ((uⁿ⁺¹ − uⁿ)/Δt)² − ½ Σ m uⁿ⁺¹ (A uⁿ), m = ρ V per unknown, A = L/ρ:
//! exactly conserved by undamped, unfiltered central differences when M A is symmetric
//! negative semi-definite. The paper's L is not symmetric, so E is tracked, not expected to
//! be conserved. With `galerkin`'s reciprocal mass the mass is ρ V P⁻¹ V (P = V − γ dx² D,
//! solved by conjugate gradients), the matrix for which the same E is the invariant.
//!
//! With generalized-α the log is the energy of the level itself,
//! Eⁿ⁺¹ = ½ Σ m (vⁿ⁺¹)² − ½ Σ m uⁿ⁺¹ (A uⁿ⁺¹), which that scheme dissipates (by design, at
//! the top of the spectrum), so it is not conserved even for a symmetric M A.

use crate::recorder::Sink;
use crate::{EnergySummary, RunError};
use spm_time::State;
use std::path::Path;

const HEADER: &str = "t,kinetic,potential,total";

pub(crate) struct EnergyLog {
    sink: Sink,
    pub(crate) every: u64,
    mass: Vec<f64>,
    /// √ρ per dof where the density varies (the symmetric mass of a heterogeneous scene).
    sqrt_rho: Option<Vec<f64>>,
    totals: Vec<f64>,
    /// `galerkin` with a reciprocal mass: the mass is ρ V P⁻¹ V (docs/galerkin.md), and
    /// the cell volumes.
    reciprocal: Option<(spm_assembly::galerkin::Reciprocal, Vec<f64>)>,
}

/// What a checkpoint keeps of an energy log.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct EnergyState {
    len: u64,
    totals: Vec<f64>,
}

impl EnergyState {
    /// The length of `energy.csv` the checkpoint recorded.
    pub(crate) fn len(&self) -> u64 {
        self.len
    }
}

impl EnergyLog {
    /// A log at `path`; a resumed run passes `create = false` and then `restore`s it.
    pub(crate) fn new(
        path: &Path,
        every: u64,
        volume: &[f64],
        rho: &[f64],
        create: bool,
        reciprocal: Option<spm_assembly::galerkin::Reciprocal>,
    ) -> Result<Self, RunError> {
        Ok(Self {
            sink: if create {
                Sink::create(path.to_path_buf(), HEADER)?
            } else {
                Sink::placeholder(path.to_path_buf())
            },
            every,
            mass: volume
                .iter()
                .zip(rho)
                .flat_map(|(&v, &r)| [r * v; 3])
                .collect(),
            totals: vec![],
            reciprocal: reciprocal.map(|r| (r, volume.to_vec())),
            sqrt_rho: rho
                .iter()
                .any(|&r| r != rho[0])
                .then(|| rho.iter().flat_map(|r| [r.sqrt(); 3]).collect()),
        })
    }

    pub(crate) fn state(&self) -> EnergyState {
        EnergyState {
            len: self.sink.len(),
            totals: self.totals.clone(),
        }
    }

    pub(crate) fn restore(&mut self, path: &Path, st: EnergyState) -> Result<(), RunError> {
        self.sink = Sink::resume(path.to_path_buf(), st.len)?;
        self.totals = st.totals;
        Ok(())
    }

    /// Whether the step to n + 1 = `step` is sampled.
    pub(crate) fn due(&self, step: u64) -> bool {
        (step - 1) % self.every == 0
    }

    /// After the step to n + 1 = `s.step` (s.u_prev = uⁿ, s.u = uⁿ⁺¹), for case q of k
    /// (dof-major): central differences (`s.v` empty) with `work` = A uⁿ, generalized-α with
    /// `work` = A uⁿ⁺¹.
    pub(crate) fn sample(
        &mut self,
        work: &[f64],
        s: &State,
        dt: f64,
        k: usize,
        q: usize,
    ) -> Result<(), RunError> {
        let (mut kin, mut pot) = (0.0, 0.0);
        let levels = s.v.is_empty();
        let vel = |j: usize| {
            if levels {
                (s.u[j] - s.u_prev[j]) / dt
            } else {
                s.v[j]
            }
        };
        match &self.reciprocal {
            None => {
                for (i, &m) in self.mass.iter().enumerate() {
                    let j = i * k + q;
                    let v = vel(j);
                    kin += 0.5 * m * v * v;
                    pot -= 0.5 * m * s.u[j] * work[j];
                }
            }
            Some((r, vol)) => {
                // M = ρ V P⁻¹ V: kinetic ½ (Mv)·v, potential ½ uⁿ⁺¹·K uⁿ = −½ uⁿ⁺¹·M A uⁿ.
                let n = self.mass.len();
                let pick = |f: &dyn Fn(usize) -> f64| -> Vec<f64> { (0..n).map(f).collect() };
                let v = pick(&|i| vel(i * k + q));
                let au = pick(&|i| work[i * k + q]);
                if let Some(sq) = &self.sqrt_rho {
                    // M = ρ^{1/2} V P⁻¹ V ρ^{1/2} (a varying density, assemble_in).
                    let w = pick(&|i| vol[i / 3] * sq[i] * v[i]);
                    let wa = pick(&|i| vol[i / 3] * sq[i] * au[i]);
                    let (mv, mau) = (r.mass_solve(vol, &w), r.mass_solve(vol, &wa));
                    for i in 0..n {
                        kin += 0.5 * vol[i / 3] * sq[i] * v[i] * mv[i];
                        pot -= 0.5 * vol[i / 3] * sq[i] * s.u[i * k + q] * mau[i];
                    }
                } else {
                    let mv = r.mass_solve(vol, &pick(&|i| self.mass[i] * v[i]));
                    let mau = r.mass_solve(vol, &pick(&|i| self.mass[i] * au[i]));
                    for i in 0..n {
                        kin += 0.5 * vol[i / 3] * v[i] * mv[i];
                        pot -= 0.5 * vol[i / 3] * s.u[i * k + q] * mau[i];
                    }
                }
            }
        }
        let t = (s.step as f64 - if levels { 0.5 } else { 0.0 }) * dt;
        self.totals.push(kin + pot);
        self.sink
            .line(&format!("{t:e},{kin:e},{pot:e},{:e}", kin + pot))
    }

    pub(crate) fn summary(&self) -> EnergySummary {
        let e = &self.totals;
        let maxabs = |s: &[f64]| s.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let head = maxabs(&e[..(e.len() / 10).max(1).min(e.len())]);
        EnergySummary {
            samples: e.len(),
            first: e.first().copied().unwrap_or(0.0),
            max: e.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            last: e.last().copied().unwrap_or(0.0),
            growth: maxabs(e) / head,
        }
    }
}
