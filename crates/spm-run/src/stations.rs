//! `receivers_file`: a scene's STATIONS files read and their stations made its receivers
//! (`spm_scene::spec::stations` parses the text; this module reads the files).
//!
//! The scene parser reads no file, so a `receivers_file` is resolved where the scene's other
//! files are read, relative to the same directory (the scene file's, `RunOptions::base_dir`):
//! by [`crate::run`] before anything else (so every check, the plan and the outputs see the
//! stations as the scene's receivers, and `OUT/scene.toml` lists them: a resume or a rerun
//! of that file needs no STATIONS file), and by `spm check` ([`check`]). A problem names the
//! key (`receivers_file`, `cases[i].receivers_file`), the file, the line and the column;
//! one the scene's validation finds in a station's receiver (a name used twice, a position
//! off the box) is named the same way.

use crate::RunError;
use spm_scene::spec::stations::{parse_stations, StationsError};
use spm_scene::spec::ReceiverSpec;
use spm_scene::{SceneError, SceneSpec};
use std::path::{Path, PathBuf};

/// The largest STATIONS file read: 64 MiB of text (about a million stations).
const MAX_STATIONS_BYTES: u64 = 64 << 20;

/// Where the receivers of one load case came from.
struct Origin {
    /// `""` for the top-level case, `cases[q].` for a `[[cases]]` entry.
    prefix: String,
    path: PathBuf,
    /// Each receiver's line in the file.
    lines: Vec<usize>,
}

/// Whether any case of `spec` takes its receivers from a file.
pub fn has_receivers_files(spec: &SceneSpec) -> bool {
    spec.receivers_file.is_some() || spec.cases.iter().any(|c| c.receivers_file.is_some())
}

/// `spec` with every `receivers_file` read (relative to `base_dir`) and replaced by its
/// stations as `receivers`, checked as the scene's receivers are; the first problem
/// otherwise. A scene without such files is returned as it is.
pub fn resolve(spec: &SceneSpec, base_dir: &Path) -> Result<SceneSpec, RunError> {
    if !has_receivers_files(spec) {
        return Ok(spec.clone());
    }
    spec.validate()?;
    let (resolved, problems) = check(spec, base_dir);
    match problems.into_iter().next() {
        Some(e) => Err(e),
        None => Ok(resolved),
    }
}

/// Every problem of `spec`'s STATIONS files (`spm check`, of a scene valid otherwise): files
/// that cannot be read or parsed, then the scene's problems with their stations as its
/// receivers, each named by its file, line and column. Returns the scene with the files that
/// could be read resolved.
pub fn check(spec: &SceneSpec, base_dir: &Path) -> (SceneSpec, Vec<RunError>) {
    let mut out = spec.clone();
    let mut origins = Vec::new();
    let mut problems = Vec::new();
    let z_min = spec.domain.min[2];
    let mut take =
        |prefix: String, file: &mut Option<String>, receivers: &mut Vec<ReceiverSpec>| {
            let Some(name) = file.take() else {
                return;
            };
            let key = format!("{prefix}receivers_file");
            let path = base_dir.join(&name);
            match read_stations(&path) {
                Ok(stations) => {
                    *receivers = stations.iter().map(|s| s.receiver(z_min)).collect();
                    let lines = stations.iter().map(|s| s.line).collect();
                    origins.push(Origin {
                        prefix,
                        path,
                        lines,
                    });
                }
                Err(message) => {
                    problems.push(RunError::Input { key, message });
                    *file = Some(name);
                }
            }
        };
    take(String::new(), &mut out.receivers_file, &mut out.receivers);
    for (q, c) in out.cases.iter_mut().enumerate() {
        take(
            format!("cases[{q}]."),
            &mut c.receivers_file,
            &mut c.receivers,
        );
    }
    if problems.is_empty() {
        problems.extend(out.problems().into_iter().map(|e| locate(e, &origins)));
    }
    (out, problems)
}

/// The stations of the file at `path`, or why not (the path, and the line and column).
fn read_stations(path: &Path) -> Result<Vec<spm_scene::spec::stations::Station>, String> {
    use std::io::Read;
    let shown = path.display();
    let io = |e: std::io::Error| format!("cannot read {shown}: {e}");
    if !std::fs::metadata(path).map_err(io)?.is_file() {
        return Err(format!(
            "{shown} is not a file (expected a STATIONS file: STATION NETWORK Y X ELEVATION \
             BURIAL per line)"
        ));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(io)?
        .take(MAX_STATIONS_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_STATIONS_BYTES {
        return Err(format!(
            "{shown} is larger than {} MiB (a STATIONS file is text)",
            MAX_STATIONS_BYTES >> 20
        ));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        format!(
            "{shown} is not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        )
    })?;
    parse_stations(&text).map_err(|e: StationsError| match e {
        StationsError::Empty => format!("{shown}: {e}"),
        e => format!("{shown} {e}"),
    })
}

/// A problem of the resolved scene: one about a receiver read from a file, named by the
/// file's line and column (`STATIONS line 3, BURIAL: receivers[2].position[2] = …`), under
/// the case's `receivers_file` key; any other as it is.
fn locate(e: SceneError, origins: &[Origin]) -> RunError {
    let SceneError::Invalid { key, .. } = &e else {
        return e.into();
    };
    for o in origins {
        let Some(rest) = key.strip_prefix(&format!("{}receivers[", o.prefix)) else {
            continue;
        };
        let Some((index, field)) = rest.split_once(']') else {
            continue;
        };
        let Some(line) = index.parse::<usize>().ok().and_then(|i| o.lines.get(i)) else {
            continue;
        };
        let column = match field {
            ".name" => "STATION",
            ".network" => "NETWORK",
            ".position[0]" => "X",
            ".position[1]" => "Y",
            ".position[2]" => "BURIAL (z = z_min + BURIAL)",
            ".position" => "X, Y, BURIAL",
            _ => "the station",
        };
        // The scene's own key, relative to the case (the file is the case's).
        let shown = e.to_string();
        let shown = shown.strip_prefix(&o.prefix).unwrap_or(&shown);
        return RunError::Input {
            key: format!("{}receivers_file", o.prefix),
            message: format!("{} line {line}, {column}: {shown}", o.path.display()),
        };
    }
    e.into()
}
