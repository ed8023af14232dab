//! Single-valued time–frequency misfits of Kristeková, Moczo, Labák, Gális & Kristek (2006),
//! "Misfit criteria for quantitative comparison of seismograms", *BSSA* 96(5), 1836–1850,
//! doi:10.1785/0120060012, computed exactly as ObsPy's `obspy.signal.tf_misfit` (`cwt`, `em`,
//! `pm` with `norm='global'`, `st2_isref=True`, Morlet wavelet) for single-component traces.

use crate::error::{check_finite, check_positive, check_same_len, SignalError};
use crate::numpy_compat::{linspace, numpy_div};
use crate::Complex64;
// The scalar planner: nfft is a power of two (radix-4, a few ms for a seismogram's
// transform); the SIMD planners add ~16 s of compile time for no measurable gain here.
use rustfft::{Fft, FftPlannerScalar};
use std::f64::consts::PI;
use std::sync::Arc;

/// Parameters of the time–frequency representation.
///
/// `nf` frequencies spaced logarithmically from `fmin` to `fmax` (Hz), both included
/// (`numpy.logspace(log10 fmin, log10 fmax, nf)`), samples `dt` (s) apart, Morlet wavelet
/// parameter `w0` (time–frequency resolution trade-off; Kristeková et al. 2006 and ObsPy
/// use 6). `fmax` is not checked against the Nyquist frequency, as ObsPy does not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TfParams {
    pub dt: f64,
    pub fmin: f64,
    pub fmax: f64,
    pub nf: usize,
    pub w0: f64,
}

impl TfParams {
    /// The Morlet parameter of Kristeková et al. (2006) and ObsPy's default.
    pub const DEFAULT_W0: f64 = 6.0;

    /// Checked parameters with `w0 = 6`.
    ///
    /// # Errors
    /// `dt`, `fmin` or `fmax` not finite and positive, `fmax < fmin`, `nf = 0`.
    pub fn new(dt: f64, fmin: f64, fmax: f64, nf: usize) -> Result<Self, SignalError> {
        let p = Self {
            dt,
            fmin,
            fmax,
            nf,
            w0: Self::DEFAULT_W0,
        };
        p.validate().map(|()| p)
    }

    /// The same parameters with another Morlet parameter `w0` (checked finite, positive).
    pub fn with_w0(self, w0: f64) -> Result<Self, SignalError> {
        let p = Self { w0, ..self };
        p.validate().map(|()| p)
    }

    /// `Ok` if the (public) fields are usable; see [`TfParams::new`].
    pub fn validate(&self) -> Result<(), SignalError> {
        check_positive("dt", self.dt)?;
        check_positive("fmin", self.fmin)?;
        check_positive("fmax", self.fmax)?;
        check_positive("w0", self.w0)?;
        if self.fmax < self.fmin {
            return Err(SignalError::InvalidParameter {
                name: "fmax",
                value: self.fmax,
                expected: "fmax >= fmin",
            });
        }
        if self.nf == 0 {
            return Err(SignalError::InvalidParameter {
                name: "nf",
                value: 0.0,
                expected: "at least 1 frequency",
            });
        }
        Ok(())
    }

    /// The analysed frequencies `f_j = 10^(log10 fmin + j·(log10 fmax − log10 fmin)/(nf − 1))`,
    /// Hz (`numpy.logspace`).
    pub fn frequencies(&self) -> Vec<f64> {
        linspace(self.fmin.log10(), self.fmax.log10(), self.nf)
            .into_iter()
            .map(|e| 10f64.powf(e))
            .collect()
    }
}

/// The two single-valued misfits of one trace against a reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TfMisfits {
    /// Envelope misfit EM, see [`envelope_misfit`].
    pub envelope: f64,
    /// Phase misfit PM, see [`phase_misfit`].
    pub phase: f64,
}

/// Continuous wavelet transform `W(t_k, f_j)` of `signal`, `nf` rows (frequencies, as
/// [`TfParams::frequencies`]) of `signal.len()` columns (times `t_k = k·dt`): ObsPy's
/// `tf_misfit.cwt(signal, dt, w0, fmin, fmax, nf)`, the discretized eq. (4) of Kristeková
/// et al. (2006),
/// <div>$$ W(t, f) = \int s(\tau)\,\frac{1}{\sqrt{a}}\,\psi^*\!\Big(\frac{\tau - t}{a}\Big)\,d\tau,
/// \qquad \psi(x) = \pi^{-1/4} e^{i w_0 x} e^{-x^2/2}, \qquad a = \frac{w_0}{2\pi f}. $$</div>
///
/// Discretization, ObsPy's exactly: the wavelet is sampled on a time axis of twice the trace
/// length, `npts = 2n` points `t_i = i·τ`, `τ = (npts−1)dt/(npts−1)` (numpy's `linspace`,
/// equal to `dt` up to rounding), centred on `T/2 = t_{npts−1}/2` as
/// `ψ̂_i = conj ψ(−(t_i − T/2)/a)/√a`; signal and wavelet are zero-padded to
/// `nfft = 2·next_pow_2(npts)`, multiplied as spectra (a linear convolution), and the
/// inverse transform, times `τ`, is read from index `⌊(T/2)/τ⌋ = n − 1` on for `n` samples:
/// `W_k = τ Σ_m s_m conj ψ((t_m − t_k + τ/2)/a)/√a`. Since `T/2 = (n − ½)τ` falls between
/// samples, row entry `k` is the integral at `t_k − τ/2`, half a sample early; both traces of
/// a misfit share that offset.
///
/// # Errors
/// Invalid `p` ([`TfParams::validate`]); an empty or non-finite `signal` (ObsPy would return
/// NaN rows for the latter).
pub fn cwt(signal: &[f64], p: &TfParams) -> Result<Vec<Vec<Complex64>>, SignalError> {
    check_trace("signal", signal, p)?;
    let mut plan = CwtPlan::new(signal.len(), p.dt);
    let spectrum = plan.spectrum(signal);
    let mut rows = Vec::with_capacity(p.nf);
    for f in p.frequencies() {
        plan.set_frequency(f, p.w0);
        let mut row = vec![Complex64::default(); signal.len()];
        plan.row(&spectrum, &mut row);
        rows.push(row);
    }
    Ok(rows)
}

/// Single-valued envelope misfit of `st1` against the reference `st2_reference`
/// (Kristeková et al. 2006, the single-valued EM with global normalization; ObsPy's
/// `tf_misfit.em(st1, st2, norm='global', st2_isref=True)`, whose docstring points to
/// Kristeková, Kristek & Moczo 2009, *GJI* 178, 813–825, Tables 1–2):
/// <div>$$ EM = \sqrt{\frac{\sum_{j,k} \big(|W_1(t_k, f_j)| - |W_2(t_k, f_j)|\big)^2}
/// {\sum_{j,k} |W_2(t_k, f_j)|^2}} $$</div>
/// with `W` the [`cwt`]. EM = 0 for identical envelopes and `|c − 1|` for `st1 = c·st2`,
/// `c > 0`.
///
/// # Errors
/// As [`misfits`].
#[doc(alias = "em")]
#[doc(alias = "EM")]
pub fn envelope_misfit(
    st1: &[f64],
    st2_reference: &[f64],
    p: &TfParams,
) -> Result<f64, SignalError> {
    misfits(st1, st2_reference, p).map(|m| m.envelope)
}

/// Single-valued phase misfit of `st1` against the reference `st2_reference`
/// (Kristeková et al. 2006, the single-valued PM with global normalization; ObsPy's
/// `tf_misfit.pm(st1, st2, norm='global', st2_isref=True)`, as for [`envelope_misfit`]):
/// <div>$$ PM = \sqrt{\frac{\sum_{j,k} \big(|W_2|\,\Delta\phi\big)^2}{\sum_{j,k} |W_2|^2}},
/// \qquad \Delta\phi(t_k, f_j) = \frac{\arg\big(W_1(t_k, f_j)/W_2(t_k, f_j)\big)}{\pi}
/// \in [-1, 1], $$</div>
/// the phase difference in units of π weighted by the reference's envelope. A delay `Δt`
/// small against the period gives `Δφ ≈ 2 f Δt`, so PM grows linearly with `Δt`.
///
/// The quotient `W_1/W_2` and its argument are computed as numpy does (Smith's division,
/// `atan2`), so Δφ is ObsPy's to rounding, including where `W_1` is exactly 0 (then Δφ is
/// 0 or ±1, by the signs of the zeros).
///
/// **Deviation from ObsPy**: where the reference's transform is exactly `0 + 0i`, the term
/// `|W_2|·Δφ` is taken as 0, its limit (`|Δφ| ≤ 1`). ObsPy divides by zero there: the
/// term is `0·(±¼ or ±¾) = 0` when both parts of `W_1` are nonzero, as here, but NaN when
/// one is zero, which makes PM NaN. Such exact zeros arise from FFT round-off where the
/// reference is negligible (this crate's check met one in the CWT of a noise-free pulse,
/// where numpy's FFT gave 1.8e-18 against a maximum of 0.25), so ObsPy's rule makes PM NaN
/// by chance; wherever ObsPy's PM is finite, the two agree. A reference that is identically
/// zero makes both misfits divide by 0, as in ObsPy: EM = +∞ (NaN if `st1` is zero too),
/// PM = NaN.
///
/// # Errors
/// As [`misfits`].
#[doc(alias = "pm")]
#[doc(alias = "PM")]
pub fn phase_misfit(st1: &[f64], st2_reference: &[f64], p: &TfParams) -> Result<f64, SignalError> {
    misfits(st1, st2_reference, p).map(|m| m.phase)
}

/// Both single-valued misfits ([`envelope_misfit`], [`phase_misfit`]) from one pass over the
/// frequencies: the wavelet's spectrum is computed once per frequency and applied to both
/// traces, and no time–frequency array is stored.
///
/// ```
/// use spm_signal::{misfits, TfParams};
/// let gauss = |k: usize| (-((k as f64 - 200.0) / 30.0).powi(2)).exp();
/// let reference: Vec<f64> = (0..400).map(gauss).collect();
/// let half: Vec<f64> = reference.iter().map(|v| 0.5 * v).collect();
/// // ObsPy: em(half, reference, dt=0.01, fmin=0.5, fmax=10, nf=40), pm(...)
/// let m = misfits(&half, &reference, &TfParams::new(0.01, 0.5, 10.0, 40)?)?;
/// assert!((m.envelope - 0.5).abs() < 1e-12 && m.phase < 1e-12);
/// # Ok::<(), spm_signal::SignalError>(())
/// ```
///
/// # Errors
/// Invalid `p`; `st1` and `st2_reference` of different lengths, empty, or with a non-finite
/// sample.
pub fn misfits(st1: &[f64], st2_reference: &[f64], p: &TfParams) -> Result<TfMisfits, SignalError> {
    check_trace("st1", st1, p)?;
    check_trace("st2_reference", st2_reference, p)?;
    check_same_len("st1", st1, "st2_reference", st2_reference)?;
    let n = st1.len();
    let mut plan = CwtPlan::new(n, p.dt);
    let (s1, s2) = (plan.spectrum(st1), plan.spectrum(st2_reference));
    let (mut w1, mut w2) = (vec![Complex64::default(); n], vec![Complex64::default(); n]);
    let mut sums = [0.0_f64; 3];
    for f in p.frequencies() {
        plan.set_frequency(f, p.w0);
        plan.row(&s1, &mut w1);
        plan.row(&s2, &mut w2);
        // Row sums first: the totals then carry about (n + nf)·ε rounding, not n·nf·ε.
        let mut row = [0.0_f64; 3];
        for (a, b) in w1.iter().zip(&w2) {
            let (abs1, abs2) = (a.norm(), b.norm());
            // |W_2|·Δφ, 0 where W_2 = 0 (see `phase_misfit`: ObsPy may give NaN there).
            let weighted_dphi = if abs2 == 0.0 {
                0.0
            } else {
                let q = numpy_div(*a, *b);
                abs2 * (q.im.atan2(q.re) / PI)
            };
            row[0] += (abs1 - abs2) * (abs1 - abs2);
            row[1] += weighted_dphi * weighted_dphi;
            row[2] += abs2 * abs2;
        }
        for (s, r) in sums.iter_mut().zip(row) {
            *s += r;
        }
    }
    let norm = sums[2].sqrt();
    Ok(TfMisfits {
        envelope: sums[0].sqrt() / norm,
        phase: sums[1].sqrt() / norm,
    })
}

fn check_trace(name: &'static str, x: &[f64], p: &TfParams) -> Result<(), SignalError> {
    p.validate()?;
    if x.is_empty() {
        return Err(SignalError::TooShort {
            name,
            len: 0,
            min: 1,
        });
    }
    check_finite(name, x)
}

/// ObsPy's `cwt` for one trace length: the doubled time axis, the FFT plans (made once and
/// reused for every frequency) and the buffers.
struct CwtPlan {
    /// Trace length `n`; the wavelet has `npts = 2n` samples.
    n: usize,
    /// `τ = t[1] − t[0]` of ObsPy's `linspace` time axis.
    tau: f64,
    /// Centre `T/2` of the wavelet's time axis.
    half: f64,
    /// First output sample in the convolution, ObsPy's `tminin`.
    tminin: usize,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    scratch: Vec<Complex64>,
    /// Spectrum of the wavelet at the current frequency.
    wavelet: Vec<Complex64>,
    work: Vec<Complex64>,
}

impl CwtPlan {
    fn new(n: usize, dt: f64) -> Self {
        let npts = 2 * n;
        let t_max = (npts - 1) as f64 * dt;
        let tau = t_max / (npts - 1) as f64;
        let half = t_max / 2.0;
        let nfft = 2 * next_pow_2(npts);
        let mut planner = FftPlannerScalar::new();
        let forward = planner.plan_fft_forward(nfft);
        let inverse = planner.plan_fft_inverse(nfft);
        let scratch_len = forward
            .get_inplace_scratch_len()
            .max(inverse.get_inplace_scratch_len());
        Self {
            n,
            tau,
            half,
            tminin: (half / tau) as usize,
            forward,
            inverse,
            scratch: vec![Complex64::default(); scratch_len],
            wavelet: vec![Complex64::default(); nfft],
            work: vec![Complex64::default(); nfft],
        }
    }

    /// `fft(signal, n=nfft)`.
    fn spectrum(&mut self, signal: &[f64]) -> Vec<Complex64> {
        let mut s = vec![Complex64::default(); self.wavelet.len()];
        for (c, &x) in s.iter_mut().zip(signal) {
            c.re = x;
        }
        self.forward.process_with_scratch(&mut s, &mut self.scratch);
        s
    }

    /// The spectrum of `ψ̂_i = conj ψ(−(t_i − T/2)/a)/√a`, `a = w0/(2πf)`, zero-padded.
    fn set_frequency(&mut self, f: f64, w0: f64) {
        let a = w0 / (2.0 * PI * f);
        let inv_sqrt_a = 1.0 / a.abs().sqrt();
        let c = PI.powf(-0.25);
        let npts = 2 * self.n;
        for (i, w) in self.wavelet.iter_mut().enumerate() {
            *w = if i < npts {
                // numpy's linspace puts its last point on `stop` = T = 2·(T/2) exactly.
                let t_i = if i == npts - 1 {
                    2.0 * self.half
                } else {
                    i as f64 * self.tau
                };
                let x = -(t_i - self.half) / a;
                let g = (-(x * x) / 2.0).exp();
                let (sin, cos) = (w0 * x).sin_cos();
                Complex64::new(c * cos * g * inv_sqrt_a, -(c * sin * g) * inv_sqrt_a)
            } else {
                Complex64::default()
            };
        }
        self.forward
            .process_with_scratch(&mut self.wavelet, &mut self.scratch);
    }

    /// One row of the transform: `ifft(ψ̂f · sf)[tminin .. tminin + n] · τ`.
    fn row(&mut self, spectrum: &[Complex64], out: &mut [Complex64]) {
        debug_assert_eq!(out.len(), self.n);
        for ((w, &h), &s) in self.work.iter_mut().zip(&self.wavelet).zip(spectrum) {
            *w = h * s;
        }
        self.inverse
            .process_with_scratch(&mut self.work, &mut self.scratch);
        // numpy's `ifft` divides by nfft (exact: a power of 2), then ObsPy multiplies by τ.
        let scale = 1.0 / self.work.len() as f64;
        let window = &self.work[self.tminin..self.tminin + self.n];
        for (o, &v) in out.iter_mut().zip(window) {
            *o = v * scale * self.tau;
        }
    }
}

/// ObsPy's `util.next_pow_2`: `2^⌈ln i / ln 2⌉`, in floating point as ObsPy computes it.
fn next_pow_2(i: usize) -> usize {
    let exponent = ((i as f64).ln() / 2f64.ln()).ceil();
    2f64.powf(exponent) as usize
}
