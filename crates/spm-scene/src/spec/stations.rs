//! The receivers of a `receivers_file`: SPECFEM3D Cartesian's STATIONS format, read from
//! text (the file itself is read by the run, relative to the scene file's directory).
//!
//! One station per line, six columns separated by blanks, in SPECFEM3D's order
//! `Station Network Latitude Longitude Elevation burial` (SPECFEM3D Cartesian user manual,
//! *Running the Solver*, the STATIONS file), which its Cartesian meshes read as
//!
//! ```text
//! STATION NETWORK Y X ELEVATION BURIAL
//! ```
//!
//! (latitude along y, longitude along x, burial measured down from the top surface, all in
//! the mesh's units). A station becomes the receiver `STATION` at x = X, y = Y,
//! z = z_min + BURIAL: spm's embedded scenes have the free surface at z_min with z
//! increasing into the medium, so BURIAL, a depth, adds to z_min. ELEVATION must be 0, as in
//! SPECFEM3D's own Cartesian examples: the box's top face is flat, a station's height below
//! it is its BURIAL, and a height above it would be outside the medium. NETWORK is kept as
//! the receiver's `network` (the SAC header KNETWK). Blank lines and lines starting with `#`
//! are skipped; numbers may use Fortran's `D` exponent (`1.5D3`).

use super::case::ReceiverSpec;

/// The columns of a STATIONS line, in order.
pub const COLUMNS: [&str; 6] = ["STATION", "NETWORK", "Y", "X", "ELEVATION", "BURIAL"];

/// One line of a STATIONS file.
#[derive(Clone, Debug, PartialEq)]
pub struct Station {
    /// The line it was read from (from 1).
    pub line: usize,
    pub name: String,
    pub network: String,
    pub y: f64,
    pub x: f64,
    pub elevation: f64,
    pub burial: f64,
}

impl Station {
    /// The receiver of this station in a box whose free surface is at `z_min`: `name` at
    /// (X, Y, z_min + BURIAL), the default snap, `network` kept.
    pub fn receiver(&self, z_min: f64) -> ReceiverSpec {
        ReceiverSpec {
            name: self.name.clone(),
            position: [self.x, self.y, z_min + self.burial],
            snap: None,
            network: Some(self.network.clone()),
        }
    }
}

/// What is wrong with a STATIONS file: the line and the column.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StationsError {
    #[error("line {line}, {field}: {message}")]
    Field {
        line: usize,
        field: &'static str,
        message: String,
    },
    #[error("no station (one per line: STATION NETWORK Y X ELEVATION BURIAL)")]
    Empty,
}

/// A number of a STATIONS line (Rust's syntax, or Fortran's with a `D` exponent).
fn number(text: &str) -> Option<f64> {
    text.parse::<f64>()
        .ok()
        .or_else(|| text.replace(['d', 'D'], "e").parse::<f64>().ok())
}

/// The stations of a STATIONS file's text, in order: six columns per line, finite numbers,
/// ELEVATION 0 and BURIAL ≥ 0 (the module docs). Names and networks are checked as
/// receivers' are, by the scene's validation.
pub fn parse_stations(text: &str) -> Result<Vec<Station>, StationsError> {
    let mut stations = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let body = raw.trim();
        if body.is_empty() || body.starts_with('#') {
            continue;
        }
        let field = |field: &'static str, message: String| StationsError::Field {
            line,
            field,
            message,
        };
        let cols: Vec<&str> = body.split_whitespace().collect();
        if cols.len() != COLUMNS.len() {
            return Err(field(
                "columns",
                format!("{} columns, expected 6: {}", cols.len(), COLUMNS.join(" ")),
            ));
        }
        let mut values = [0.0; 4];
        for (k, v) in values.iter_mut().enumerate() {
            let (name, text) = (COLUMNS[k + 2], cols[k + 2]);
            *v = match number(text) {
                Some(x) if x.is_finite() => x,
                Some(_) => return Err(field(name, format!("{text}: expected a finite number"))),
                None => return Err(field(name, format!("`{text}` is not a number"))),
            };
        }
        let [y, x, elevation, burial] = values;
        if elevation != 0.0 {
            return Err(field(
                "ELEVATION",
                format!(
                    "{}: expected 0 (the box's top face, the free surface z = z_min, is flat: \
                     a station's place below it is its BURIAL, and above it is outside the \
                     medium)",
                    cols[4]
                ),
            ));
        }
        if burial < 0.0 {
            return Err(field(
                "BURIAL",
                format!(
                    "{}: expected a depth >= 0 below the free surface z = z_min (z = z_min + \
                     BURIAL; a negative burial is above the box)",
                    cols[5]
                ),
            ));
        }
        stations.push(Station {
            line,
            name: cols[0].to_string(),
            network: cols[1].to_string(),
            y,
            x,
            elevation,
            burial,
        });
    }
    if stations.is_empty() {
        return Err(StationsError::Empty);
    }
    Ok(stations)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stations_are_read_in_specfem3d_s_column_order() {
        let text = "# name net y x elevation burial\n\
                    S001  XX  2.5  1.0  0.0  0.0\n\
                    \n\
                    \tDEEP  YY  3.0  4.0  0  1.5D0\n";
        let s = parse_stations(text).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(
            (s[0].line, s[0].name.as_str(), s[0].network.as_str()),
            (2, "S001", "XX")
        );
        assert_eq!((s[0].x, s[0].y, s[0].burial), (1.0, 2.5, 0.0));
        assert_eq!((s[1].line, s[1].x, s[1].y, s[1].burial), (4, 4.0, 3.0, 1.5));
        let r = s[1].receiver(-2.0);
        assert_eq!(r.name, "DEEP");
        assert_eq!(r.position, [4.0, 3.0, -0.5]);
        assert_eq!(r.network.as_deref(), Some("YY"));
        assert_eq!(r.snap, None);
    }

    #[test]
    fn a_bad_line_is_named_with_its_column() {
        let bad = |text: &str| parse_stations(text).unwrap_err().to_string();
        assert_eq!(
            bad("A XX 1 2 0 0\nB XX 1 2 0\n"),
            "line 2, columns: 5 columns, expected 6: STATION NETWORK Y X ELEVATION BURIAL"
        );
        assert_eq!(bad("A XX 1 east 0 0"), "line 1, X: `east` is not a number");
        assert_eq!(
            bad("A XX nan 2 0 0"),
            "line 1, Y: nan: expected a finite number"
        );
        assert!(bad("A XX 1 2 10 0").starts_with("line 1, ELEVATION: 10: expected 0"));
        assert!(bad("A XX 1 2 0 -1").starts_with("line 1, BURIAL: -1: expected a depth >= 0"));
        assert_eq!(
            bad("# only a comment\n\n"),
            "no station (one per line: STATION NETWORK Y X ELEVATION BURIAL)"
        );
    }
}
