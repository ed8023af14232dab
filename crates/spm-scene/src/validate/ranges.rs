//! The ranges of the scene's own settings: the box and lattice, the kernel, the filter and
//! de-convolution, the options each formulation reads, and (checked with each load case)
//! time and output.

use crate::error::SceneError;
use crate::geometry::{Face, FaceType, Particles, LENGTH_RANGE};
use crate::spec::{
    Basis, DeconvolutionKernel, DeconvolutionMethod, DtSpec, IntegratorKind, SceneSpec, Shepard,
    Traction, VolumeFactor, DEFAULT_SUBCELLS, SNAPSHOT_FIELDS,
};
use spm_core::Num;

impl SceneSpec {
    /// The box and the lattice on it.
    pub(super) fn geometry_problem(&self) -> Result<(), SceneError> {
        Particles::lattice_dims(
            &self.region()?,
            self.region_lattice_spec()?,
            self.lattice.jitter,
        )?;
        if self.boundary.any(FaceType::Absorbing) {
            self.absorbing.problem()?;
        } else if !self.absorbing.is_default() {
            return Err(SceneError::invalid(
                "absorbing",
                "a section",
                "an [absorbing] section only with a face of type \"absorbing\" in [boundary] \
                 (it sets that face's layer)",
            ));
        }
        Particles::lattice_dims(&self.domain()?, self.lattice_spec()?, self.lattice.jitter)
            .map(|_| ())
    }

    /// `kernel.h_over_dx`: finite and positive, a smoothing length h in [`LENGTH_RANGE`] on
    /// the scene's lattice, and a support 2h the formulation can work with.
    pub(super) fn kernel_problem(&self) -> Result<(), SceneError> {
        let h = self.kernel.h_over_dx;
        if !(h.is_finite() && h > 0.0) {
            return Err(SceneError::invalid(
                "kernel.h_over_dx",
                h,
                "a finite number > 0",
            ));
        }
        // (A lattice out of range is its own group's problem.)
        if let Ok((_, _, dx)) = self.lattice_geometry() {
            let [lo, hi] = LENGTH_RANGE;
            if !(lo..=hi).contains(&(h * dx)) {
                return Err(SceneError::invalid(
                    "kernel.h_over_dx",
                    h,
                    format!(
                        "a number that makes the smoothing length h = kernel.h_over_dx \
                         dx (here {}) lie in [{}, {}] (the operators are computed in the \
                         scene's units, and beyond this range f64 cannot hold the \
                         kernel's derivatives, which divide by h^5)",
                        Num(h * dx),
                        Num(lo),
                        Num(hi)
                    ),
                ));
            }
        }
        self.support_problem()
    }

    /// The smallest support 2h the regular lattice allows (jitter aside): the paper's and the
    /// difference operators need a neighbour along the finest axis (2h > min spacing, else L
    /// couples no particle and nothing propagates; a far smaller h also makes the boundary
    /// quadrature, which resolves h, unaffordable). galerkin's moment matrices are checked by
    /// its assembly, point by point.
    fn support_problem(&self) -> Result<(), SceneError> {
        let Ok((_, s, dx)) = self.lattice_geometry() else {
            return Ok(()); // the geometry group reports it
        };
        // galerkin's moment matrices are checked at every quadrature point by the assembly
        // (which `spm check` runs): the bound depends on the quadrature.
        if !self.formulation.variant.needs_neighbour_in_support() {
            return Ok(());
        }
        let h = self.kernel.h_over_dx;
        let needed = s.iter().cloned().fold(f64::INFINITY, f64::min);
        let why = "the operator needs a neighbour in the support 2h (else L couples no \
                   particle), and the nearest lattice neighbours are";
        if 2.0 * h * dx > needed {
            return Ok(());
        }
        Err(SceneError::invalid(
            "kernel.h_over_dx",
            h,
            format!(
                "a number > {:.4} on this lattice: {why} {:.4}·dx away",
                0.5 * needed / dx,
                needed / dx
            ),
        ))
    }

    /// `[filter]` and `[deconvolution]`.
    pub(super) fn smoothing_problem(&self) -> Result<(), SceneError> {
        let a = self.filter.alpha;
        if !(a.is_finite() && (0.0..=1.0).contains(&a)) {
            return Err(SceneError::invalid("filter.alpha", a, "a number in [0, 1]"));
        }
        let d = &self.deconvolution;
        if !(1..=16).contains(&d.iterations) {
            return Err(SceneError::invalid(
                "deconvolution.iterations",
                d.iterations,
                "an integer in [1, 16] (sweeps of eq38 or van_cittert)",
            ));
        }
        if d.iterations != 1
            && !matches!(
                d.method,
                DeconvolutionMethod::Eq38 | DeconvolutionMethod::VanCittert
            )
        {
            return Err(SceneError::invalid(
                "deconvolution.iterations",
                d.iterations,
                format!(
                    "1 or no value: deconvolution.method = \"{}\" does not iterate (only \
                     eq38 and van_cittert do)",
                    d.method.name()
                ),
            ));
        }
        Ok(())
    }

    /// The options that only one formulation reads, refused where they would do nothing,
    /// and the faces a formulation does not implement ([`crate::spec::Variant`]'s
    /// properties say which).
    pub(super) fn formulation_problem(&self) -> Result<(), SceneError> {
        let v = self.formulation.variant;
        if !v.reads_paper_options() {
            self.paper_options_problem()?;
        }
        if v.has_shape_functions() {
            self.deconvolution_of_shape_functions_problem()?;
        }
        if !v.supports_fixed_faces() {
            self.fixed_face_problem()?;
        }
        if v.reads_galerkin_options() {
            self.galerkin_options_problem()?;
        } else {
            self.galerkin_options_given_problem()?;
        }
        if !v.has_shape_functions() {
            self.interpolation_problem()?;
        }
        Ok(())
    }

    /// An option of the paper's operator given a non-default value.
    fn paper_options_problem(&self) -> Result<(), SceneError> {
        let f = &self.formulation;
        let paper_only: [(&str, bool, &str); 4] = [
            (
                "volume_factor",
                f.volume_factor != VolumeFactor::default(),
                "boundary",
            ),
            ("shepard", f.shepard != Shepard::default(), "boundary"),
            ("traction", f.traction != Traction::default(), "lumped"),
            (
                "deconvolution_kernel",
                f.deconvolution_kernel != DeconvolutionKernel::default(),
                "shepard",
            ),
        ];
        for (key, set, default) in paper_only {
            if set {
                return Err(SceneError::invalid(
                    format!("formulation.{key}"),
                    "a non-default value",
                    format!(
                        "the default ({default}) or no value: it is an option of the paper's \
                         operator (variant = paper or difference); galerkin integrates \
                         volumes, areas and tractions by its own cells (docs/galerkin.md)"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// eq. (38) or Van Cittert, which de-convolve a smoothed field, asked of shape functions.
    fn deconvolution_of_shape_functions_problem(&self) -> Result<(), SceneError> {
        let method = self.deconvolution.method;
        if matches!(
            method,
            DeconvolutionMethod::Eq38 | DeconvolutionMethod::VanCittert
        ) {
            return Err(SceneError::invalid(
                "deconvolution.method",
                method.name(),
                "interpolate or none: eq. (38) and Van Cittert de-convolve the paper's \
                 smoothed field; galerkin's receivers are its field Σ ψ_I u_I (interpolate)",
            ));
        }
        Ok(())
    }

    /// A fixed face.
    fn fixed_face_problem(&self) -> Result<(), SceneError> {
        for face in Face::ALL {
            if self.boundary.of(face) == FaceType::Fixed {
                return Err(SceneError::invalid(
                    format!("boundary.{}", face.name()),
                    "fixed",
                    "free, transmitting, symmetry or antisymmetry: variant = galerkin does not \
                     implement fixed faces (its shape functions do not interpolate; use \
                     variant = paper)",
                ));
            }
        }
        Ok(())
    }

    /// `formulation.subcells` and `formulation.reciprocal_mass` out of range.
    fn galerkin_options_problem(&self) -> Result<(), SceneError> {
        let f = &self.formulation;
        if !(2..=8).contains(&f.subcells) {
            return Err(SceneError::invalid(
                "formulation.subcells",
                f.subcells,
                "an integer in [2, 8] (sub-cells per cell and axis; 1 leaves the \
                 checkerboard mode without energy)",
            ));
        }
        let g = f.reciprocal_mass;
        if !(g.is_finite() && (0.0..=0.5).contains(&g)) {
            return Err(SceneError::invalid(
                "formulation.reciprocal_mass",
                g,
                "a number in [0, 0.5] (γ of the reciprocal mass; 0 is the lumped mass, \
                 0.13 the default)",
            ));
        }
        let mirrored = self.boundary.any_mirror();
        if mirrored && f.subcells % 2 == 1 {
            return Err(SceneError::invalid(
                "formulation.subcells",
                f.subcells,
                "an even number with symmetry or antisymmetry faces in variant = galerkin (the \
                 half cell on a mirror face holds half of its unfolded cell's sub-cells)",
            ));
        }
        if mirrored && self.filter.alpha > 0.0 {
            return Err(SceneError::invalid(
                "filter.alpha",
                self.filter.alpha,
                "0 with symmetry or antisymmetry faces in variant = galerkin (the paper's \
                 filter, eq. 35, is not folded across mirror planes; galerkin is stable \
                 without it)",
            ));
        }
        Ok(())
    }

    /// A galerkin option given a non-default value.
    fn galerkin_options_given_problem(&self) -> Result<(), SceneError> {
        let f = &self.formulation;
        if f.basis != Basis::default() || f.subcells != DEFAULT_SUBCELLS || f.reciprocal_mass != 0.0
        {
            return Err(SceneError::invalid(
                if f.basis != Basis::default() {
                    "formulation.basis"
                } else if f.subcells != DEFAULT_SUBCELLS {
                    "formulation.subcells"
                } else {
                    "formulation.reciprocal_mass"
                },
                "a non-default value",
                "no value: basis, subcells and reciprocal_mass are options of variant = galerkin",
            ));
        }
        Ok(())
    }

    /// `deconvolution.method = "interpolate"` without shape functions to interpolate.
    fn interpolation_problem(&self) -> Result<(), SceneError> {
        let method = self.deconvolution.method;
        if method == DeconvolutionMethod::Interpolate {
            return Err(SceneError::invalid(
                "deconvolution.method",
                "interpolate",
                "none or eq38: interpolate evaluates galerkin's shape functions \
                 (formulation.variant = galerkin)",
            ));
        }
        Ok(())
    }

    /// The first problem of `[time]` (with `filter.alpha`, which generalized-α refuses).
    pub(super) fn time_problem(&self) -> Result<(), SceneError> {
        let t = &self.time;
        if !(t.duration.is_finite() && t.duration > 0.0) {
            return Err(SceneError::invalid(
                "time.duration",
                t.duration,
                "a finite number > 0",
            ));
        }
        if let DtSpec::Fixed(dt) = t.dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(SceneError::invalid(
                    "time.dt",
                    dt,
                    "\"auto\" or a finite number > 0",
                ));
            }
        }
        if !(t.safety.is_finite() && t.safety > 0.0) {
            return Err(SceneError::invalid(
                "time.safety",
                t.safety,
                "a finite number > 0 (fraction of the critical step)",
            ));
        }
        if t.safety > 1.0 && !t.allow_unstable && matches!(t.dt, DtSpec::Auto(_)) {
            return Err(SceneError::invalid(
                "time.safety",
                t.safety,
                "a number in (0, 1]: time.dt = \"auto\" is safety · Δt_c, above the critical \
                 step it diverges (set time.allow_unstable = true to study the divergence)",
            ));
        }
        match (t.integrator, t.rho_b) {
            (IntegratorKind::CentralDifference, Some(r)) => {
                return Err(SceneError::invalid(
                    "time.rho_b",
                    r,
                    "no value with time.integrator = \"central_difference\" (ρ_b is the \
                     dissipation of \"generalized_alpha\"; central differences have none)",
                ));
            }
            (IntegratorKind::GeneralizedAlpha, Some(r)) if !(0.0..1.0).contains(&r) => {
                return Err(SceneError::invalid(
                    "time.rho_b",
                    r,
                    "a number in [0, 1) (at 1, α_m = 1/2 leaves a root -1 of the \
                     amplification at every frequency, which a dashpot turns into growth; \
                     use time.integrator = \"central_difference\" for no dissipation)",
                ));
            }
            _ => {}
        }
        // (An α outside [0, 1] is reported by the filter's own check.)
        let alpha = self.filter.alpha;
        if t.integrator == IntegratorKind::GeneralizedAlpha
            && alpha != 0.0
            && (0.0..=1.0).contains(&alpha)
        {
            return Err(SceneError::invalid(
                "filter.alpha",
                self.filter.alpha,
                "0 with time.integrator = \"generalized_alpha\" (the paper's filter, eq. 35, \
                 smooths the displacement levels of central differences; generalized-α \
                 damps the top of the spectrum itself, by time.rho_b)",
            ));
        }
        Ok(())
    }

    /// The first problem of `[output]`.
    pub(super) fn output_problem(&self) -> Result<(), SceneError> {
        let t = &self.time;
        let m = self.output.checkpoint_minutes;
        if !(m.is_finite() && m >= 0.0) {
            return Err(SceneError::invalid(
                "output.checkpoint_minutes",
                m,
                "a finite number >= 0 (0: no timed checkpoints)",
            ));
        }
        for (i, &st) in self.output.snapshot_times.iter().enumerate() {
            if !(st.is_finite() && st >= 0.0 && st <= t.duration) {
                return Err(SceneError::invalid(
                    format!("output.snapshot_times[{i}]"),
                    st,
                    format!("a time in [0, time.duration = {}]", Num(t.duration)),
                ));
            }
        }
        for (i, f) in self.output.snapshot_fields.iter().enumerate() {
            if !SNAPSHOT_FIELDS.contains(&f.as_str()) {
                return Err(SceneError::invalid(
                    format!("output.snapshot_fields[{i}]"),
                    f,
                    "one of \"u\", \"v\", \"speed\"",
                ));
            }
        }
        if self.output.record_every == 0 {
            return Err(SceneError::invalid(
                "output.record_every",
                0,
                "an integer >= 1",
            ));
        }
        Ok(())
    }
}
