//! The scene file's types: TOML, every key documented, unknown keys rejected.
//!
//! One file per part of a scene: [`SceneSpec`] and `[domain]` here; `[lattice]` and
//! `[kernel]` in `lattice.rs`; `[material]` in `material.rs` (its gridded models in
//! [`model`]); `[formulation]`, `[filter]`,
//! `[deconvolution]` and every per-variant default in `formulation.rs`; `[operators]` in
//! `operators.rs`; the load case (loads, body forces, displacements, receivers,
//! `[[cases]]`) in `case.rs`; `[time]` in `time.rs`; `[output]` in `output.rs`;
//! `[reference]` in `reference.rs`; the STATIONS files of `receivers_file` in [`stations`].
//! `[boundary]` ([`BoundarySection`], [`FaceType`]) is the geometry's (`crate::geometry`),
//! re-exported here.
//!
//! Errors name the dotted key path (`lattice.n`, `kernel.h_over_dx`) and what was expected.
//! [`SceneSpec::parse_with_overrides`] applies `KEY=VALUE` overrides (the CLI's `--set`) to
//! any key by its dotted path before validation.

mod absorbing;
mod case;
mod formulation;
mod lattice;
mod material;
pub mod model;
mod operators;
mod output;
mod reference;
pub mod stations;
mod time;

pub use crate::geometry::{BoundarySection, FaceType};
pub use absorbing::*;
pub use case::*;
pub use formulation::*;
pub use lattice::*;
pub use material::*;
pub use operators::*;
pub use output::*;
pub use reference::*;
pub use time::*;

pub(crate) use formulation::fill_variant_defaults;

use crate::error::SceneError;
use crate::geometry::{AxisBox, LatticeSpec, Particles};
use serde::{Deserialize, Serialize};
use spm_core::{Material, Vec3};

/// The embedded default scene: the paper's Section 7 test.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../scenes/paper_lamb.toml");

/// A whole scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub domain: DomainSpec,
    pub lattice: LatticeSection,
    pub kernel: KernelSection,
    pub material: MaterialSection,
    /// Regions with their own material over `[material]` (later over earlier).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub materials: Vec<MaterialRegionSpec>,
    #[serde(default)]
    pub boundary: BoundarySection,
    /// The layers of the `absorbing` faces.
    #[serde(default, skip_serializing_if = "AbsorbingSection::is_default")]
    pub absorbing: AbsorbingSection,
    #[serde(default)]
    pub formulation: Formulation,
    #[serde(default)]
    pub filter: FilterSection,
    #[serde(default)]
    pub deconvolution: DeconvolutionSection,
    #[serde(default)]
    pub operators: OperatorsSection,
    /// Tractions on face rectangles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadSpec>,
    /// Body forces per unit volume.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub body_forces: Vec<BodyForceSpec>,
    /// Point sources (forces and moment tensors) anywhere inside the domain.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<SourceSpec>,
    /// Prescribed displacements of `fixed` faces (zero where none is given).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub displacements: Vec<DisplacementSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub receivers: Vec<ReceiverSpec>,
    /// The receivers from a file in SPECFEM3D Cartesian's STATIONS format ([`stations`]),
    /// its path relative to the scene file's directory; instead of `receivers`. The scene
    /// parser reads no file: a run reads it before its first check (`spm-run`'s
    /// `stations::resolve`, and `spm check`), and the scene it runs — `OUT/scene.toml` —
    /// lists the stations as `receivers` and no `receivers_file`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub receivers_file: Option<String>,
    /// Several load cases on this geometry, stepped together (each with its own loads,
    /// body forces, displacements and receivers); when given, those top-level lists must be
    /// empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cases: Vec<CaseSpec>,
    #[serde(default)]
    pub time: TimeSection,
    #[serde(default)]
    pub output: OutputSection,
    #[serde(default)]
    pub reference: ReferenceSection,
}

/// `[domain]`: the box `[min, max]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl SceneSpec {
    /// The lattice's points per axis, spacing per axis and largest spacing dx, from the box
    /// and `[lattice]` alone (nothing allocated).
    pub fn lattice_geometry(&self) -> Result<([usize; 3], [f64; 3], f64), SceneError> {
        let domain = self.domain()?;
        let dims = Particles::lattice_dims(&domain, self.lattice_spec()?, self.lattice.jitter)?;
        let size = domain.size();
        let spacing: [f64; 3] = std::array::from_fn(|i| size[i] / (dims[i] - 1) as f64);
        let dx = spacing.iter().cloned().fold(0.0, f64::max);
        Ok((dims, spacing, dx))
    }

    /// The box the particles fill: the scene's box ([`Self::region`]) with the layers of its
    /// `absorbing` faces added outside ([`Self::layer_widths`]).
    pub fn domain(&self) -> Result<AxisBox, SceneError> {
        let region = self.region()?;
        let w = self.layer_widths()?;
        if w == [[0; 2]; 3] {
            return Ok(region);
        }
        let s = self.region_spacing()?;
        let (mut lo, mut hi) = (region.min, region.max);
        for k in 0..3 {
            lo[k] -= w[k][0] as f64 * s[k];
            hi[k] += w[k][1] as f64 * s[k];
        }
        AxisBox::new(lo, hi)
    }

    /// The scene's box, `[domain]`: the region of interest, which the particles fill when
    /// no face is `absorbing`.
    pub fn region(&self) -> Result<AxisBox, SceneError> {
        AxisBox::new(Vec3::from(self.domain.min), Vec3::from(self.domain.max))
    }

    /// The lattice spacing per axis of the scene's box alone.
    fn region_spacing(&self) -> Result<[f64; 3], SceneError> {
        let region = self.region()?;
        let dims =
            Particles::lattice_dims(&region, self.region_lattice_spec()?, self.lattice.jitter)?;
        let size = region.size();
        Ok(std::array::from_fn(|i| size[i] / (dims[i] - 1) as f64))
    }

    /// Spacings of the absorbing layer outside each face, [axis][low, high] (0: no layer).
    pub fn layer_widths(&self) -> Result<[[usize; 2]; 3], SceneError> {
        use crate::geometry::Face;
        if !self.boundary.any(FaceType::Absorbing) {
            return Ok([[0; 2]; 3]);
        }
        let s = self.region_spacing()?;
        let mut w = [[0; 2]; 3];
        for f in Face::ALL {
            if self.boundary.of(f) == FaceType::Absorbing {
                let k = f.axis();
                w[k][usize::from(f.is_max())] = self.absorbing.width_in(s[k]);
            }
        }
        Ok(w)
    }

    /// The lattice description of the particles' box ([`Self::domain`]).
    pub fn lattice_spec(&self) -> Result<LatticeSpec, SceneError> {
        let w = self.layer_widths()?;
        if w == [[0; 2]; 3] {
            return self.region_lattice_spec();
        }
        let region = self.region()?;
        let dims =
            Particles::lattice_dims(&region, self.region_lattice_spec()?, self.lattice.jitter)?;
        Ok(LatticeSpec::PointsPerSide(std::array::from_fn(|k| {
            dims[k] + w[k][0] + w[k][1]
        })))
    }

    /// The lattice description of the scene's box alone.
    pub(crate) fn region_lattice_spec(&self) -> Result<LatticeSpec, SceneError> {
        match (&self.lattice.n, self.lattice.spacing) {
            (Some(PointsPerSide::Same(n)), None) => Ok(LatticeSpec::PointsPerSide([*n; 3])),
            (Some(PointsPerSide::PerAxis(n)), None) => Ok(LatticeSpec::PointsPerSide(*n)),
            (None, Some(dx)) => Ok(LatticeSpec::Spacing(dx)),
            (Some(_), Some(_)) => Err(SceneError::invalid(
                "lattice",
                "n and spacing",
                "exactly one of lattice.n or lattice.spacing",
            )),
            (None, None) => Err(SceneError::invalid(
                "lattice",
                "neither n nor spacing",
                "exactly one of lattice.n or lattice.spacing",
            )),
        }
    }

    /// The background material (`[material]`; everywhere in a homogeneous scene).
    pub fn material(&self) -> Result<Material, SceneError> {
        self.material.material()
    }

    /// The material field: the background and the `[[materials]]` regions over it.
    pub fn material_field(&self) -> Result<MaterialField, SceneError> {
        let regions = self
            .materials
            .iter()
            .enumerate()
            .map(|(i, r)| {
                Ok((
                    r.region,
                    r.material
                        .material_at(&format!("materials[{i}].material"))?,
                ))
            })
            .collect::<Result<Vec<_>, SceneError>>()?;
        let extrude = self
            .boundary
            .any(FaceType::Absorbing)
            .then(|| self.region().map(|r| (r.min.into(), r.max.into())))
            .transpose()?;
        Ok(MaterialField {
            background: self.material()?,
            model: self.material.grid.clone(),
            regions,
            extrude,
        })
    }

    /// The scene with its `material.model` read ([`model::read_model`]: checked, covering
    /// the box), a relative path resolved against `base_dir` (the scene file's directory,
    /// else the working directory) and made absolute, so that the scene a run writes
    /// (`OUT/scene.toml`) names the same file from anywhere. A scene without a model, or with
    /// its model read already, is returned as it is.
    pub fn with_model(&self, base_dir: &std::path::Path) -> Result<SceneSpec, SceneError> {
        let Some(name) = &self.material.model else {
            return Ok(self.clone());
        };
        if self.material.grid.is_some() {
            return Ok(self.clone());
        }
        self.material.model_alone("material")?;
        let joined = base_dir.join(name);
        let path = std::path::absolute(&joined).unwrap_or(joined);
        let grid = model::read_model(&path, &self.region()?)?;
        let mut out = self.clone();
        out.material.model = Some(grid.path.clone());
        out.material.grid = Some(std::sync::Arc::new(grid));
        Ok(out)
    }

    /// Whether the scene's material varies: `[[materials]]` regions or a `material.model`.
    pub fn is_heterogeneous(&self) -> bool {
        !self.materials.is_empty() || self.material.model.is_some()
    }

    /// The density the system operator L is divided by when stepping: the material's in a
    /// homogeneous scene, 1 in a heterogeneous one, whose L holds each particle's ρ_I
    /// already (L = −ρ^{-1/2} R ρ^{-1/2} V⁻¹K).
    pub fn operator_density(&self) -> Result<f64, SceneError> {
        Ok(if self.is_heterogeneous() {
            1.0
        } else {
            self.material()?.rho
        })
    }

    /// The particles of the scene.
    pub fn particles(&self) -> Result<Particles, SceneError> {
        Particles::lattice(
            self.domain()?,
            self.lattice_spec()?,
            self.lattice.jitter,
            self.lattice.seed,
        )
    }

    /// The same scene with no layers: its `absorbing` faces `transmitting` (the faces the
    /// layers' outer faces stand for) and `[absorbing]` at its defaults.
    pub fn without_layers(&self) -> SceneSpec {
        use crate::geometry::Face;
        let mut s = self.clone();
        for f in Face::ALL {
            let t = match f {
                Face::XMin => &mut s.boundary.x_min,
                Face::XMax => &mut s.boundary.x_max,
                Face::YMin => &mut s.boundary.y_min,
                Face::YMax => &mut s.boundary.y_max,
                Face::ZMin => &mut s.boundary.z_min,
                Face::ZMax => &mut s.boundary.z_max,
            };
            if *t == FaceType::Absorbing {
                *t = FaceType::Transmitting;
            }
        }
        s.absorbing = AbsorbingSection::default();
        s
    }

    /// The damping rate d of the absorbing layers at each particle of `p` (the particles of
    /// this scene), 0 inside the scene's box ([`AbsorbingSection`]); `None` without an
    /// absorbing face.
    pub fn layer_damping(&self, p: &Particles) -> Result<Option<Vec<f64>>, SceneError> {
        use crate::geometry::Face;
        let w = self.layer_widths()?;
        if w == [[0; 2]; 3] {
            return Ok(None);
        }
        let region = self.region()?;
        let s = self.region_spacing()?;
        let field = self.material_field()?;
        let a = &self.absorbing;
        let d = p
            .positions
            .iter()
            .map(|x| {
                let c_p = field.at([x[0], x[1], x[2]]).c_p();
                Face::ALL
                    .iter()
                    .map(|&f| {
                        let k = f.axis();
                        let width = w[k][usize::from(f.is_max())];
                        if width == 0 {
                            return 0.0;
                        }
                        let length = width as f64 * s[k];
                        let out = if f.is_max() {
                            x[k] - region.max[k]
                        } else {
                            region.min[k] - x[k]
                        };
                        // Points on the box's face (to rounding) are not damped.
                        let xi = (out / length).clamp(0.0, 1.0);
                        if out <= 1e-9 * length {
                            0.0
                        } else {
                            a.d_max(c_p, length) * xi.powf(a.power)
                        }
                    })
                    .sum()
            })
            .collect();
        Ok(Some(d))
    }

    /// Smoothing length h = h_over_dx · dx of the scene's lattice.
    pub fn smoothing_length(&self, particles: &Particles) -> f64 {
        self.kernel.h_over_dx * particles.dx()
    }

    /// The load cases: the scene itself when it has no `[[cases]]` (name `""`), else one
    /// scene per case with that case's loads, body forces, displacements and receivers.
    pub fn load_cases(&self) -> Vec<(String, SceneSpec)> {
        if self.cases.is_empty() {
            return vec![(String::new(), self.clone())];
        }
        self.cases
            .iter()
            .map(|c| (c.name.clone(), self.with_case(c)))
            .collect()
    }

    /// The scene's top-level loads, body forces, displacements and receivers as one unnamed
    /// case (empty when the scene has `[[cases]]`).
    pub fn top_level_case(&self) -> CaseSpec {
        CaseSpec {
            name: String::new(),
            loads: self.loads.clone(),
            body_forces: self.body_forces.clone(),
            sources: self.sources.clone(),
            displacements: self.displacements.clone(),
            receivers: self.receivers.clone(),
            receivers_file: self.receivers_file.clone(),
        }
    }

    /// This scene with `case`'s lists at the top level and no `[[cases]]`: the scene of one
    /// load case (with an empty case: the geometry and its settings alone).
    pub fn with_case(&self, case: &CaseSpec) -> SceneSpec {
        let CaseSpec {
            name: _,
            loads,
            body_forces,
            sources,
            displacements,
            receivers,
            receivers_file,
        } = case.clone();
        SceneSpec {
            loads,
            body_forces,
            sources,
            displacements,
            receivers,
            receivers_file,
            cases: Vec::new(),
            ..self.clone()
        }
    }

    /// The dominant frequency of the loads and point sources of every load case: the
    /// highest of their time functions' ([`TimeFunctionSpec::dominant_frequency`]); steps
    /// and tables have none.
    pub fn dominant_frequency(&self) -> Option<f64> {
        self.load_cases()
            .iter()
            .flat_map(|(_, c)| {
                let loads = c.loads.iter().map(|l| {
                    let LoadSpec::Traction { time, .. } = l;
                    time
                });
                loads
                    .chain(c.sources.iter().map(|s| s.time()))
                    .filter_map(|t| t.dominant_frequency())
                    .collect::<Vec<_>>()
            })
            .fold(None, |m: Option<f64>, f| Some(m.map_or(f, |m| m.max(f))))
    }

    /// How receivers are compared with the reference, the defaults of `[reference]` resolved
    /// ([`ReferenceSection`]).
    pub fn comparison(&self) -> Result<Comparison, SceneError> {
        let r = &self.reference;
        let (_, _, dx) = self.lattice_geometry()?;
        let c_s = self.material()?.c_s();
        let sample_interval = r.sample_interval.unwrap_or_else(|| {
            self.dominant_frequency().map_or(
                self.time.duration / ReferenceSection::SAMPLES_PER_RUN,
                |f| 1.0 / (ReferenceSection::SAMPLES_PER_PERIOD * f),
            )
        });
        let ppw = r
            .lowpass_ppw
            .unwrap_or(ReferenceSection::DEFAULT_LOWPASS_PPW);
        Ok(Comparison {
            sample_interval,
            window_end: r.window_end.unwrap_or(6.0),
            lowpass_hz: r.lowpass_hz.unwrap_or(c_s / (ppw * dx)),
            lowpass_ppw: r.lowpass_hz.is_none().then_some(ppw),
        })
    }
}
