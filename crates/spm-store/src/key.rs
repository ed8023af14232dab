//! The operator key: a hash of exactly the scene inputs that change an operator.

use serde::Serialize;
use spm_scene::spec::{
    Basis, BoundarySection, KernelType, SceneSpec, Shepard, Variant, VolumeFactor,
};
use spm_scene::SceneError;

/// 32 bytes of BLAKE3 over the canonical encoding of [`KeyInputs`].
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Key(pub [u8; 32]);

impl Key {
    /// Lower-case hex of the first 16 bytes: the entry's directory name.
    pub fn short(&self) -> String {
        self.0[..16].iter().map(|b| format!("{b:02x}")).collect()
    }
    /// Lower-case hex of all 32 bytes.
    pub fn hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }
}

impl std::fmt::Debug for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Key({})", self.short())
    }
}

impl std::fmt::Display for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.short())
    }
}

/// Every scene input an operator of the store depends on, resolved (a lattice given by `n`
/// or by `spacing`, a material by any pair of constants, give the same key when they give the
/// same operators) and nothing else: loads, receivers, displacements, body forces, time,
/// outputs, reference, filter levels, de-convolution and the `traction` and
/// `deconvolution_kernel` options do not enter.
///
/// Floats enter by their bits (−0 folded into +0), so the key is exact.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KeyInputs {
    /// Bumped when the stored payload or the way operators are computed changes.
    pub operators_version: u32,
    pub domain_min: [u64; 3],
    pub domain_max: [u64; 3],
    pub dims: [usize; 3],
    pub jitter: u64,
    /// The jitter seed (0 when there is no jitter: the seed then changes nothing).
    pub seed: u64,
    pub kernel: KernelType,
    /// h = h_over_dx · dx.
    pub h: u64,
    pub lambda: u64,
    pub mu: u64,
    pub rho: u64,
    /// The formulation options the stored operators depend on (`traction` and
    /// `deconvolution_kernel` only shape the per-load-case parts computed at run time).
    pub variant: Variant,
    pub volume_factor: VolumeFactor,
    pub shepard: Shepard,
    /// `galerkin`'s basis and sub-cells (their defaults for the other variants).
    pub basis: Basis,
    pub subcells: u32,
    pub reciprocal_mass: u64,
    pub boundary: BoundarySection,
    /// α_f of the filter (0: no filter operator).
    pub filter_alpha: u64,
    /// The `[[materials]]` regions, in order: the region's kind (0 layer, 1 box, 2 sphere)
    /// and its numbers' bits (layer z_min, z_max; box min, max; sphere centre, radius;
    /// unused slots 0), then λ, μ, ρ. Left out of the encoding when empty, so the keys of
    /// homogeneous scenes are those before `[[materials]]` existed.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub materials: Vec<MaterialRegionKey>,
    /// The BLAKE3 hash of a `material.model` file's bytes (its content: the same file under
    /// another path gives the same key, an edited one another). Left out when there is no
    /// model, so the keys of scenes without one are unchanged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<[u8; 32]>,
    /// With `absorbing` faces: the bits of the scene's box (where the layers' damping
    /// starts; `domain_*` and `dims` are those of the box with its layers), of the profile's
    /// power and of its reflection. Left out without an absorbing face, so the keys of other
    /// scenes are unchanged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub absorbing: Option<[u64; 8]>,
}

/// A `[[materials]]` entry in a key: the region's kind (0 layer, 1 box, 2 sphere), its
/// numbers' bits, and λ, μ, ρ's bits.
pub type MaterialRegionKey = (u8, [u64; 6], [u64; 3]);

/// Version of the operators' definition; part of every key (3: an entry carries max |λ(L)|,
/// the critical step's eigenvalue).
pub const OPERATORS_VERSION: u32 = 3;

fn bits(x: f64) -> u64 {
    (x + 0.0).to_bits()
}

impl KeyInputs {
    /// The inputs of a validated scene.
    pub fn of(spec: &SceneSpec) -> Result<Self, SceneError> {
        spec.validate()?;
        let domain = spec.domain()?;
        let (dims, _, dx) = spec.lattice_geometry()?;
        let m = spec.material()?;
        let jitter = spec.lattice.jitter;
        Ok(Self {
            operators_version: OPERATORS_VERSION,
            domain_min: std::array::from_fn(|i| bits(domain.min[i])),
            domain_max: std::array::from_fn(|i| bits(domain.max[i])),
            dims,
            jitter: bits(jitter),
            seed: if jitter > 0.0 { spec.lattice.seed } else { 0 },
            kernel: spec.kernel.kind,
            h: bits(spec.kernel.h_over_dx * dx),
            lambda: bits(m.lambda),
            mu: bits(m.mu),
            rho: bits(m.rho),
            variant: spec.formulation.variant,
            volume_factor: spec.formulation.volume_factor,
            shepard: spec.formulation.shepard,
            basis: spec.formulation.basis,
            subcells: spec.formulation.subcells,
            reciprocal_mass: bits(spec.formulation.reciprocal_mass),
            boundary: spec.boundary,
            filter_alpha: bits(spec.filter.alpha),
            materials: material_regions(spec)?,
            model: model_hash(spec)?,
            absorbing: absorbing_key(spec)?,
        })
    }

    /// The key.
    pub fn key(&self) -> Key {
        let bytes = bincode::serde::encode_to_vec(self, bincode::config::standard())
            .expect("key inputs encode");
        Key(*blake3::hash(&bytes).as_bytes())
    }
}

/// The key's entry of the absorbing layers ([`KeyInputs::absorbing`]).
fn absorbing_key(spec: &SceneSpec) -> Result<Option<[u64; 8]>, SceneError> {
    if !spec.boundary.any(spm_scene::spec::FaceType::Absorbing) {
        return Ok(None);
    }
    let r = spec.region()?;
    let a = &spec.absorbing;
    Ok(Some([
        bits(r.min[0]),
        bits(r.min[1]),
        bits(r.min[2]),
        bits(r.max[0]),
        bits(r.max[1]),
        bits(r.max[2]),
        bits(a.power),
        bits(a.reflection),
    ]))
}

/// The key's entries of the scene's `[[materials]]` ([`KeyInputs::materials`]).
fn material_regions(spec: &SceneSpec) -> Result<Vec<MaterialRegionKey>, SceneError> {
    use spm_scene::spec::RegionSpec;
    let field = spec.material_field()?;
    Ok(field
        .regions
        .iter()
        .map(|(r, m)| {
            let (kind, v): (u8, [f64; 6]) = match *r {
                RegionSpec::Layer { z_min, z_max } => (0, [z_min, z_max, 0.0, 0.0, 0.0, 0.0]),
                RegionSpec::Box { min, max } => {
                    (1, [min[0], min[1], min[2], max[0], max[1], max[2]])
                }
                RegionSpec::Sphere { centre, radius } => {
                    (2, [centre[0], centre[1], centre[2], radius, 0.0, 0.0])
                }
            };
            (kind, v.map(bits), [bits(m.lambda), bits(m.mu), bits(m.rho)])
        })
        .collect())
}

/// The hash of the scene's `material.model` ([`KeyInputs::model`]); a model not read is an
/// error (the key of a scene whose file was not read would not be the key of its operators).
fn model_hash(spec: &SceneSpec) -> Result<Option<[u8; 32]>, SceneError> {
    match (&spec.material.model, &spec.material.grid) {
        (None, _) => Ok(None),
        (Some(_), Some(g)) => Ok(Some(g.hash)),
        (Some(_), None) => spec.material().map(|_| None),
    }
}

/// The key of a scene.
pub fn key_of(spec: &SceneSpec) -> Result<Key, SceneError> {
    Ok(KeyInputs::of(spec)?.key())
}
