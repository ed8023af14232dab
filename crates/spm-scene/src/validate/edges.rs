//! The edges two faces share whose boundary types contradict each other.

use crate::error::SceneError;
use crate::geometry::{Face, FaceType};
use crate::spec::SceneSpec;

impl SceneSpec {
    /// Boundary types that contradict each other on an edge two faces share: two `fixed`
    /// faces whose prescribed displacements differ (a face without a `[[displacements]]`
    /// entry is fixed at zero). Their edge's particles cannot take both values; eq. (30)
    /// would give them a blend of the two that neither face asked for. The other pairs are
    /// compatible: a mirror face next to a fixed (zero), transmitting or free face holds
    /// both conditions (the images of a fixed or transmitting face are fixed or
    /// transmitting), and the precedence of [`crate::spec::BoundarySection`] decides only
    /// which constraint an edge particle is assembled with. (A prescribed displacement
    /// with a mirror face anywhere is refused on its own.)
    pub(super) fn edge_problems(&self) -> Vec<SceneError> {
        let mut problems = Vec::new();
        let entry = |f: Face| self.displacements.iter().position(|d| d.face == f);
        let is_zero = |i: Option<usize>| {
            i.is_none_or(|i| self.displacements[i].displacement.iter().all(|&x| x == 0.0))
        };
        for (n, &f) in Face::ALL.iter().enumerate() {
            for &g in &Face::ALL[n + 1..] {
                if f.axis() == g.axis()
                    || self.boundary.of(f) != FaceType::Fixed
                    || self.boundary.of(g) != FaceType::Fixed
                {
                    continue;
                }
                let (df, dg) = (entry(f), entry(g));
                let equal = |(a, b): (usize, usize)| {
                    let (a, b) = (&self.displacements[a], &self.displacements[b]);
                    a.displacement == b.displacement && a.time == b.time
                };
                if (is_zero(df) && is_zero(dg)) || df.zip(dg).is_some_and(equal) {
                    continue;
                }
                let describe = |face: Face, d: Option<usize>| match d {
                    Some(i) => format!(
                        "boundary.{} by displacements[{i}] = {:?}",
                        face.name(),
                        self.displacements[i].displacement
                    ),
                    None => format!("boundary.{} at zero", face.name()),
                };
                // The later entry: the one that disagrees with what came before.
                let i = df.max(dg).expect("one face has an entry");
                problems.push(SceneError::invalid(
                    format!("displacements[{i}].face"),
                    self.displacements[i].face.name(),
                    format!(
                        "a prescribed displacement that agrees with the fixed face it shares an \
                         edge with: {} and {} meet there (give both the same displacement and \
                         time function, or make one free or transmitting)",
                        describe(f, df),
                        describe(g, dg)
                    ),
                ));
            }
        }
        problems
    }
}
