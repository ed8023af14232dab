//! The discrete energy of central differences,
//! E^{n+½} = ½ Σ m ((uⁿ⁺¹ − uⁿ)/Δt)² − ½ Σ m uⁿ⁺¹ (A uⁿ), m = ρ V per unknown, A = L/ρ:
//! exactly conserved by undamped, unfiltered central differences when M A is symmetric
//! negative semi-definite. The paper's L is not symmetric, so E is tracked, not expected to
//! be conserved.

use crate::{EnergySummary, RunError};
use spm_time::{SecondOrderSystem, State};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub(crate) struct EnergyLog {
    path: PathBuf,
    file: BufWriter<File>,
    every: u64,
    mass: Vec<f64>,
    work: Vec<f64>,
    totals: Vec<f64>,
}

impl EnergyLog {
    pub(crate) fn new(path: &Path, every: u64, volume: &[f64], rho: f64) -> Result<Self, RunError> {
        let f = File::create(path).map_err(|e| RunError::io(path, e))?;
        let mut file = BufWriter::new(f);
        writeln!(file, "t,kinetic,potential,total").map_err(|e| RunError::io(path, e))?;
        let mass: Vec<f64> = volume.iter().flat_map(|&v| [rho * v; 3]).collect();
        Ok(Self {
            path: path.to_path_buf(),
            file,
            every,
            work: vec![0.0; mass.len()],
            mass,
            totals: vec![],
        })
    }

    /// After the step to n + 1 = `s.step` (s.u_prev = uⁿ, s.u = uⁿ⁺¹).
    pub(crate) fn sample(
        &mut self,
        sys: &dyn SecondOrderSystem,
        s: &State,
        dt: f64,
    ) -> Result<(), RunError> {
        if (s.step - 1) % self.every != 0 {
            return Ok(());
        }
        sys.apply(&s.u_prev, &mut self.work);
        let (mut kin, mut pot) = (0.0, 0.0);
        for i in 0..self.mass.len() {
            let v = (s.u[i] - s.u_prev[i]) / dt;
            kin += 0.5 * self.mass[i] * v * v;
            pot -= 0.5 * self.mass[i] * s.u[i] * self.work[i];
        }
        let t = (s.step as f64 - 0.5) * dt;
        self.totals.push(kin + pot);
        writeln!(self.file, "{t:e},{kin:e},{pot:e},{:e}", kin + pot)
            .and_then(|_| self.file.flush())
            .map_err(|e| RunError::io(&self.path, e))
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
