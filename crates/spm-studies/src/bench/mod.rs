//! `spm bench`: what a step, a mat-vec, an assembly and the store cost on this machine,
//! against its limits (STREAM triad bandwidth, FMA throughput) measured in the same run.

pub mod bandwidth;
pub mod peak;
pub mod report;
pub mod timing;

use crate::table::Table;
use anyhow::{Context, Result};
use bandwidth::{bandwidth, BandwidthPlan};
use report::{csv, machine, markdown};
use spm_core::Par;
use std::path::Path;
use timing::{case_timings, store_timing};

/// `spm bench`: the bandwidth bench's CSV files and its page `bench.md` in `out` (the page
/// also on stdout); `command` is the command line the page quotes.
pub fn bandwidth_page(plan: &BandwidthPlan, out: &Path, command: &str) -> Result<()> {
    if plan.threads.contains(&0) {
        anyhow::bail!("--bench-threads: thread counts must be >= 1");
    }
    if plan
        .sizes
        .iter()
        .chain(&plan.galerkin_sizes)
        .any(|&n| n < 3)
    {
        anyhow::bail!("--sizes: lattices need at least 3 points per side");
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let r = bandwidth(plan, |line| eprintln!("{line}"))?;
    let write = |name: &str, text: String| -> Result<()> {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
        Ok(())
    };
    write("triad.csv", csv(&r.triad))?;
    write("fma.csv", csv(&r.fma_peak))?;
    write("kernels.csv", csv(&r.kernels))?;
    write("cases.csv", csv(&r.cases))?;
    write("assembly.csv", csv(&r.assembly))?;
    let md = format!(
        "# spm bench\n\nMachine: {}. Command: `spm {}`. Bench scenes: the embedded Lamb scene \
         at n³, filter off, with the paper's formulation at each h/dx and with galerkin at its \
         default h/dx. Limits, measured in this run: the STREAM triad (bandwidth) and \
         fused multiply-adds on independent accumulators (FMA). Bytes moved by a mat-vec: \
         the stored arrays of L, x once and y once; GB/s = those bytes over the best of the \
         repeats; \"of triad\": over the triad at the same threads; GFMA/s: 9 FMA a block \
         over the same time, \"of FMA limit\" over the FMA limit at the same threads; \
         \"of the binding limit\": the larger of the two, and which limit it is (the kernel \
         can be no faster than either); `stencil` at one case is the lattice kernel (the rows \
         of each class of repeated rows, 8 at a time, with no column indices); \"× sprs\": \
         sprs's serial CSR mat-vec time over this one (— where its copy would not fit); \
         step: one central-difference step (mat-vec, 1/ρ, load, dashpots, update, blow-up \
         check), the fastest of the steps timed (as the mat-vec is the fastest of its \
         repeats); max rel. diff: against the blocks-f64 product. CSV: triad.csv, fma.csv, \
         kernels.csv, cases.csv, assembly.csv.\n\n{}",
        machine(),
        command,
        markdown(&r)
    );
    write("bench.md", md.clone())?;
    println!("{md}");
    Ok(())
}

/// `spm bench store`: load against assembly (`store.csv`) and k load cases stepped together
/// (`cases.csv`) in `out`, the tables on stdout.
pub fn store_page(
    sizes: &[usize],
    h_over_dx: &[f64],
    cases: &[usize],
    steps: usize,
    store: &Path,
    out: &Path,
) -> Result<()> {
    std::fs::create_dir_all(out)?;
    let mut csv =
        String::from("n,h_over_dx,particles,blocks,file_bytes,assemble_s,save_s,load_s,speedup\n");
    let mut table = Table::new([
        "n",
        "h/dx",
        "particles",
        "L blocks",
        "file MB",
        "assemble s",
        "save s",
        "load s",
        "assemble / load",
    ]);
    for &n in sizes {
        for &h in h_over_dx {
            let dir = store.join(format!("n{n}_h{h}"));
            let t = store_timing(n, h, &dir, 3)?;
            let _ = std::fs::remove_dir_all(&dir);
            csv += &format!(
                "{},{},{},{},{},{},{},{},{}\n",
                t.n,
                t.h_over_dx,
                t.particles,
                t.blocks,
                t.file_bytes,
                t.assemble_s,
                t.save_s,
                t.load_s,
                t.speedup
            );
            table.row([
                t.n.to_string(),
                t.h_over_dx.to_string(),
                t.particles.to_string(),
                t.blocks.to_string(),
                format!("{:.1}", t.file_bytes as f64 / 1e6),
                format!("{:.3}", t.assemble_s),
                format!("{:.3}", t.save_s),
                format!("{:.3}", t.load_s),
                format!("{:.1}", t.speedup),
            ]);
            eprint!("{}", table.last_row());
        }
    }
    std::fs::write(out.join("store.csv"), &csv)?;
    let mut csv2 = String::from("n,h_over_dx,k,step_s,per_case_s,relative\n");
    let mut cases_table = Table::new([
        "n",
        "h/dx",
        "k",
        "s per step (all k)",
        "s per step per case",
        "relative to k = 1",
    ]);
    for &n in sizes {
        for &h in h_over_dx {
            for t in case_timings(n, h, cases, steps, Par::Rayon)? {
                csv2 += &format!(
                    "{},{},{},{},{},{}\n",
                    t.n, t.h_over_dx, t.k, t.step_s, t.per_case_s, t.relative
                );
                cases_table.row([
                    t.n.to_string(),
                    t.h_over_dx.to_string(),
                    t.k.to_string(),
                    format!("{:.4e}", t.step_s),
                    format!("{:.4e}", t.per_case_s),
                    format!("{:.3}", t.relative),
                ]);
                eprint!("{}", cases_table.last_row());
            }
        }
    }
    std::fs::write(out.join("cases.csv"), &csv2)?;
    println!("{table}\n{cases_table}");
    Ok(())
}
