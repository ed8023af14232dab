//! A scene file's text to a checked [`SceneSpec`], and back: the TOML read, `--set`
//! overrides applied, the variant's defaults filled in, the table deserialised (its errors in
//! the scene's words: `crate::keys`), then the values checked (`crate::validate`).

use crate::error::SceneError;
use crate::keys::{self, Repaired, Unrepairable};
use crate::spec::{fill_variant_defaults, SceneSpec, DEFAULT_SCENE_TOML};

impl SceneSpec {
    /// The embedded default scene (the paper's test).
    pub fn paper_default() -> Self {
        Self::parse(DEFAULT_SCENE_TOML).expect("the embedded default scene is valid")
    }

    /// Parses and validates a scene file.
    pub fn parse(text: &str) -> Result<Self, SceneError> {
        Self::parse_with_overrides(text, &[])
    }

    /// Parses a scene file, applies `KEY=VALUE` overrides by dotted path (values in TOML
    /// syntax; a bare word is taken as a string; `loads[0].min[2]` indexes an existing
    /// entry), then validates. The error is the first problem [`SceneSpec::check_text`]
    /// reports.
    pub fn parse_with_overrides(text: &str, overrides: &[String]) -> Result<Self, SceneError> {
        let mut table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| keys::syntax_problem(&e))?;
        for o in overrides {
            keys::apply_override(&mut table, o)?;
        }
        fill_variant_defaults(&mut table);
        let spec = keys::deserialize(&table).map_err(|f| f.problem)?;
        spec.validate()?;
        Ok(spec)
    }

    /// Every problem of a scene file with overrides, not only the first (`spm check`): the
    /// TOML syntax (alone: nothing else can be read), each override, each key the types
    /// refuse (unknown keys, wrong types, out-of-range enum words: the key is repaired and the
    /// file read again, so one bad key does not hide the next; `keys::repair`), then
    /// each independent group of value checks ([`SceneSpec::problems`]), less those about a
    /// list an entry was removed from (its entries shifted). Returns the scene when it
    /// parses.
    pub fn check_text(text: &str, overrides: &[String]) -> (Option<SceneSpec>, Vec<SceneError>) {
        let mut problems = Vec::new();
        let mut table: toml::Table = match text.parse() {
            Ok(t) => t,
            Err(e) => {
                return (None, vec![keys::syntax_problem(&e)]);
            }
        };
        for o in overrides {
            if let Err(e) = keys::apply_override(&mut table, o) {
                problems.push(e);
            }
        }
        fill_variant_defaults(&mut table);
        let mut shifted: Vec<String> = Vec::new();
        for _ in 0..64 {
            match keys::deserialize(&table) {
                Ok(spec) => {
                    let about_shifted = |e: &SceneError| match e {
                        SceneError::Invalid { key, .. } => shifted.iter().any(|l| {
                            key == l
                                || key.starts_with(&format!("{l}["))
                                || key.starts_with(&format!("{l}."))
                        }),
                        _ => false,
                    };
                    problems.extend(spec.problems().into_iter().filter(|e| !about_shifted(e)));
                    return (Some(spec), problems);
                }
                Err(failure) => {
                    // The same problem again: the repair did not take; stop.
                    if problems.contains(&failure.problem) {
                        break;
                    }
                    problems.push(failure.problem.clone());
                    match keys::repair(&mut table, &failure) {
                        Ok(Repaired::InPlace) => {}
                        Ok(Repaired::EntryRemoved(list)) => shifted.push(list),
                        Err(Unrepairable) => break,
                    }
                }
            }
        }
        (None, problems)
    }

    /// The scene as a TOML file (parses back to an equal scene).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a SceneSpec serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{PointsPerSide, Shepard};
    use spm_core::Material;

    #[test]
    fn default_scene_is_the_paper_test_and_round_trips() {
        let s = SceneSpec::paper_default();
        let p = s.particles().unwrap();
        assert_eq!(p.len(), 15 * 15 * 15);
        assert_eq!(p.dx(), 0.5);
        assert_eq!(s.material().unwrap(), Material::new(1.0, 1.0, 1.0).unwrap());
        assert_eq!(SceneSpec::parse(&s.to_toml()).unwrap(), s);
    }

    #[test]
    fn overrides_and_errors_name_the_key() {
        let s = SceneSpec::parse_with_overrides(
            DEFAULT_SCENE_TOML,
            &[
                // `shepard` is an option of the paper's operator (refused with galerkin).
                "formulation.variant=paper".into(),
                "lattice.n=9".into(),
                "kernel.h_over_dx=1.5".into(),
                "formulation.shepard=all".into(),
            ],
        )
        .unwrap();
        assert_eq!(s.lattice.n, Some(PointsPerSide::Same(9)));
        assert_eq!(s.kernel.h_over_dx, 1.5);
        assert_eq!(s.formulation.shepard, Shepard::All);
        let cases = [
            ("kernel.h_over_dx=0", "kernel.h_over_dx"),
            ("kernel.h_over_dx=-1", "kernel.h_over_dx"),
            ("kernel.h_over_dx=nan", "kernel.h_over_dx"),
            ("lattice.n=1", "lattice.n[0]"),
            ("material.mu=0", "material.mu"),
            ("material.lambda=-0.7", "material.lambda"),
            ("material.rho=-1", "material.rho"),
            ("domain.max=[7,0,7]", "domain.max[1]"),
            ("filter.alpha=2", "filter.alpha"),
            ("kernel.h_oer_dx=1", "kernel"),
            ("formulation.shepard=sometimes", "formulation.shepard"),
            ("lattice.n=\"x\"", "lattice.n"),
        ];
        for (o, key) in cases {
            let e = SceneSpec::parse_with_overrides(DEFAULT_SCENE_TOML, &[o.to_string()])
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(key),
                "override {o}: error `{e}` does not name {key}"
            );
        }
    }
}
