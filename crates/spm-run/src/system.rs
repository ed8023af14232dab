//! The assembled operators seen as a [`SecondOrderSystem`]: ü + C u̇ = (L u + B T(t) + f)/ρ,
//! C the transmitting boundaries' dashpots (eqs. 31–34), filter Φ (eq. 35) after each step,
//! prescribed displacements (eq. 30) on fixed faces.

use crate::forcing::ForcingTerm;
use crate::time_function::TimeFunction;
use spm_assembly::RunOperators;
use spm_core::{BlockCsr, ComponentOperator, Par, Real};
use spm_scene::spec::FilterLevels;
use spm_time::SecondOrderSystem;

/// A prescribed displacement: u_{3a+i} = Σ_k factor_k(a) g_{k,i} f_k(t) on the points.
#[derive(Clone, Debug)]
pub struct Prescribed {
    pub points: Vec<usize>,
    /// Per `[[displacements]]` entry: factors (aligned with `points`), vector g, f(t).
    pub terms: Vec<(Vec<f64>, [f64; 3], TimeFunction)>,
}

/// The operator system of one scene.
pub struct OperatorSystem<'a> {
    pub system: &'a BlockCsr,
    pub inv_rho: f64,
    pub forcing: &'a [ForcingTerm],
    pub dashpot: Option<&'a [f64]>,
    pub filter: Option<(&'a ComponentOperator, FilterLevels)>,
    pub prescribed: Option<&'a Prescribed>,
    pub par: Par,
}

impl<'a> OperatorSystem<'a> {
    /// The system of `ops` with the scene's forcing and prescribed values.
    pub fn new(
        ops: &'a RunOperators,
        rho: f64,
        forcing: &'a [ForcingTerm],
        filter_levels: FilterLevels,
        prescribed: Option<&'a Prescribed>,
        par: Par,
    ) -> Self {
        Self {
            system: &ops.system,
            inv_rho: 1.0 / rho,
            forcing,
            dashpot: ops.dashpot.as_deref(),
            filter: ops.filter.as_ref().map(|f| (f, filter_levels)),
            prescribed,
            par,
        }
    }
}

impl SecondOrderSystem for OperatorSystem<'_> {
    fn dofs(&self) -> usize {
        3 * self.system.nrows()
    }

    fn apply(&self, u: &[Real], out: &mut [Real]) {
        self.system.mul_vec(u, out, self.par);
        if self.inv_rho != 1.0 {
            out.iter_mut().for_each(|x| *x *= self.inv_rho);
        }
    }

    fn add_forcing(&self, t: f64, out: &mut [Real]) {
        for term in self.forcing {
            let f = term.time.value(t);
            if f != 0.0 {
                for &(k, v) in &term.entries {
                    out[k as usize] += f * v;
                }
            }
        }
    }

    fn damping(&self) -> Option<&[Real]> {
        self.dashpot
    }

    fn filter(&self, u_next: &mut [Real], u: &mut [Real], scratch: &mut [Real]) {
        let Some((phi, levels)) = self.filter else {
            return;
        };
        phi.mul_vec3(u_next, scratch, self.par);
        u_next.copy_from_slice(scratch);
        if levels == FilterLevels::Both {
            phi.mul_vec3(u, scratch, self.par);
            u.copy_from_slice(scratch);
        }
    }

    fn prescribe(&self, t: f64, u: &mut [Real]) {
        let Some(p) = self.prescribed else {
            return;
        };
        for (i, &a) in p.points.iter().enumerate() {
            for c in 0..3 {
                u[3 * a + c] = 0.0;
            }
            for (factors, g, f) in &p.terms {
                let s = factors[i] * f.value(t);
                for c in 0..3 {
                    u[3 * a + c] += s * g[c];
                }
            }
        }
    }
}
