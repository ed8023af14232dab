//! Stability at the extremes: every case of `spm stability` (docs/stability/README.md) does
//! what it expects — runs bounded, or stops with an error naming the cause.

use spm::studies::stability::{case, cases, run_case, Outcome};

/// The groups below, by case name: each case of the report is tested exactly once.
const GROUPS: [&[&str]; 8] = [
    &[
        "dt_0.99",
        "dt_1.01",
        "dt_0.99_alpha",
        "dt_1.01_alpha",
        "dt_1.01_refused",
    ],
    &[
        "lambda_mu_1",
        "lambda_mu_100",
        "lambda_mu_1000",
        "lambda_mu_100_paper",
    ],
    &[
        "h_0.8_paper",
        "h_0.8_galerkin",
        "h_3.0_paper",
        "h_3.0_galerkin",
    ],
    &[
        "jitter_0.1_paper",
        "jitter_0.3_paper",
        "jitter_0.1_galerkin",
        "jitter_0.3_galerkin",
        "jitter_0.3_galerkin_default_h",
    ],
    &["long_galerkin", "long_paper"],
    &["scale_1e-3", "scale_1e3", "scale_1e3_paper"],
    &[
        "n_3",
        "n_3_paper",
        "thin_plate",
        "all_transmitting_no_load",
        "zero_amplitude",
    ],
    &[
        "layer_dt_0.99",
        "layer_dt_0.99_alpha",
        "layer_dt_0.99_paper",
    ],
];

fn group(names: &[&str]) -> Vec<Outcome> {
    names
        .iter()
        .map(|&n| {
            let c = case(n).unwrap_or_else(|| panic!("no stability case {n}"));
            let dir = super::common::scratch(&format!("stability_{n}"));
            let o = run_case(&c, &dir);
            eprintln!(
                "{n}: {} — {} (steps {}, dt/dt_c {:.3}, dt_c c_p/dx {:.4}, energy drift {:?}, \
                 centre error {:?}){}",
                o.status,
                o.verdict,
                o.steps,
                o.dt_over_critical,
                o.dt_c_cp_over_dx,
                o.energy_drift,
                o.centre_error,
                if o.message.is_empty() {
                    String::new()
                } else {
                    format!("\n  {}", o.message)
                }
            );
            assert!(o.as_expected, "{n}: {}\n{o:#?}", o.verdict);
            o
        })
        .collect()
}

/// 10⁵ steps at 0.99 Δt_c with absorbing layers, both integrators and formulations: bounded,
/// the energy never above its value when the load stops.
#[test]
fn absorbing_layers_keep_10_to_the_5_steps_bounded_for_both_integrators_and_formulations() {
    let o = group(GROUPS[7]);
    assert!(o.iter().all(|o| o.steps == 100_000));
}

#[test]
fn every_stability_case_is_tested_once() {
    let mut tested: Vec<&str> = GROUPS.iter().flat_map(|g| g.iter().copied()).collect();
    let mut all: Vec<&str> = cases().iter().map(|c| c.name).collect();
    tested.sort();
    all.sort();
    assert_eq!(tested, all);
}

#[test]
fn the_time_step_bounds_the_run_at_0_99_and_stops_it_at_1_01_of_the_critical_step() {
    let o = group(GROUPS[0]);
    assert_eq!(o[0].steps, 100_000);
    assert!((o[0].dt_over_critical - 0.99).abs() < 1e-12);
}

#[test]
fn nearly_incompressible_material_runs_bounded_with_the_step_following_c_p() {
    let o = group(GROUPS[1]);
    // Δt_c c_p/dx stays within 25 % of λ = μ's while c_p grows by 5.8 and 18.3 (the
    // largest eigenvalue follows λ + 2μ).
    for x in &o[1..3] {
        let r = x.dt_c_cp_over_dx / o[0].dt_c_cp_over_dx;
        assert!((0.8..1.25).contains(&r), "{}: {r}", x.name);
    }
}

#[test]
fn smoothing_lengths_of_0_8_and_3_dx_run_bounded() {
    let o = group(GROUPS[2]);
    // The paper's operator at h/dx < 1 warns that the support holds the nearest neighbours only.
    assert!(
        o[0].warnings.iter().any(|w| w.contains("h_over_dx")),
        "{:?}",
        o[0].warnings
    );
    // At h/dx = 3 eq. (38) divides by the particle's own small weight: the run says so, and
    // the smoothed series stays within the signal's size while the de-convolved one does not.
    assert!(
        o[2].warnings.iter().any(|w| w.contains("eq38")),
        "{:?}",
        o[2].warnings
    );
    let (e, sm) = (
        o[2].centre_error.unwrap(),
        o[2].centre_error_smoothed.unwrap(),
    );
    assert!(sm < 1.0 && e > 10.0 * sm, "{e} {sm}");
}

#[test]
fn jittered_lattices_run_bounded_or_are_refused_with_the_key() {
    group(GROUPS[3]);
}

#[test]
fn ten_to_the_five_steps_keep_galerkin_s_energy_and_stop_the_unfiltered_paper() {
    group(GROUPS[4]);
}

#[test]
fn scaled_units_give_the_same_dimensionless_receivers() {
    group(GROUPS[5]);
}

#[test]
fn degenerate_but_legal_scenes_run_and_silent_scenes_stay_exactly_zero() {
    group(GROUPS[6]);
}
