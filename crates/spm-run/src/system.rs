//! The assembled operators seen as a [`SecondOrderSystem`]: ü + C u̇ = (L u + B T(t) + f)/ρ,
//! C the transmitting boundaries' dashpots (eqs. 31–34), filter Φ (eq. 35) after each step,
//! prescribed displacements (eq. 30) on fixed faces — for k load cases at once.
//!
//! With k cases the unknowns are stored dof-major, unknown `3a + i` of case q at
//! `(3a + i) k + q`, so each block of L (and each entry of Φ) is read once per step for all
//! k cases ([`BlockCsr::mul_multi`]); every case is computed with the same operations in the
//! same order as a run of that case alone, so its results are bit-identical.

use crate::forcing::ForcingTerm;
use crate::time_function::TimeFunction;
use spm_assembly::RunOperators;
use spm_core::{BlockCsr, ComponentOperator, Par, Real, StepMatrix};
use spm_scene::spec::FilterLevels;
use spm_time::SecondOrderSystem;

/// A prescribed displacement: u_{3a+i} = Σ_k factor_k(a) g_{k,i} f_k(t) on the points.
#[derive(Clone, Debug)]
pub struct Prescribed {
    pub points: Vec<usize>,
    /// Per `[[displacements]]` entry: factors (aligned with `points`), vector g, f(t).
    pub terms: Vec<(Vec<f64>, [f64; 3], TimeFunction)>,
}

/// What one load case adds to the operators.
#[derive(Clone, Debug, Default)]
pub struct CaseTerms {
    pub forcing: Vec<ForcingTerm>,
    pub prescribed: Option<Prescribed>,
}

/// The operator system of one geometry and k load cases.
pub struct OperatorSystem<'a> {
    pub system: &'a BlockCsr,
    pub inv_rho: f64,
    /// Number of load cases k.
    pub k: usize,
    pub cases: &'a [CaseTerms],
    /// Dashpot coefficients per unknown (3N·k, expanded over the cases).
    pub dashpot: Option<Vec<f64>>,
    pub filter: Option<(&'a ComponentOperator, FilterLevels)>,
    pub par: Par,
    /// L in another storage or precision, when the scene asks for one (`operators.storage`,
    /// `operators.precision`); `apply` then reads it instead of `system`.
    pub stepping: Option<StepMatrix>,
}

impl<'a> OperatorSystem<'a> {
    /// The system of `ops` with the cases' forcing and prescribed values.
    pub fn new(
        ops: &'a RunOperators,
        rho: f64,
        cases: &'a [CaseTerms],
        filter_levels: FilterLevels,
        par: Par,
    ) -> Self {
        let k = cases.len().max(1);
        Self {
            system: &ops.system,
            inv_rho: 1.0 / rho,
            k,
            cases,
            dashpot: ops
                .dashpot
                .as_ref()
                .map(|c| c.iter().flat_map(|&x| std::iter::repeat_n(x, k)).collect()),
            filter: ops.filter.as_ref().map(|f| (f, filter_levels)),
            par,
            stepping: None,
        }
    }

    /// The same system stepping with `l`, L in another storage or precision, when given;
    /// `system` then only gives the size (the run frees its values).
    pub fn with_stepping(mut self, l: Option<StepMatrix>) -> Self {
        if let Some(m) = &l {
            assert_eq!(m.nrows(), self.system.nrows(), "stepping L of another size");
        }
        self.stepping = l;
        self
    }

    /// Bytes of the stepping operator L as `apply` reads it.
    pub fn system_bytes(&self) -> usize {
        self.stepping
            .as_ref()
            .map_or(self.system.bytes(), |m| m.bytes())
    }
}

impl SecondOrderSystem for OperatorSystem<'_> {
    fn dofs(&self) -> usize {
        3 * self.system.nrows() * self.k
    }

    fn apply(&self, u: &[Real], out: &mut [Real]) {
        // 1/ρ multiplies each row sum as it is stored (one pass over `out`, not two).
        match &self.stepping {
            Some(m) => m.mul_multi_scaled(u, out, self.k, self.inv_rho, self.par),
            None => self
                .system
                .mul_multi_scaled(u, out, self.k, self.inv_rho, self.par),
        }
    }

    fn add_forcing(&self, t: f64, out: &mut [Real]) {
        let k = self.k;
        for (q, case) in self.cases.iter().enumerate() {
            for term in &case.forcing {
                let f = term.time.value(t);
                if f != 0.0 {
                    for &(dof, v) in &term.entries {
                        out[dof as usize * k + q] += f * v;
                    }
                }
            }
        }
    }

    fn damping(&self) -> Option<&[Real]> {
        self.dashpot.as_deref()
    }

    fn has_filter(&self) -> bool {
        self.filter.is_some()
    }

    fn filter(&self, u_next: &mut [Real], u: &mut [Real], scratch: &mut [Real]) {
        let Some((phi, levels)) = self.filter else {
            return;
        };
        phi.mul_vec3_multi(u_next, scratch, self.k, self.par);
        u_next.copy_from_slice(scratch);
        if levels == FilterLevels::Both {
            phi.mul_vec3_multi(u, scratch, self.k, self.par);
            u.copy_from_slice(scratch);
        }
    }

    fn prescribe(&self, t: f64, u: &mut [Real]) {
        let k = self.k;
        for (q, case) in self.cases.iter().enumerate() {
            let Some(p) = &case.prescribed else {
                continue;
            };
            for (i, &a) in p.points.iter().enumerate() {
                for c in 0..3 {
                    u[(3 * a + c) * k + q] = 0.0;
                }
                for (factors, g, f) in &p.terms {
                    let s = factors[i] * f.value(t);
                    for c in 0..3 {
                        u[(3 * a + c) * k + q] += s * g[c];
                    }
                }
            }
        }
    }
}
