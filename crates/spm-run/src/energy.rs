//! The discrete energy of central differences,
//! E^{n+½} = ½ Σ m ((uⁿ⁺¹ − uⁿ)/Δt)² − ½ Σ m uⁿ⁺¹ (A uⁿ), m = ρ V per unknown, A = L/ρ:
//! exactly conserved by undamped, unfiltered central differences when M A is symmetric
//! negative semi-definite. The paper's L is not symmetric, so E is tracked, not expected to
//! be conserved.

use crate::recorder::Sink;
use crate::{EnergySummary, RunError};
use spm_time::State;
use std::path::Path;

const HEADER: &str = "t,kinetic,potential,total";

pub(crate) struct EnergyLog {
    sink: Sink,
    pub(crate) every: u64,
    mass: Vec<f64>,
    totals: Vec<f64>,
}

/// What a checkpoint keeps of an energy log.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct EnergyState {
    len: u64,
    totals: Vec<f64>,
}

impl EnergyLog {
    /// A log at `path`; a resumed run passes `create = false` and then `restore`s it.
    pub(crate) fn new(
        path: &Path,
        every: u64,
        volume: &[f64],
        rho: f64,
        create: bool,
    ) -> Result<Self, RunError> {
        Ok(Self {
            sink: if create {
                Sink::create(path.to_path_buf(), HEADER)?
            } else {
                Sink::placeholder(path.to_path_buf())
            },
            every,
            mass: volume.iter().flat_map(|&v| [rho * v; 3]).collect(),
            totals: vec![],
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

    /// After the step to n + 1 = `s.step` (s.u_prev = uⁿ, s.u = uⁿ⁺¹), with `work` = A uⁿ,
    /// for case q of k (dof-major).
    pub(crate) fn sample(
        &mut self,
        work: &[f64],
        s: &State,
        dt: f64,
        k: usize,
        q: usize,
    ) -> Result<(), RunError> {
        let (mut kin, mut pot) = (0.0, 0.0);
        for (i, &m) in self.mass.iter().enumerate() {
            let j = i * k + q;
            let v = (s.u[j] - s.u_prev[j]) / dt;
            kin += 0.5 * m * v * v;
            pot -= 0.5 * m * s.u[j] * work[j];
        }
        let t = (s.step as f64 - 0.5) * dt;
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
