//! The bench's page: the machine line, its tables as Markdown and its rows as CSV.

use super::bandwidth::BandwidthReport;
use crate::table::Table;
use serde::Serialize;

/// The machine the bench ran on: CPU model (from /proc/cpuinfo), logical cores, memory, and
/// the UTC date.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let mem = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(String::new(), |kb| {
            format!(", {:.0} GiB", kb / 1024.0 / 1024.0)
        });
    format!("{cpu}, {cores} cores{mem}; {}", utc_date())
}

/// Today's date (UTC) as YYYY-MM-DD, from the system clock (Hinnant's civil-from-days).
fn utc_date() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The report's tables as Markdown.
pub fn markdown(r: &BandwidthReport) -> String {
    let mut limits = Table::new([
        "threads",
        "triad GB/s",
        "FMA limit GFMA/s",
        "FMA instructions",
    ]);
    for t in &r.triad {
        let p = r.fma_peak.iter().find(|p| p.threads == t.threads);
        limits.row([
            t.threads.to_string(),
            format!("{:.2}", t.gb_s),
            p.map_or("".into(), |p| format!("{:.2}", p.gfma_s)),
            p.map_or("".into(), |p| p.instructions.clone()),
        ]);
    }
    let mut kernels = Table::new([
        "formulation",
        "n",
        "h/dx",
        "storage",
        "threads",
        "MB moved",
        "mat-vec s",
        "GB/s",
        "of triad",
        "GFMA/s",
        "of FMA limit",
        "of the binding limit",
        "× sprs",
        "step / mat-vec",
        "speed-up 1→2",
        "max rel. diff",
    ]);
    for k in &r.kernels {
        kernels.row([
            k.formulation.clone(),
            format!("{}³", k.n),
            format!("{:.2}", k.h_over_dx),
            k.storage.clone(),
            k.threads.to_string(),
            format!("{:.1}", k.matvec_bytes as f64 / 1e6),
            format!("{:.3e}", k.matvec_s),
            format!("{:.2}", k.gb_s),
            format!("{:.2}", k.of_triad),
            format!("{:.2}", k.gfma_s),
            format!("{:.2}", k.of_fma_peak),
            format!("{:.2} ({})", k.of_limit, k.bound),
            if k.vs_sprs.is_nan() {
                "—".into()
            } else {
                format!("{:.2}", k.vs_sprs)
            },
            format!("{:.2}", k.step_over_matvec),
            if k.threads == 1 || !k.speedup.is_finite() {
                "".into()
            } else {
                format!("{:.2}", k.speedup)
            },
            format!("{:.1e}", k.max_rel_diff),
        ]);
    }
    let mut cases = Table::new([
        "formulation",
        "n",
        "h/dx",
        "k",
        "mat-vec s per case",
        "step s per case",
        "per case / k = 1",
    ]);
    for c in &r.cases {
        cases.row([
            c.formulation.clone(),
            format!("{}³", c.n),
            format!("{:.2}", c.h_over_dx),
            c.k.to_string(),
            format!("{:.3e}", c.matvec_per_case_s),
            format!("{:.3e}", c.step_per_case_s),
            format!("{:.2}", c.relative),
        ]);
    }
    let mut assembly = Table::new([
        "formulation",
        "n",
        "h/dx",
        "particles",
        "blocks",
        "estimate MB",
        "L MB",
        "threads",
        "assembly s",
        "blocks/s",
    ]);
    for a in &r.assembly {
        assembly.row([
            a.formulation.clone(),
            format!("{}³", a.n),
            format!("{:.2}", a.h_over_dx),
            a.particles.to_string(),
            a.blocks.to_string(),
            format!("{:.0}", a.estimate_mb),
            format!("{:.0}", a.l_mb),
            a.threads.to_string(),
            format!("{:.2}", a.seconds),
            format!("{:.2e}", a.blocks_per_s),
        ]);
    }
    let mut md = format!("{limits}\n{kernels}\n{cases}\n{assembly}");
    for s in &r.skipped {
        md += &format!(
            "\nSkipped {} {}³ at h/dx {}: {}.\n",
            s.formulation, s.n, s.h_over_dx, s.reason
        );
    }
    md
}

/// The rows as CSV, one column per field in declaration order.
pub fn csv<T: Serialize>(rows: &[T]) -> String {
    let mut out = String::new();
    for (i, r) in rows.iter().enumerate() {
        let fields = fields(r);
        if i == 0 {
            out += &fields
                .iter()
                .map(|(k, _)| k.as_str())
                .collect::<Vec<_>>()
                .join(",");
            out.push('\n');
        }
        out += &fields
            .iter()
            .map(|(_, v)| v.as_str())
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
    }
    out
}

/// The fields of a struct row in declaration order (the JSON of a struct keeps it; serde_json
/// without `preserve_order` sorts maps, so the order is read back from the serialised text).
fn fields<T: Serialize>(r: &T) -> Vec<(String, String)> {
    let text = serde_json::to_string(r).expect("rows serialise");
    let mut de = serde_json::Deserializer::from_str(&text);
    let mut out = Vec::new();
    // A struct serialises as one flat object of scalars: walk it token by token.
    use serde::de::{Deserializer, MapAccess, Visitor};
    struct Fields<'a>(&'a mut Vec<(String, String)>);
    impl<'de> Visitor<'de> for Fields<'_> {
        type Value = ();
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a flat struct")
        }
        fn visit_map<M: MapAccess<'de>>(self, mut m: M) -> Result<(), M::Error> {
            while let Some((k, v)) = m.next_entry::<String, serde_json::Value>()? {
                let cell = match v {
                    serde_json::Value::String(s) => s,
                    other => other.to_string(),
                };
                self.0.push((k, cell));
            }
            Ok(())
        }
    }
    de.deserialize_map(Fields(&mut out)).expect("a flat struct");
    out
}
