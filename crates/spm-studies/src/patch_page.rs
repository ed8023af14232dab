//! The patch-test pages (docs/patch-tests.md, docs/galerkin-patch-tests.md) of `spm
//! patch-test`: the residuals of exact static fields per row class and h/dx.

use crate::table::Table;
use spm_assembly::patch;
use std::path::Path;

/// The patch-test page of `galerkin` (docs/galerkin-patch-tests.md).
fn galerkin_patch_markdown(table: &[PatchRow], set: &[String]) -> String {
    let mut s = String::new();
    let sets: String = set.iter().map(|x| format!(" --set {x}")).collect();
    s += "# Patch tests of the galerkin formulation\n\n";
    s += &format!(
        "Regenerate: `cargo run --release -- patch-test --h-over-dx {}{sets} --markdown \
         docs/galerkin-patch-tests.md`. The tests `unit::galerkin` assert these residuals \
         below C·ε·‖L‖∞·max|u| (docs/galerkin.md).\n\n",
        table
            .iter()
            .map(|r| r.h_over_dx.to_string())
            .collect::<Vec<_>>()
            .join(",")
    );
    s += "Residual r = L u + f of an exact static field, max over the rows of each class, \
          dimensionless as for the paper's table (docs/patch-tests.md): translation \
          |r|/(μ/h²), rotation |r|/(μ|ω|/h), constant strain (f: the traction σ·n of each \
          face integrated against ψ_I with the same face points as the smoothed strains) \
          |r|/(|σ|_F/h). Rounding-level numbers in every class: the formulation is \
          consistent.\n\n";
    s + &patch_tables(table, 2)
}

/// One h/dx of the patch-test table.
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
pub struct PatchRow {
    pub h_over_dx: f64,
    pub lattice: [usize; 3],
    pub report: patch::PatchReport,
}

pub fn patch_markdown(
    table: &[PatchRow],
    scene: Option<&Path>,
    set: &[String],
    variant: spm_scene::spec::Variant,
) -> String {
    if variant.has_shape_functions() {
        return galerkin_patch_markdown(table, set);
    }
    let mut s = String::new();
    let scene_name = scene
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "the default scene".into());
    let sets: String = set.iter().map(|x| format!(" --set {x}")).collect();
    s += "# Patch tests of the paper's formulation\n\n";
    s += &format!(
        "Regenerate: `cargo run --release -- patch-test{} --json tests/reference/patch_tests_paper.json --markdown docs/patch-tests.md`\n\
         ({scene_name}{sets}). The test `unit::patch_tests` pins these numbers.\n\n",
        scene.map(|p| format!(" {}", p.display())).unwrap_or_default()
    );
    s += "Residual r = L u + B T of an exact static field, max over the rows of each class, dimensionless:\n\
          translation |r|/(μ/h²) (max over the three directions), infinitesimal rotation about the box centre\n\
          |r|/(μ|ω|/h), constant strain (with its traction T = σ·n on every facet) |r|/(|σ|_F/h).\n\
          A consistent method gives rounding-level numbers (≈1e-13); the paper's formulation does not\n\
          (FORMULATION.md): in the interior Σ_b K V_b = K0/dx² ≠ 0, and at the boundary the Shepard\n\
          volumes and areas add more.\n\n";
    s + &patch_tables(table, 4)
}

/// The per-h/dx tables of a patch-test page, residuals with `digits` decimals.
fn patch_tables(table: &[PatchRow], digits: usize) -> String {
    let mut s = String::new();
    for row in table {
        s += &format!(
            "## h/dx = {} (lattice {}×{}×{})\n\n",
            row.h_over_dx, row.lattice[0], row.lattice[1], row.lattice[2]
        );
        let mut t = Table::new([
            "row class",
            "rows",
            "translation",
            "rotation",
            "constant strain",
        ])
        .right(1..5);
        for c in &row.report.classes {
            t.row([
                c.class.name().to_string(),
                c.rows.to_string(),
                format!("{:.digits$e}", c.translation),
                format!("{:.digits$e}", c.rotation),
                format!("{:.digits$e}", c.constant_strain),
            ]);
        }
        s += &t.render();
        s += "\n";
    }
    s
}
