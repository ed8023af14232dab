//! The grid of `spm study`: its points and the overrides of each.

/// One point of the sweep.
#[derive(Clone, Debug)]
pub struct Point {
    pub name: String,
    pub variant: &'static str,
    pub n: usize,
    pub h: f64,
    /// galerkin's γ (none for the paper).
    pub gamma: Option<f64>,
    pub alpha: f64,
    pub deconvolution: &'static str,
    pub iterations: usize,
    pub precision: &'static str,
    /// `operators.storage` (`blocks`, `symmetric`, `stencil`).
    pub storage: &'static str,
}

impl Point {
    /// The same point with L stored as `storage` (named with a `_storage` suffix).
    fn with_storage(mut self, storage: &'static str) -> Self {
        self.storage = storage;
        self.name += &format!("_{storage}");
        self
    }

    /// The point this one's storage and precision are compared with: blocks, f64.
    pub(super) fn baseline_name(&self) -> Option<String> {
        if self.storage == "blocks" && self.precision == "f64" {
            return None;
        }
        let mut name = self.name.clone();
        if self.storage != "blocks" {
            name = name
                .trim_end_matches(&format!("_{}", self.storage))
                .to_string();
        }
        Some(format!(
            "{}_f64",
            name.trim_end_matches(&format!("_{}", self.precision))
        ))
    }

    pub(super) fn sets(&self) -> Vec<String> {
        let mut s = vec![
            format!("formulation.variant={}", self.variant),
            format!("lattice.n={}", self.n),
            format!("kernel.h_over_dx={}", self.h),
            format!("filter.alpha={}", self.alpha),
            format!("deconvolution.method={}", self.deconvolution),
            format!("deconvolution.iterations={}", self.iterations),
            format!("operators.precision={}", self.precision),
            format!("operators.storage={}", self.storage),
            "output.plots=false".into(),
        ];
        if let Some(g) = self.gamma {
            s.push(format!("formulation.reciprocal_mass={g}"));
        }
        s
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn point(
    variant: &'static str,
    n: usize,
    h: f64,
    gamma: Option<f64>,
    alpha: f64,
    deconvolution: &'static str,
    iterations: usize,
    precision: &'static str,
) -> Point {
    let mut name = format!("{variant}_h{h}_n{n}");
    if let Some(g) = gamma {
        name += &format!("_g{g}");
    }
    name += &format!("_a{alpha}_{deconvolution}");
    if iterations != 1 {
        name += &format!("_k{iterations}");
    }
    name += &format!("_{precision}");
    Point {
        name,
        variant,
        n,
        h,
        gamma,
        alpha,
        deconvolution,
        iterations,
        precision,
        storage: "blocks",
    }
}

/// The default grid (about 10 minutes on 2 cores), or with `full` every combination of the
/// issue's axes for both formulations. `ns` replaces the lattices when not empty.
pub fn grid(full: bool, ns: &[usize]) -> Vec<Point> {
    let pick = |d: &[usize]| -> Vec<usize> {
        if ns.is_empty() {
            d.to_vec()
        } else {
            ns.to_vec()
        }
    };
    // galerkin has no filter; γ, h/dx, receivers and precision vary.
    let galerkin = |n, h, gamma, d, p| point("galerkin", n, h, Some(gamma), 0.0, d, 1, p);
    let all_n = pick(&[15, 22, 29, 43]);
    let mut v = Vec::new();
    // Paper: de-convolution none, eq. (38) with 1, 2, 4 sweeps, Van Cittert with 2, 4.
    let deconvs: [(&str, usize); 6] = [
        ("none", 1),
        ("eq38", 1),
        ("eq38", 2),
        ("eq38", 4),
        ("van_cittert", 2),
        ("van_cittert", 4),
    ];
    if full {
        for &n in &all_n {
            for h in [1.0, 1.2, 1.5, 2.0] {
                for alpha in [0.0, 0.1, 0.5] {
                    for (d, k) in deconvs {
                        for p in ["f64", "f32"] {
                            v.push(point("paper", n, h, None, alpha, d, k, p));
                        }
                    }
                }
            }
            for h in [0.65, 0.7, 1.0, 1.2, 1.5] {
                for g in [0.0, 0.13] {
                    for d in ["none", "interpolate"] {
                        for p in ["f64", "f32"] {
                            v.push(galerkin(n, h, g, d, p));
                        }
                    }
                }
            }
        }
        return v;
    }
    // Resolution × smoothing length at each formulation's default options.
    for &n in &all_n {
        for h in [1.0, 1.2, 1.5, 2.0] {
            v.push(point("paper", n, h, None, 0.1, "eq38", 1, "f64"));
        }
        v.push(galerkin(n, 0.65, 0.13, "interpolate", "f64"));
    }
    let small = pick(&[15, 22, 29]);
    for &n in &small {
        v.push(galerkin(n, 0.65, 0.0, "interpolate", "f64"));
        v.push(galerkin(n, 1.0, 0.13, "interpolate", "f64"));
    }
    // The paper's filter and de-convolution knobs at h/dx 1 and 1.2.
    let knobs = pick(&[15, 29]);
    for &n in &knobs {
        for h in [1.0, 1.2] {
            for alpha in [0.0, 0.1, 0.5] {
                for (d, k) in deconvs {
                    if !(alpha == 0.1 && d == "eq38" && k == 1) {
                        v.push(point("paper", n, h, None, alpha, d, k, "f64"));
                    }
                }
            }
        }
        // galerkin's raw particle values against its interpolated field.
        v.push(galerkin(n, 0.65, 0.13, "none", "f64"));
    }
    // Operator precision.
    for &n in &all_n {
        v.push(galerkin(n, 0.65, 0.13, "interpolate", "f32"));
    }
    for &n in &knobs {
        v.push(point("paper", n, 1.0, None, 0.1, "eq38", 1, "f32"));
    }
    // Storage of L (the same operator in fewer bytes: symmetric 3×3 blocks as 6 values, one
    // shared interior stencil), at each formulation's defaults.
    for &n in &all_n {
        for st in ["symmetric", "stencil"] {
            v.push(galerkin(n, 0.65, 0.13, "interpolate", "f64").with_storage(st));
        }
    }
    for &n in &knobs {
        for st in ["symmetric", "stencil"] {
            v.push(point("paper", n, 1.0, None, 0.1, "eq38", 1, "f64").with_storage(st));
        }
    }
    v
}
