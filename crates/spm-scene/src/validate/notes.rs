//! What a valid scene does that its author may not expect: printed by `spm check` and
//! `spm run`, not refused.

use crate::geometry::{Face, FaceType};
use crate::spec::{LoadSpec, SceneSpec};

impl SceneSpec {
    /// What a valid scene does that its author may not expect, for `spm check` and `spm run`
    /// to print (not refused): a traction load whose patch reaches the edge of a `fixed`
    /// face loads the edge's prescribed particles, whose displacement the load cannot move,
    /// so that part of the resultant is not applied.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        let (Ok(domain), Ok((_, spacing, _))) = (self.region(), self.lattice_geometry()) else {
            return notes;
        };
        if let Ok(field) = self.material_field() {
            notes.extend(material_notes(&field));
        }
        for (case, (name, s)) in self.load_cases().into_iter().enumerate() {
            let prefix = if name.is_empty() {
                String::new()
            } else {
                format!("cases[{case}].")
            };
            for (i, l) in s.loads.iter().enumerate() {
                let LoadSpec::Traction { face, min, max, .. } = l;
                let k = face.axis();
                // The patch clipped to the face.
                let lo: [f64; 3] = std::array::from_fn(|a| min[a].max(domain.min[a]));
                let hi: [f64; 3] = std::array::from_fn(|a| max[a].min(domain.max[a]));
                let area = |lo: &[f64; 3], hi: &[f64; 3]| -> f64 {
                    (0..3)
                        .filter(|&a| a != k)
                        .map(|a| (hi[a] - lo[a]).max(0.0))
                        .product()
                };
                let total = area(&lo, &hi);
                if !(total > 0.0) {
                    continue;
                }
                for g in Face::ALL {
                    let a = g.axis();
                    if a == k || self.boundary.of(g) != FaceType::Fixed {
                        continue;
                    }
                    // The edge particles' share of the face: within dx_a / 2 of g.
                    let c = domain.face_coordinate(g);
                    let (mut slo, mut shi) = (lo, hi);
                    if g.is_max() {
                        slo[a] = slo[a].max(c - 0.5 * spacing[a]);
                    } else {
                        shi[a] = shi[a].min(c + 0.5 * spacing[a]);
                    }
                    let lost = area(&slo, &shi);
                    if lost > 0.0 {
                        notes.push(format!(
                            "{prefix}loads[{i}]: its patch reaches the edge with the fixed face \
                             {} (boundary.{} = \"fixed\"); about {:.1} % of its area lies on \
                             that edge's prescribed particles, so the load does not act there (summary.json: \
                             loads[{i}].resultant_on_prescribed, what the traction operator \
                             puts on them)",
                            g.name(),
                            g.name(),
                            100.0 * lost / total,
                        ));
                    }
                }
            }
        }
        notes
    }
}

/// The notes on a heterogeneous field: the model (its file, grid and node ranges), the
/// regions, and the speeds that set the resolution and the critical step.
fn material_notes(field: &crate::spec::MaterialField) -> Vec<String> {
    use spm_core::Num;
    let mut notes = Vec::new();
    if let Some(model) = &field.model {
        let r = model.ranges();
        notes.push(format!(
            "material.model {}: {}; rho in [{}, {}], c_p in [{}, {}], c_s in [{}, {}] \
             (trilinear in rho, c_p, c_s between nodes)",
            model.path,
            model.describe(),
            Num(r.rho[0]),
            Num(r.rho[1]),
            Num(r.c_p[0]),
            Num(r.c_p[1]),
            Num(r.c_s[0]),
            Num(r.c_s[1])
        ));
    }
    if field.is_homogeneous() {
        return notes;
    }
    let n = field.regions.len();
    let what = match (field.model.is_some(), n) {
        (true, 0) => "a gridded model".to_string(),
        (true, n) => format!(
            "{n} material region{} over a gridded model",
            if n == 1 { "" } else { "s" }
        ),
        (false, n) => format!(
            "{n} material region{} over the background",
            if n == 1 { "" } else { "s" }
        ),
    };
    notes.push(format!(
        "{what}: c_s from {} to {}, c_p up to {}; the slowest c_s sets the points per \
         wavelength, the fastest c_p the critical step (L holds each particle's ρ); a cell \
         the material varies across takes the harmonic means of λ and μ and the mean of ρ",
        Num(field.slowest_c_s()),
        Num(field.fastest_c_s()),
        Num(field.fastest_c_p())
    ));
    notes
}
