//! The outputs of `spm study`: `study.csv`, `pareto.png` and `study.md`.

use super::{Point, Row, StudyArgs};
use crate::table::Table;
use anyhow::Result;
use spm_plot::{Figure, Marker, Panel, Series};
use std::fmt::Write as _;

/// Indices of the Pareto front of (cost, error): each point is cheaper than every point
/// with a lower error (lower by more than [`FRONT_RESOLUTION`]). Sorted by cost; ties by
/// error, then name.
pub fn pareto(rows: &[(&Point, Row)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i].1.error().is_finite() && rows[i].1.cost().is_finite())
        .collect();
    idx.sort_by(|&i, &j| {
        rows[i]
            .1
            .cost()
            .total_cmp(&rows[j].1.cost())
            .then(rows[i].1.error().total_cmp(&rows[j].1.error()))
            .then(rows[i].0.name.cmp(&rows[j].0.name))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if rows[i].1.error() < best * (1.0 - FRONT_RESOLUTION) {
            best = rows[i].1.error();
            front.push(i);
        }
    }
    front
}

/// Relative error differences below which two points count as equally accurate on the front
/// (so a dearer point that is better only in the fourth digit, e.g. f32 values against
/// f64, does not join it).
pub const FRONT_RESOLUTION: f64 = 1e-3;

pub(super) fn write_outputs(a: &StudyArgs, rows: &[(&Point, Row)]) -> Result<()> {
    let receivers: Vec<String> = {
        let mut r: Vec<String> = rows
            .iter()
            .flat_map(|(_, r)| r.errors.keys().cloned())
            .collect();
        r.sort();
        r.dedup();
        r
    };
    let front = pareto(rows);
    study_csv(a, rows, &receivers, &front)?;
    pareto_figure(a, rows, &front)?;
    let mut md = String::new();
    page_head(a, rows, &receivers, &mut md)?;
    front_table(rows, &receivers, &front, &mut md)?;
    budget_table(rows, &front, &mut md)?;
    storage_table(rows, &mut md)?;
    let failed: Vec<&(&Point, Row)> = rows
        .iter()
        .filter(|(_, r)| r.status != "completed")
        .collect();
    if !failed.is_empty() {
        writeln!(md, "\n## Points that did not complete\n")?;
        for (p, r) in failed {
            writeln!(md, "- `{}`: {} — {}", p.name, r.status, r.message)?;
        }
    }
    std::fs::write(a.out.join("study.md"), &md)?;
    println!("{md}");
    Ok(())
}

/// `study.csv`: every point, its costs and per-receiver errors, and whether it is on the
/// Pareto front.
fn study_csv(
    a: &StudyArgs,
    rows: &[(&Point, Row)],
    receivers: &[String],
    front: &[usize],
) -> Result<()> {
    let on_front = |i: usize| front.contains(&i);
    let mut csv = String::from(
        "name,variant,n,h_over_dx,reciprocal_mass,filter_alpha,deconvolution,iterations,\
         precision,storage,status,particles,nnz_blocks,bytes_per_step,steps,assembly_s,load_s,\
         critical_s,stepping_s,cost_s,peak_memory_mb,operators",
    );
    for r in receivers {
        write!(csv, ",error_{r}")?;
    }
    csv += ",error_mean,pareto,message\n";
    for (i, (p, r)) in rows.iter().enumerate() {
        write!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.1},{}",
            p.name,
            p.variant,
            p.n,
            p.h,
            p.gamma.map_or(String::new(), |g| g.to_string()),
            p.alpha,
            p.deconvolution,
            p.iterations,
            p.precision,
            p.storage,
            r.status,
            r.particles,
            r.nnz_blocks,
            r.bytes_per_step,
            r.steps,
            r.assembly_s,
            r.load_s,
            r.critical_s,
            r.stepping_s,
            r.cost(),
            r.peak_memory_mb,
            r.operators
        )?;
        for name in receivers {
            write!(
                csv,
                ",{}",
                r.errors
                    .get(name)
                    .map_or(String::new(), |e| format!("{e:.5}"))
            )?;
        }
        writeln!(
            csv,
            ",{},{},\"{}\"",
            if r.error().is_finite() {
                format!("{:.5}", r.error())
            } else {
                String::new()
            },
            on_front(i),
            r.message.replace('"', "'")
        )?;
    }
    std::fs::write(a.out.join("study.csv"), &csv)?;

    Ok(())
}

/// `pareto.png`: every point by formulation and precision, the front as a line.
fn pareto_figure(a: &StudyArgs, rows: &[(&Point, Row)], front: &[usize]) -> Result<()> {
    let mut panel = Panel::new()
        .title("mean v_z error of the receivers against cost (assembly + critical step + stepping)")
        .x_label("cost [s]")
        .y_label("relative L2 error of v_z, mean of the receivers")
        .log_x()
        .log_y();
    for (k, variant) in ["paper", "galerkin"].iter().enumerate() {
        for prec in ["f64", "f32"] {
            let sel: Vec<&(&Point, Row)> = rows
                .iter()
                .filter(|(p, r)| {
                    p.variant == *variant && p.precision == prec && r.error().is_finite()
                })
                .collect();
            if sel.is_empty() {
                continue;
            }
            let x: Vec<f64> = sel.iter().map(|(_, r)| r.cost().max(1e-3)).collect();
            let y: Vec<f64> = sel.iter().map(|(_, r)| r.error()).collect();
            panel = panel.plot(
                Series::points(format!("{variant} ({prec})"), &x, &y)
                    .color(spm_plot::Color::palette(k))
                    .marker(if prec == "f64" {
                        Marker::Circle
                    } else {
                        Marker::Square
                    }),
            );
        }
    }
    let fx: Vec<f64> = front.iter().map(|&i| rows[i].1.cost().max(1e-3)).collect();
    let fy: Vec<f64> = front.iter().map(|&i| rows[i].1.error()).collect();
    if !fx.is_empty() {
        panel = panel.plot(
            Series::line("Pareto front", &fx, &fy)
                .color(spm_plot::Color::palette(3))
                .width(2.0),
        );
    }
    Figure::grid(1, 1, 1300, 700)
        .title("spm study: the speed/accuracy trade (Lamb test)")
        .with_panel(panel)
        .write_png(a.out.join("pareto.png"))?;

    Ok(())
}

/// The page's title, the command that regenerates it, and what error and cost mean.
fn page_head(
    a: &StudyArgs,
    rows: &[(&Point, Row)],
    receivers: &[String],
    md: &mut String,
) -> Result<()> {
    let mut cmd = String::from("cargo run --release -- study");
    if let Some(s) = a.scene {
        write!(cmd, " {}", s.display())?;
    }
    for s in a.sets {
        write!(cmd, " --set '{s}'")?;
    }
    write!(cmd, " --out {}", a.out.display())?;
    if a.full {
        cmd += " --full";
    }
    if !a.n.is_empty() {
        write!(
            cmd,
            " --n {}",
            a.n.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(",")
        )?;
    }
    if !a.only.is_empty() {
        write!(cmd, " --only {}", a.only.join(","))?;
    }
    writeln!(md, "# The speed/accuracy trade\n")?;
    writeln!(
        md,
        "Regenerate: `{cmd}` ({} points; machine: {} cores). Error: the relative L2 error of \
         v_z over t ∈ [0, 6] against the analytic solution, mean of the receivers ({}). \
         Cost: the seconds a fresh geometry costs — assembly and the critical step (both \
         measured by the first point of each geometry, which rebuilds its store entry; the \
         others load them), and the stepping. Peak memory is the run's process; the first point of a \
         geometry includes its assembly. Every row, with per-receiver errors, nnz, bytes \
         per step and peak memory: [study.csv](study.csv).\n",
        rows.len(),
        std::thread::available_parallelism().map_or(1, |c| c.get()),
        receivers.join(", ")
    )?;
    writeln!(md, "![error against cost](pareto.png)\n")?;
    Ok(())
}

/// The points of the Pareto front.
fn front_table(
    rows: &[(&Point, Row)],
    receivers: &[String],
    front: &[usize],
    md: &mut String,
) -> Result<()> {
    writeln!(md, "## The Pareto front\n")?;
    let mut table = Table::new(
        ["point", "cost s", "error (mean)"]
            .into_iter()
            .chain(receivers.iter().map(String::as_str))
            .chain(["steps", "blocks of L", "MB per step", "peak MB"]),
    );
    for &i in front {
        let (p, r) = &rows[i];
        let mut cells = vec![
            format!("`{}`", p.name),
            format!("{:.2}", r.cost()),
            format!("{:.3}", r.error()),
        ];
        cells.extend(
            receivers
                .iter()
                .map(|name| r.errors.get(name).map_or("—".into(), |e| format!("{e:.3}"))),
        );
        cells.extend([
            r.steps.to_string(),
            r.nnz_blocks.to_string(),
            format!("{:.1}", r.bytes_per_step as f64 / 1e6),
            format!("{:.0}", r.peak_memory_mb),
        ]);
        table.row(cells);
    }
    md.push_str(&table.render());
    Ok(())
}

/// The point of lowest error within each of three budgets.
fn budget_table(rows: &[(&Point, Row)], front: &[usize], md: &mut String) -> Result<()> {
    writeln!(md, "\n## Recommended settings by budget\n")?;
    writeln!(
        md,
        "The point of lowest mean error that costs at most the budget (the dearest point of \
         this grid costs {:.0} s; a larger budget needs larger lattices, `--n`):\n",
        rows.iter()
            .map(|(_, r)| r.cost())
            .filter(|c| c.is_finite())
            .fold(0.0, f64::max)
    )?;
    let mut table = Table::new(["budget", "point", "cost s", "error (mean)", "overrides"]);
    for (label, budget) in [
        ("seconds (≤ 5 s)", 5.0),
        ("a minute", 60.0),
        ("ten minutes", 600.0),
    ] {
        let best = front
            .iter()
            .filter(|&&i| rows[i].1.cost() <= budget)
            .min_by(|&&i, &&j| rows[i].1.error().total_cmp(&rows[j].1.error()));
        match best {
            Some(&i) => {
                let (p, r) = &rows[i];
                let sets: Vec<String> = p
                    .sets()
                    .into_iter()
                    .filter(|s| !s.starts_with("output."))
                    .collect();
                table.row([
                    label.to_string(),
                    format!("`{}`", p.name),
                    format!("{:.2}", r.cost()),
                    format!("{:.3}", r.error()),
                    format!("`{}`", sets.join("` `")),
                ]);
            }
            None => table.row([label, "none of the grid fits", "", "", ""]),
        }
    }
    md.push_str(&table.render());
    Ok(())
}

/// What storage and precision cost: each point against its blocks-f64 twin.
fn storage_table(rows: &[(&Point, Row)], md: &mut String) -> Result<()> {
    let twins: Vec<(&Point, &Row, &Row)> = rows
        .iter()
        .filter_map(|(p, r)| {
            let base = p.baseline_name()?;
            let (_, b) = rows.iter().find(|(q, _)| q.name == base)?;
            Some((*p, r, b))
        })
        .collect();
    if !twins.is_empty() {
        writeln!(md, "\n## Storage and precision of L\n")?;
        writeln!(
            md,
            "Each point against the same point with L as assembled (9 `f64` values per block): \
             the largest change of a receiver's error, the bytes per step and the stepping \
             time (one process each, so the times carry the machine's noise).\n"
        )?;
        let mut table = Table::new([
            "point",
            "storage",
            "precision",
            "max Δ error",
            "MB per step",
            "of blocks f64",
            "stepping s",
            "of blocks f64",
        ]);
        for (p, r, b) in twins {
            let d = r
                .errors
                .iter()
                .filter_map(|(k, e)| b.errors.get(k).map(|f| (e - f).abs()))
                .fold(0.0f64, f64::max);
            table.row([
                format!("`{}`", p.name),
                p.storage.to_string(),
                p.precision.to_string(),
                format!("{d:.1e}"),
                format!("{:.1}", r.bytes_per_step as f64 / 1e6),
                format!("{:.2}", r.bytes_per_step as f64 / b.bytes_per_step as f64),
                format!("{:.2}", r.stepping_s),
                format!("{:.2}", r.stepping_s / b.stepping_s),
            ]);
        }
        md.push_str(&table.render());
    }
    Ok(())
}
