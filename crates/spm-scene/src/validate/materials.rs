//! `[[materials]]` and `material.model`: each region well formed and overlapping the box,
//! each material valid (a model alone in `[material]`; its file is read and checked by
//! `SceneSpec::with_model`), in a formulation that assembles heterogeneous media, with a
//! reference that allows them.

use crate::error::SceneError;
use crate::spec::{ReferenceKind, RegionSpec, SceneSpec};
use spm_core::Num;

impl SceneSpec {
    /// The first problem of the material field: the background, then each region in order.
    pub(super) fn material_problem(&self) -> Result<(), SceneError> {
        match &self.material.model {
            Some(_) => self.material.model_alone("material")?,
            None => {
                self.material()?;
            }
        }
        if !self.is_heterogeneous() {
            return Ok(());
        }
        let variant = self.formulation.variant;
        if !variant.supports_heterogeneous_media() {
            let (key, what) = match &self.material.model {
                Some(m) => ("material.model", format!("\"{m}\"")),
                None => ("materials", format!("{} regions", self.materials.len())),
            };
            return Err(SceneError::invalid(
                key,
                format!("{what} with formulation.variant = \"{}\"", variant.name()),
                "formulation.variant = \"galerkin\": the paper's stiffness (eqs. 15–17) takes \
                 λ and μ out of the divergence of its very weak form, which holds for a \
                 constant material only; galerkin integrates λ(x), μ(x) per sub-cell",
            ));
        }
        if self.reference.kind != ReferenceKind::None {
            return Err(SceneError::invalid(
                "reference.kind",
                format!(
                    "{:?} with {}",
                    self.reference.kind,
                    if self.material.model.is_some() {
                        "material.model"
                    } else {
                        "[[materials]]"
                    }
                ),
                "\"none\": the lamb, plane_wave and point_source references are solutions for \
                 a homogeneous medium",
            ));
        }
        let domain = self.region()?;
        for (i, r) in self.materials.iter().enumerate() {
            let key = format!("materials[{i}].region");
            let finite = |name: &str, v: &[f64]| match v.iter().find(|x| !x.is_finite()) {
                Some(x) => Err(SceneError::invalid(
                    format!("{key}.{name}"),
                    x,
                    "finite numbers",
                )),
                None => Ok(()),
            };
            let (lo, hi) = match r.region {
                RegionSpec::Layer { z_min, z_max } => {
                    finite("z_min", &[z_min])?;
                    finite("z_max", &[z_max])?;
                    if z_max <= z_min {
                        return Err(SceneError::invalid(
                            format!("{key}.z_max"),
                            z_max,
                            format!("a value above z_min = {}", Num(z_min)),
                        ));
                    }
                    (
                        [domain.min[0], domain.min[1], z_min],
                        [domain.max[0], domain.max[1], z_max],
                    )
                }
                RegionSpec::Box { min, max } => {
                    finite("min", &min)?;
                    finite("max", &max)?;
                    if let Some(a) = (0..3).find(|&a| max[a] <= min[a]) {
                        return Err(SceneError::invalid(
                            format!("{key}.max[{a}]"),
                            max[a],
                            format!("a value above min[{a}] = {}", Num(min[a])),
                        ));
                    }
                    (min, max)
                }
                RegionSpec::Sphere { centre, radius } => {
                    finite("centre", &centre)?;
                    if !(radius.is_finite() && radius > 0.0) {
                        return Err(SceneError::invalid(
                            format!("{key}.radius"),
                            radius,
                            "a finite number > 0",
                        ));
                    }
                    (centre.map(|c| c - radius), centre.map(|c| c + radius))
                }
            };
            if (0..3).any(|a| hi[a] <= domain.min[a] || lo[a] >= domain.max[a]) {
                return Err(SceneError::invalid(
                    key,
                    format!("{:?}", r.region),
                    "a region that overlaps the box (this one changes no point of the scene)",
                ));
            }
            r.material
                .material_at(&format!("materials[{i}].material"))?;
        }
        Ok(())
    }
}
