//! Every value check the types do not make, each problem named by its key: `spm check` lists
//! them all ([`SceneSpec::problems`]), a parse reports the first ([`SceneSpec::validate`]).
//!
//! The groups, in the order their problems are reported, each with its first problem: the
//! geometry (box and lattice), the kernel, the material
//! ([`crate::spec::MaterialSection::material`]), the filter and de-convolution, the
//! formulation's options (`ranges.rs`); then the load cases (`cases.rs`): the layout and
//! names of `[[cases]]`, and in each case every load, body force, displacement and receiver
//! on its own, the edges two fixed faces share (`edges.rs`), and the case's time and output
//! (`ranges.rs`) and reference (`reference.rs`) settings. `notes.rs` says what a valid scene
//! does that its author may not expect.

mod cases;
mod edges;
mod materials;
mod notes;
mod ranges;
mod reference;
mod sources;

use crate::error::SceneError;
use crate::spec::SceneSpec;

impl SceneSpec {
    /// Checks every value range that the types do not (the first problem found).
    pub fn validate(&self) -> Result<(), SceneError> {
        match self.problems().into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Every group of value checks that fails, each with its first problem, in the order
    /// [`SceneSpec::validate`] reports them: the geometry (box and lattice), the kernel,
    /// the material, the filter and de-convolution, the formulation, the load cases.
    pub fn problems(&self) -> Vec<SceneError> {
        let groups: [&dyn Fn() -> Result<(), SceneError>; 5] = [
            &|| self.geometry_problem(),
            &|| self.kernel_problem(),
            &|| self.material_problem(),
            &|| self.smoothing_problem(),
            &|| self.formulation_problem(),
        ];
        let mut v: Vec<SceneError> = groups.iter().filter_map(|g| g().err()).collect();
        // The cases need a valid box and lattice.
        if groups[0]().is_ok() {
            // Each load, body force, displacement and receiver of each case on its own.
            v.extend(self.case_problems());
        }
        // A problem the cases meet again (the material, which the reference reads) is
        // listed once, where it was found first.
        let mut once: Vec<SceneError> = Vec::with_capacity(v.len());
        for e in v {
            if !once.contains(&e) {
                once.push(e);
            }
        }
        once
    }
}
