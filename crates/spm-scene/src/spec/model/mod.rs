//! `[material] model = "FILE"`: a gridded material model, the background of a heterogeneous
//! scene (its `[[materials]]` regions override it), read from a plain `.npz`
//! ([`npz`]) or from SW4's `rfile` ([`rfile`]).
//!
//! A model is one or more rectilinear [`Block`]s of ρ, c_p and c_s at the nodes of a grid
//! (C order: the z index varies fastest), stacked in z: the block of a point is the last
//! whose top z lies at or above it (SW4's rule; an `.npz` has one block). Between nodes the
//! three values are interpolated trilinearly — ρ, c_p and c_s rather than λ, μ, ρ, as SW4
//! interpolates an rfile (`MaterialRfile.C`), so that a file gives the material SW4 gives
//! at the same point; since the admissible set ρ > 0, c_s > 0, c_p > 2c_s/√3 is convex in
//! (ρ, c_p, c_s), every interpolated material is admissible when the nodes are. λ = ρ(c_p² −
//! 2c_s²) and μ = ρc_s² follow; the per-cell averages of the scene's integration cells are
//! then taken as for `[[materials]]` ([`super::MaterialField::cell_average`]).
//!
//! The scene parser reads no file: [`read_model`] reads one (the callers resolve a relative
//! path against the scene file's directory) and checks every node and the coverage of the
//! scene's box, each problem named at `material.model` with the node's grid index.

pub mod npz;
pub mod rfile;

use crate::error::SceneError;
use crate::geometry::AxisBox;
use spm_core::{Material, Num};
use std::path::Path;

/// The largest model file read: 16 GiB.
pub const MAX_MODEL_BYTES: u64 = 16 << 30;

/// A block of a gridded model: ρ, c_p and c_s at the nodes of the rectilinear grid
/// `axes[0] × axes[1] × axes[2]`, each axis strictly increasing with at least two nodes,
/// values in C order (node (i, j, k) at `(i·ny + j)·nz + k`).
#[derive(Clone, PartialEq)]
pub struct Block {
    pub axes: [Vec<f64>; 3],
    pub rho: Vec<f64>,
    pub c_p: Vec<f64>,
    pub c_s: Vec<f64>,
}

/// What the file was and what spm took from it.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelFormat {
    /// A plain `.npz` with `x`, `y`, `z`, `rho`, `c_p`, `c_s`.
    Npz,
    /// An SW4 rfile: its header's values that spm records but does not use (the grid is
    /// placed with its first node at x = y = 0, depth z as spm's z), and whether it held
    /// Q_p, Q_s (read and not used: spm is elastic).
    Rfile {
        precision: u32,
        attenuation: bool,
        azimuth: f64,
        lon0: f64,
        lat0: f64,
        projection: String,
    },
}

/// A gridded material model as read: its blocks, its file (the resolved path) and the
/// BLAKE3 hash of the file's bytes (what the operator store keys it by).
#[derive(Clone, PartialEq)]
pub struct GriddedModel {
    pub path: String,
    pub format: ModelFormat,
    pub blocks: Vec<Block>,
    pub hash: [u8; 32],
}

impl std::fmt::Debug for GriddedModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GriddedModel({}, {})", self.path, self.describe())
    }
}

/// A problem of a model file, before it is named at `material.model` with the file's path.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelProblem {
    pub found: String,
    pub expected: String,
}

impl ModelProblem {
    pub fn new(found: impl Into<String>, expected: impl Into<String>) -> Self {
        Self {
            found: found.into(),
            expected: expected.into(),
        }
    }

    /// The problem as a scene error at `material.model`.
    pub fn at(self, path: &str) -> SceneError {
        SceneError::invalid(
            "material.model",
            format!("\"{path}\": {}", self.found),
            self.expected,
        )
    }
}

/// Index of the cell of `axis` that holds `t` (clamped to the axis) and the weight of its
/// upper node.
fn locate(axis: &[f64], t: f64) -> (usize, f64) {
    let n = axis.len();
    let i = axis.partition_point(|&a| a <= t).clamp(1, n - 1) - 1;
    let w = ((t - axis[i]) / (axis[i + 1] - axis[i])).clamp(0.0, 1.0);
    (i, w)
}

impl Block {
    /// Nodes per axis.
    pub fn dims(&self) -> [usize; 3] {
        [self.axes[0].len(), self.axes[1].len(), self.axes[2].len()]
    }

    fn index(&self, [i, j, k]: [usize; 3]) -> usize {
        let [_, ny, nz] = self.dims();
        (i * ny + j) * nz + k
    }

    /// (ρ, c_p, c_s) at `x`, trilinear in the cell that holds it (a point outside the grid
    /// takes the value at the nearest point of it).
    pub fn values_at(&self, x: [f64; 3]) -> [f64; 3] {
        let c: [(usize, f64); 3] = std::array::from_fn(|a| locate(&self.axes[a], x[a]));
        let mut out = [0.0; 3];
        for corner in 0..8 {
            let bit = |a: usize| (corner >> (2 - a)) & 1;
            let mut w = 1.0;
            let mut node = [0; 3];
            for a in 0..3 {
                let (i, t) = c[a];
                node[a] = i + bit(a);
                w *= if bit(a) == 1 { t } else { 1.0 - t };
            }
            if w == 0.0 {
                continue;
            }
            let n = self.index(node);
            out[0] += w * self.rho[n];
            out[1] += w * self.c_p[n];
            out[2] += w * self.c_s[n];
        }
        out
    }

    /// The grid's lower and upper corners.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        (
            std::array::from_fn(|a| self.axes[a][0]),
            std::array::from_fn(|a| *self.axes[a].last().expect("two nodes")),
        )
    }
}

/// The material of density `rho` and wave speeds `c_p`, `c_s` (λ = ρ(c_p² − 2c_s²), μ = ρc_s²).
pub fn material_of_speeds([rho, c_p, c_s]: [f64; 3]) -> Material {
    Material {
        lambda: rho * (c_p * c_p - 2.0 * c_s * c_s),
        mu: rho * c_s * c_s,
        rho,
    }
}

/// The ranges of a model's node values: (min, max) of ρ, c_p, c_s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelRanges {
    pub rho: [f64; 2],
    pub c_p: [f64; 2],
    pub c_s: [f64; 2],
}

impl GriddedModel {
    /// The block that holds depth `z`: the last whose top lies at or above `z` (the first
    /// above all tops).
    fn block_at(&self, z: f64) -> &Block {
        let b = self
            .blocks
            .iter()
            .rposition(|b| b.axes[2][0] <= z)
            .unwrap_or(0);
        &self.blocks[b]
    }

    /// The material at `x`.
    pub fn at(&self, x: [f64; 3]) -> Material {
        material_of_speeds(self.block_at(x[2]).values_at(x))
    }

    /// The material of the first node (where one material of the scene is asked for: the
    /// store key's λ, μ, ρ next to the model's hash; the paper-only dispersion estimate).
    pub fn first_material(&self) -> Material {
        let b = &self.blocks[0];
        material_of_speeds([b.rho[0], b.c_p[0], b.c_s[0]])
    }

    /// The ranges of the node values over every block. The interpolated field stays within
    /// them (each value is a convex combination of nodes).
    pub fn ranges(&self) -> ModelRanges {
        let range = |f: &dyn Fn(&Block) -> &Vec<f64>| {
            self.blocks
                .iter()
                .flat_map(|b| f(b).iter())
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], &v| {
                    [lo.min(v), hi.max(v)]
                })
        };
        ModelRanges {
            rho: range(&|b| &b.rho),
            c_p: range(&|b| &b.c_p),
            c_s: range(&|b| &b.c_s),
        }
    }

    /// One line on the model: its format, blocks and grid sizes.
    pub fn describe(&self) -> String {
        let sizes: Vec<String> = self
            .blocks
            .iter()
            .map(|b| {
                let [nx, ny, nz] = b.dims();
                format!("{nx}×{ny}×{nz}")
            })
            .collect();
        let kind = match &self.format {
            ModelFormat::Npz => "npz".to_string(),
            ModelFormat::Rfile {
                precision,
                attenuation,
                ..
            } => format!(
                "SW4 rfile, {}-byte floats{}",
                precision,
                if *attenuation {
                    ", Q_p and Q_s not used"
                } else {
                    ""
                }
            ),
        };
        format!(
            "{kind}, {} block{} of {} nodes",
            self.blocks.len(),
            if self.blocks.len() == 1 { "" } else { "s" },
            sizes.join(", ")
        )
    }

    /// Every node admissible: finite, ρ > 0, c_s > 0, c_p² > 4/3 c_s² (a positive bulk
    /// modulus), and the shear modulus, P-wave modulus and density in
    /// [`super::MATERIAL_RANGE`]; the first node that is not, by block and grid index.
    pub fn check_nodes(&self) -> Result<(), ModelProblem> {
        let [lo, hi] = super::MATERIAL_RANGE;
        for (b, block) in self.blocks.iter().enumerate() {
            let [nx, ny, nz] = block.dims();
            let at = |n: usize| {
                let (i, j, k) = (n / (ny * nz), n / nz % ny, n % nz);
                let x = [block.axes[0][i], block.axes[1][j], block.axes[2][k]];
                let blk = if self.blocks.len() > 1 {
                    format!("block {b}, ")
                } else {
                    String::new()
                };
                format!(
                    "{blk}node [{i}, {j}, {k}] at (x, y, z) = ({}, {}, {})",
                    Num(x[0]),
                    Num(x[1]),
                    Num(x[2])
                )
            };
            debug_assert_eq!(block.rho.len(), nx * ny * nz);
            for n in 0..block.rho.len() {
                let (rho, c_p, c_s) = (block.rho[n], block.c_p[n], block.c_s[n]);
                let bad = |what: String, expected: &str| {
                    Err(ModelProblem::new(format!("{what} at {}", at(n)), expected))
                };
                for (name, v) in [("rho", rho), ("c_p", c_p), ("c_s", c_s)] {
                    if !v.is_finite() {
                        return bad(format!("{name} = {}", Num(v)), "finite values");
                    }
                }
                if !(rho > 0.0) {
                    return bad(format!("rho = {}", Num(rho)), "a density rho > 0");
                }
                if !(c_s > 0.0) {
                    return bad(format!("c_s = {}", Num(c_s)), "a shear speed c_s > 0");
                }
                if !(c_p * c_p > 4.0 / 3.0 * c_s * c_s) {
                    return bad(
                        format!("c_p = {}, c_s = {}", Num(c_p), Num(c_s)),
                        "c_p² > 4/3 c_s² (a positive bulk modulus)",
                    );
                }
                let m = material_of_speeds([rho, c_p, c_s]);
                for (what, v) in [
                    ("shear modulus rho c_s²", m.mu),
                    ("P-wave modulus rho c_p²", m.lambda + 2.0 * m.mu),
                    ("density rho", m.rho),
                ] {
                    if !(lo..=hi).contains(&v) {
                        return bad(
                            format!("{what} = {}", Num(v)),
                            &format!(
                                "values in [{}, {}] (the operators are computed in the \
                                 scene's units; change the units)",
                                Num(lo),
                                Num(hi)
                            ),
                        );
                    }
                }
            }
        }
        Ok(())
    }

    /// Whether the model covers `domain` (to 1e-9 of the box's size on each axis: the
    /// rounding of a spacing times a count): every block horizontally, the blocks together
    /// in z; if not, by how much and on which side.
    pub fn check_covers(&self, domain: &AxisBox) -> Result<(), ModelProblem> {
        let names = ["x", "y", "z"];
        let size = domain.size();
        let top = self.blocks[0].bounds().0[2];
        let bottom = self.blocks.last().expect("a block").bounds().1[2];
        for (b, block) in self.blocks.iter().enumerate() {
            let (lo, hi) = block.bounds();
            for a in 0..3 {
                let (lo, hi) = if a == 2 {
                    (top, bottom)
                } else {
                    (lo[a], hi[a])
                };
                let tol = 1e-9 * size[a];
                let blk = if self.blocks.len() > 1 && a < 2 {
                    format!("block {b} ")
                } else {
                    String::new()
                };
                let short = |side: &str, by: f64| {
                    Err(ModelProblem::new(
                        format!(
                            "the grid {blk}spans {} in [{}, {}], {} short of the box's {side} \
                             {} = {}",
                            names[a],
                            Num(lo),
                            Num(hi),
                            Num(by),
                            names[a],
                            Num(if side == "min" {
                                domain.min[a]
                            } else {
                                domain.max[a]
                            })
                        ),
                        format!(
                            "a grid that covers the box [{}, {}] in {}",
                            Num(domain.min[a]),
                            Num(domain.max[a]),
                            names[a]
                        ),
                    ))
                };
                if lo > domain.min[a] + tol {
                    return short("min", lo - domain.min[a]);
                }
                if hi < domain.max[a] - tol {
                    return short("max", domain.max[a] - hi);
                }
            }
        }
        Ok(())
    }
}

/// Checks an axis: at least two nodes, finite and strictly increasing; `name` is its array.
pub(crate) fn check_axis(name: &str, axis: &[f64]) -> Result<(), ModelProblem> {
    if axis.len() < 2 {
        return Err(ModelProblem::new(
            format!(
                "{name} has {} node{}",
                axis.len(),
                if axis.len() == 1 { "" } else { "s" }
            ),
            format!("at least two nodes along {name}"),
        ));
    }
    if let Some(i) = axis.iter().position(|v| !v.is_finite()) {
        return Err(ModelProblem::new(
            format!("{name}[{i}] = {}", Num(axis[i])),
            format!("finite coordinates along {name}"),
        ));
    }
    if let Some(i) = (1..axis.len()).find(|&i| axis[i] <= axis[i - 1]) {
        return Err(ModelProblem::new(
            format!(
                "{name}[{}] = {} after {name}[{}] = {}",
                i,
                Num(axis[i]),
                i - 1,
                Num(axis[i - 1])
            ),
            format!("strictly increasing coordinates along {name}"),
        ));
    }
    Ok(())
}

/// Reads the model file at `path` (by its extension: `.npz`, else an SW4 rfile), checks its
/// nodes and that it covers `domain`; every problem at `material.model` with the path.
pub fn read_model(path: &Path, domain: &AxisBox) -> Result<GriddedModel, SceneError> {
    let shown = path.display().to_string();
    let bytes = read_bytes(path).map_err(|p| p.at(&shown))?;
    let hash = *blake3::hash(&bytes).as_bytes();
    let is_npz = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npz"));
    let (format, blocks) = if is_npz {
        (
            ModelFormat::Npz,
            vec![npz::read(&bytes).map_err(|p| p.at(&shown))?],
        )
    } else {
        rfile::read(&bytes).map_err(|p| p.at(&shown))?
    };
    let model = GriddedModel {
        path: shown.clone(),
        format,
        blocks,
        hash,
    };
    model.check_nodes().map_err(|p| p.at(&shown))?;
    model.check_covers(domain).map_err(|p| p.at(&shown))?;
    Ok(model)
}

/// The bytes of a model file (at most [`MAX_MODEL_BYTES`]).
fn read_bytes(path: &Path) -> Result<Vec<u8>, ModelProblem> {
    use std::io::Read;
    let expected = "a readable .npz (x, y, z, rho, c_p, c_s) or SW4 rfile (the path is \
                    relative to the scene file's directory)";
    let io = |e: std::io::Error| ModelProblem::new(format!("cannot read it: {e}"), expected);
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(ModelProblem::new("not a file", expected));
    }
    if meta.len() > MAX_MODEL_BYTES {
        return Err(ModelProblem::new(
            format!("{} bytes", meta.len()),
            format!("a model of at most {} GiB", MAX_MODEL_BYTES >> 30),
        ));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .map_err(io)?
        .take(MAX_MODEL_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    Ok(bytes)
}
