//! `spm bench`: the bandwidth bench (`spm bench`) and the store bench (`spm bench store`).

use crate::args::BandwidthArgs;
use anyhow::Result;
use spm_studies::bench::bandwidth::BandwidthPlan;

pub(crate) fn bandwidth(a: &BandwidthArgs) -> Result<()> {
    let plan = BandwidthPlan {
        sizes: a.sizes.clone(),
        h_over_dx: a.h_over_dx.clone(),
        galerkin_sizes: a.galerkin_sizes.clone(),
        threads: a.bench_threads.clone(),
        cases: a.cases.clone(),
        repeats: a.repeats,
        steps: a.steps,
        triad_len: a.triad_len,
        ..BandwidthPlan::default()
    };
    let command: Vec<String> = std::env::args().skip(1).collect();
    spm_studies::bench::bandwidth_page(&plan, &a.out, &command.join(" "))
}
