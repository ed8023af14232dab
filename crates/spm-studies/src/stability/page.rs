//! `spm stability`: the stability cases of `spm_studies::stability` as a doc page with CSV.

use crate::stability::{cases, run_case, Outcome};
use crate::table::Table;
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;

fn opt(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.2e}"))
}

pub fn stability(out: &Path, runs: &Path, only: &[String]) -> Result<()> {
    std::fs::create_dir_all(out)?;
    let selected: Vec<_> = cases()
        .into_iter()
        .filter(|c| only.is_empty() || only.iter().any(|o| c.name.contains(o.as_str())))
        .collect();
    let mut rows: Vec<Outcome> = Vec::new();
    for (i, c) in selected.iter().enumerate() {
        let t = std::time::Instant::now();
        let dir = runs.join(c.name);
        let _ = std::fs::remove_dir_all(&dir);
        let o = run_case(c, &dir);
        eprintln!(
            "  [{}/{}] {}: {} — {} ({:.1} s)",
            i + 1,
            selected.len(),
            c.name,
            o.status,
            o.verdict,
            t.elapsed().as_secs_f64()
        );
        rows.push(o);
    }
    let mut csv = String::from(
        "name,status,as_expected,particles,steps,dt,dt_over_critical,dt_c_cp_over_dx,max_abs_v,\
         energy_drift,centre_error,centre_error_smoothed,scale_deviation,warnings\n",
    );
    let o2 = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:e}"));
    for o in &rows {
        writeln!(
            csv,
            "{},{},{},{},{},{:e},{},{},{:e},{},{},{},{},{}",
            o.name,
            o.status,
            o.as_expected,
            o.particles,
            o.steps,
            o.dt,
            o.dt_over_critical,
            o.dt_c_cp_over_dx,
            o.max_abs_v,
            o2(o.energy_drift),
            o2(o.centre_error),
            o2(o.centre_error_smoothed),
            o2(o.scale_deviation),
            o.warnings.len()
        )?;
    }
    std::fs::write(out.join("stability.csv"), &csv)?;

    let mut md = String::new();
    let cmd = if only.is_empty() {
        format!("cargo run --release -- stability --out {}", out.display())
    } else {
        format!(
            "cargo run --release -- stability --out {} --only {}",
            out.display(),
            only.join(",")
        )
    };
    writeln!(md, "# Stability at the extremes\n")?;
    writeln!(
        md,
        "Regenerate: `{cmd}` (the same cases, with the same checks, are the tests \
         `unit::stability`).\n\n\
         Each case is the embedded Lamb scene with the overrides listed below the table \
         (each run's full scene is `out/stability/NAME/scene.toml`). A case either runs bounded or stops with an error that names its cause; it states \
         what it expects and the table says whether it did. Columns: particles, steps run (for \
         a diverged run: the step it stopped at), Δt/Δt_c, Δt_c·c_p/dx (how the automatic \
         step follows the P speed), max |v| over the receivers, the energy drift after the \
         load (central differences, free faces: relative spread (max − min)/max of the \
         discrete energy; with dashpots: its largest relative increase between samples; \
         generalized-α, galerkin's default integrator: its largest excess over its value two \
         steps after the load, which this dissipative scheme must not exceed), the v_z error \
         at the centre where \
         the Lamb reference applies (in brackets: that of the raw particle series, where the \
         receivers are de-convolved by eq. (38) or interpolated), and for the scaled cases the largest deviation of the \
         dimensionless receivers (t/s, u/s, v) from the unscaled run's, relative to each \
         receiver's peak.\n"
    )?;
    let mut table = Table::new([
        "case",
        "what",
        "outcome",
        "as expected",
        "particles",
        "steps",
        "Δt/Δt_c",
        "Δt_c c_p/dx",
        "max |v|",
        "energy drift",
        "centre error",
        "scale deviation",
    ]);
    for o in &rows {
        table.row([
            format!("`{}`", o.name),
            o.what.clone(),
            o.status.clone(),
            if o.as_expected {
                format!("yes: {}", o.verdict)
            } else {
                format!("**no**: {}", o.verdict)
            },
            o.particles.to_string(),
            o.steps.to_string(),
            format!("{:.3}", o.dt_over_critical),
            format!("{:.4}", o.dt_c_cp_over_dx),
            format!("{:.3e}", o.max_abs_v),
            opt(o.energy_drift),
            match (o.centre_error, o.centre_error_smoothed) {
                (Some(e), Some(sm)) => format!("{e:.2e} (smoothed {sm:.2e})"),
                (e, _) => opt(e),
            },
            opt(o.scale_deviation),
        ]);
    }
    md.push_str(&table.render());
    writeln!(md, "\n## Overrides of each case\n")?;
    for o in &rows {
        writeln!(md, "- `{}`: `{}`", o.name, o.sets.join("` `"))?;
    }
    writeln!(md, "\n## Messages and warnings\n")?;
    for o in &rows {
        if o.message.is_empty() && o.warnings.is_empty() {
            continue;
        }
        writeln!(md, "- `{}`:", o.name)?;
        if !o.message.is_empty() {
            writeln!(md, "  - error: {}", o.message.replace('\n', " "))?;
        }
        for w in &o.warnings {
            writeln!(md, "  - warning: {w}")?;
        }
    }
    std::fs::write(out.join("README.md"), &md)?;
    println!("{md}");
    let failed: Vec<&str> = rows
        .iter()
        .filter(|o| !o.as_expected)
        .map(|o| o.name.as_str())
        .collect();
    if !failed.is_empty() {
        anyhow::bail!("cases not as expected: {}", failed.join(", "));
    }
    Ok(())
}
