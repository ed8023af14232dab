//! # spm-time
//!
//! Explicit time stepping of a semi-discrete second-order system
//!
//! <div>$$ \ddot u + C \dot u = A u + g(t), $$</div>
//!
//! (for spm: A = L/ρ, g = (B T(t) + f)/ρ, C the diagonal dashpot coefficients of the
//! transmitting boundaries, eqs. 31–34), by central differences (eq. 23). The integrator sees
//! only the [`SecondOrderSystem`] interface — never kernels or particles — so any operator
//! (assembled, stored, symmetric-compressed, f32) plugs in.
//!
//! With a diagonal C the update stays explicit: per unknown,
//! u⁺ = (2u − u⁻ + Δt² (A u + g) + (Δt c/2) u⁻) / (1 + Δt c/2), the central-difference
//! velocity v = (u⁺ − u⁻)/(2Δt) entering the dashpot (eq. 33a).

use spm_core::Real;

/// A second-order system ü + C u̇ = A u + g(t) with a diagonal C, plus what happens to a
/// new time level after it is computed (a smoothing filter, prescribed values).
pub trait SecondOrderSystem: Sync {
    /// Number of unknowns.
    fn dofs(&self) -> usize;
    /// `out = A u`.
    fn apply(&self, u: &[Real], out: &mut [Real]);
    /// `out += g(t)`.
    fn add_forcing(&self, t: f64, out: &mut [Real]);
    /// The diagonal of C, or `None` for an undamped system.
    fn damping(&self) -> Option<&[Real]> {
        None
    }
    /// Smooths the new level `u_next` (= uⁿ⁺¹) and, if the system says so, the current one
    /// `u` (= uⁿ), after a step; `scratch` is a work vector of `dofs()` values. Default:
    /// nothing.
    fn filter(&self, _u_next: &mut [Real], _u: &mut [Real], _scratch: &mut [Real]) {}
    /// Whether [`SecondOrderSystem::filter`] changes anything (then the blow-up check runs
    /// after it, in a pass of its own; otherwise the update checks each value it writes).
    fn has_filter(&self) -> bool {
        true
    }
    /// Overwrites the prescribed unknowns of `u` with their values at time `t` (displacement
    /// boundary conditions). Default: none.
    fn prescribe(&self, _t: f64, _u: &mut [Real]) {}
}

/// A non-finite or exploding state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StepError {
    /// Unknown `dof` became `value` (NaN, ±∞ or above the blow-up bound) at `step`.
    #[error(
        "step {step}: unknown {dof} = {value} (non-finite or above the blow-up bound {bound:e})"
    )]
    Diverged {
        step: u64,
        dof: usize,
        value: f64,
        bound: f64,
    },
}

/// The two time levels of central differences.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// uⁿ⁻¹.
    pub u_prev: Vec<Real>,
    /// uⁿ.
    pub u: Vec<Real>,
    /// tⁿ.
    pub t: f64,
    /// n.
    pub step: u64,
}

/// Central differences with a fixed step Δt.
#[derive(Clone, Debug)]
pub struct CentralDifference {
    pub dt: f64,
    /// |u| above this stops the run (a state that has blown up); default 1e100.
    pub blow_up: f64,
    /// Scratch: A uⁿ + g(tⁿ), and the filter's work vector, so a step does not allocate.
    work: Vec<Real>,
    scratch: Vec<Real>,
}

impl CentralDifference {
    /// An integrator for systems of `dofs` unknowns.
    pub fn new(dt: f64, dofs: usize) -> Self {
        assert!(
            dt.is_finite() && dt > 0.0,
            "CentralDifference: dt must be > 0"
        );
        Self {
            dt,
            blow_up: 1e100,
            work: vec![0.0; dofs],
            scratch: vec![0.0; dofs],
        }
    }

    /// The state at t = 0 from u⁰ and v⁰, with u⁻¹ = u⁰ − Δt v⁰ + Δt²/2 a⁰ (a Taylor start,
    /// second order; a⁰ = A u⁰ + g(0) − C v⁰). Prescribed unknowns of u⁰ take their values at
    /// t = 0 and those of u⁻¹ their values at −Δt.
    pub fn start(&mut self, sys: &dyn SecondOrderSystem, mut u0: Vec<Real>, v0: &[Real]) -> State {
        let n = sys.dofs();
        assert_eq!(u0.len(), n);
        sys.prescribe(0.0, &mut u0);
        assert_eq!(v0.len(), n);
        sys.apply(&u0, &mut self.work);
        sys.add_forcing(0.0, &mut self.work);
        let c = sys.damping();
        let dt = self.dt;
        let mut u_prev: Vec<Real> = (0..n)
            .map(|i| {
                let a = self.work[i] - c.map_or(0.0, |c| c[i] * v0[i]);
                u0[i] - dt * v0[i] + 0.5 * dt * dt * a
            })
            .collect();
        sys.prescribe(-dt, &mut u_prev);
        State {
            u_prev,
            u: u0,
            t: 0.0,
            step: 0,
        }
    }

    /// One step: (uⁿ⁻¹, uⁿ) → (uⁿ, uⁿ⁺¹), then the system's filter and prescribed values.
    /// Allocation-free. A non-finite value or one above `blow_up` stops with the first such
    /// unknown (the state then holds the offending level).
    pub fn step(&mut self, sys: &dyn SecondOrderSystem, s: &mut State) -> Result<(), StepError> {
        let dt = self.dt;
        sys.apply(&s.u, &mut self.work);
        sys.add_forcing(s.t, &mut self.work);
        let c = sys.damping();
        let bound = self.blow_up;
        // u_prev is overwritten by u_next in place, then the two levels swap; without a
        // filter the same pass checks every new value against the blow-up bound (a NaN fails
        // `<=`), so a step reads the state once after the mat-vec.
        let (u, up, w) = (&s.u[..], &mut s.u_prev[..], &self.work[..]);
        let mut ok = true;
        match c {
            Some(c) => {
                for i in 0..u.len() {
                    let rhs = 2.0 * u[i] - up[i] + dt * dt * w[i];
                    let k = 0.5 * dt * c[i];
                    up[i] = (rhs + k * up[i]) / (1.0 + k);
                    ok &= up[i].abs() <= bound;
                }
            }
            None => {
                for i in 0..u.len() {
                    up[i] = 2.0 * u[i] - up[i] + dt * dt * w[i];
                    ok &= up[i].abs() <= bound;
                }
            }
        }
        std::mem::swap(&mut s.u, &mut s.u_prev);
        s.step += 1;
        s.t = s.step as f64 * dt;
        let filtered = sys.has_filter();
        sys.filter(&mut s.u, &mut s.u_prev, &mut self.scratch);
        sys.prescribe(s.t, &mut s.u);
        if filtered {
            ok = s.u.iter().all(|v| v.abs() <= bound);
        }
        if !ok {
            // (A value overwritten by a prescribed one since is no blow-up.)
            let Some((dof, &value)) = s.u.iter().enumerate().find(|(_, v)| !(v.abs() <= bound))
            else {
                return Ok(());
            };
            return Err(StepError::Diverged {
                step: s.step,
                dof,
                value,
                bound,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ü = −ω² u (optionally damped) as a 1-unknown system.
    struct Oscillator {
        omega: f64,
        c: Vec<f64>,
    }
    impl SecondOrderSystem for Oscillator {
        fn dofs(&self) -> usize {
            1
        }
        fn apply(&self, u: &[Real], out: &mut [Real]) {
            out[0] = -self.omega * self.omega * u[0];
        }
        fn add_forcing(&self, _t: f64, _out: &mut [Real]) {}
        fn damping(&self) -> Option<&[Real]> {
            (self.c[0] != 0.0).then_some(&self.c[..])
        }
    }

    fn error_after_one_period(steps: usize) -> f64 {
        let sys = Oscillator {
            omega: 2.0,
            c: vec![0.0],
        };
        let period = std::f64::consts::PI;
        let mut cd = CentralDifference::new(period / steps as f64, 1);
        let mut s = cd.start(&sys, vec![1.0], &[0.0]);
        for _ in 0..steps {
            cd.step(&sys, &mut s).unwrap();
        }
        (s.u[0] - 1.0).abs()
    }

    #[test]
    fn second_order_over_one_period() {
        let e: Vec<f64> = [32, 64, 128, 256]
            .iter()
            .map(|&n| error_after_one_period(n))
            .collect();
        for w in e.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(order > 1.9, "observed order {order} ({e:?})");
        }
    }

    #[test]
    fn dashpot_never_adds_energy() {
        let sys = Oscillator {
            omega: 3.0,
            c: vec![0.4],
        };
        let mut cd = CentralDifference::new(0.01, 1);
        let mut s = cd.start(&sys, vec![1.0], &[0.5]);
        let energy = |s: &State, dt: f64| {
            // The invariant of undamped central differences, ½((uⁿ−uⁿ⁻¹)/Δt)² + ½ω² uⁿ uⁿ⁻¹.
            let v = (s.u[0] - s.u_prev[0]) / dt;
            0.5 * v * v + 0.5 * 9.0 * s.u[0] * s.u_prev[0]
        };
        let mut prev = energy(&s, cd.dt);
        for _ in 0..5000 {
            cd.step(&sys, &mut s).unwrap();
            let e = energy(&s, cd.dt);
            assert!(
                e <= prev * (1.0 + 4.0 * f64::EPSILON),
                "energy grew: {prev} -> {e}"
            );
            prev = e;
        }
    }

    #[test]
    fn divergence_is_caught_with_the_step_and_unknown() {
        // Above the critical step 2/ω the scheme blows up; the error names where.
        let sys = Oscillator {
            omega: 1.0,
            c: vec![0.0],
        };
        let mut cd = CentralDifference::new(2.02, 1);
        cd.blow_up = 1e6;
        let mut s = cd.start(&sys, vec![1.0], &[0.0]);
        let err = (0..10_000)
            .find_map(|_| cd.step(&sys, &mut s).err())
            .expect("diverges");
        assert!(matches!(err, StepError::Diverged { dof: 0, .. }), "{err}");
    }
}
