//! Symmetry and antisymmetry faces: a part of a symmetric scene reproduces the whole, for
//! the paper's mirror particles and for galerkin's folded shape functions.

use super::common::relative_difference;
use spm::run::{run, RunOptions};
use spm::scene::spec::SceneSpec;

fn scene(overrides: &[String]) -> SceneSpec {
    super::common::parse_paper(overrides).unwrap()
}

fn run_rows(name: &str, spec: &SceneSpec) -> Vec<Vec<Vec<f64>>> {
    let out = std::env::temp_dir().join(format!("spm-sym-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut opts = RunOptions::new(&out);
    opts.quiet = true;
    run(spec, &opts).unwrap();
    let mut all = vec![];
    for r in &spec.receivers {
        for suffix in [".csv", ".smoothed.csv"] {
            let text =
                std::fs::read_to_string(out.join("receivers").join(format!("{}{suffix}", r.name)))
                    .unwrap();
            all.push(
                text.lines()
                    .skip(1)
                    .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
                    .collect(),
            );
        }
    }
    all
}

fn common(h: f64) -> Vec<String> {
    vec![
        format!("kernel.h_over_dx={h}"),
        "formulation.variant=paper".into(),
        "time.dt=0.05".into(),
        "time.duration=3".into(),
        "reference.kind=\"none\"".into(),
        "output.plots=false".into(),
    ]
}

const RECEIVERS: &str = "receivers=[{name=\"c\",position=[2,2,0]},{name=\"a\",position=[3,2,0]},{name=\"b\",position=[3.5,3,0]},{name=\"d\",position=[2.5,3.5,1.5]}]";

/// The overrides of a formulation at h/dx.
type Overrides = fn(f64) -> Vec<String>;

/// `common` with variant = galerkin (its defaults: generalized-α, reciprocal mass 0.13).
fn galerkin(h: f64) -> Vec<String> {
    let mut o = common(h);
    o.push("formulation.variant=galerkin".into());
    o
}

#[test]
fn quarter_model_reproduces_the_full_model() {
    // Full: [0,4]^3, 9^3 points, load on [1.5,2.5]^2 of x3 = 0.
    // Quarter: x1, x2 >= 2 with symmetry faces there, the quarter of the load.
    let cases: [(Overrides, f64); 4] = [
        (common, 1.0),
        (common, 1.5),
        (galerkin, 0.65),
        (galerkin, 1.0),
    ];
    for (base, h) in cases {
        let mut full = base(h);
        full.extend([
            "lattice.n=9".to_string(),
            "domain.max=[4,4,4]".into(),
            "loads=[{type=\"traction\",face=\"z_min\",min=[1.5,1.5,0],max=[2.5,2.5,0],traction=[0,0,1]}]".into(),
            RECEIVERS.into(),
        ]);
        let mut quarter = base(h);
        quarter.extend([
            "lattice.n=[5,5,9]".to_string(),
            "domain.min=[2,2,0]".into(),
            "domain.max=[4,4,4]".into(),
            "boundary.x_min=\"symmetry\"".into(),
            "boundary.y_min=\"symmetry\"".into(),
            "loads=[{type=\"traction\",face=\"z_min\",min=[2,2,0],max=[2.5,2.5,0],traction=[0,0,1]}]".into(),
            RECEIVERS.into(),
        ]);
        let (q, f) = (scene(&quarter), scene(&full));
        let name = f.formulation.variant.name();
        let a = run_rows(&format!("quarter-{name}-{h}"), &q);
        let b = run_rows(&format!("full-{name}-{h}"), &f);
        let d = relative_difference(&a, &b);
        // Only the order of summation differs (folded columns): rounding, amplified by the
        // run's 60 steps, far below 1e-11 (measured 1e-14).
        assert!(d < 1e-11, "{name}, h/dx {h}: relative difference {d:e}");
    }
}

#[test]
fn antisymmetry_face_reproduces_a_tangential_load() {
    // A load T = (1, 0, 0) on a patch symmetric about x1 = 2 makes u1 even and u2, u3 odd
    // across that plane: an antisymmetry face.
    for base in [common, galerkin] {
        antisymmetry_case(base);
    }
}

fn antisymmetry_case(base: Overrides) {
    let mut full = base(1.0);
    full.extend([
        "lattice.n=9".to_string(),
        "domain.max=[4,4,4]".into(),
        "loads=[{type=\"traction\",face=\"z_min\",min=[1.5,1.0,0],max=[2.5,2.5,0],traction=[1,0,0]}]".into(),
        RECEIVERS.into(),
    ]);
    let mut half = base(1.0);
    half.extend([
        "lattice.n=[5,9,9]".to_string(),
        "domain.min=[2,0,0]".into(),
        "domain.max=[4,4,4]".into(),
        "boundary.x_min=\"antisymmetry\"".into(),
        "loads=[{type=\"traction\",face=\"z_min\",min=[2,1.0,0],max=[2.5,2.5,0],traction=[1,0,0]}]"
            .into(),
        RECEIVERS.into(),
    ]);
    let (h, f) = (scene(&half), scene(&full));
    let name = f.formulation.variant.name();
    let a = run_rows(&format!("anti-half-{name}"), &h);
    let b = run_rows(&format!("anti-full-{name}"), &f);
    let d = relative_difference(&a, &b);
    assert!(d < 1e-11, "{name}: relative difference {d:e}");
}

#[test]
fn a_quarter_model_with_antisymmetry_planes_reproduces_a_double_couple() {
    // M_xy at the box's centre: u_x even and u_y, u_z odd across x = 2 (and the same with x,
    // y swapped across y = 2), so both planes are antisymmetry faces; the quarter takes a
    // quarter of the source. Receivers in the quarter, on and off the planes.
    let source = "sources=[{type=\"moment_tensor\",position=[2,2,2],moment={xx=0,yy=0,zz=0,xy=1,xz=0,yz=0},time={type=\"gaussian\",frequency=1.0}}]";
    let receivers = "receivers=[{name=\"a\",position=[3,2.5,2]},{name=\"b\",position=[2,3,1.5]},{name=\"c\",position=[3.5,3,0]},{name=\"d\",position=[2.25,2.75,2.75]}]";
    let mut full = galerkin(0.65);
    full.extend([
        "lattice.n=9".to_string(),
        "domain.max=[4,4,4]".into(),
        "loads=[]".into(),
        source.into(),
        receivers.into(),
    ]);
    let mut quarter = galerkin(0.65);
    quarter.extend([
        "lattice.n=[5,5,9]".to_string(),
        "domain.min=[2,2,0]".into(),
        "domain.max=[4,4,4]".into(),
        "boundary.x_min=\"antisymmetry\"".into(),
        "boundary.y_min=\"antisymmetry\"".into(),
        "loads=[]".into(),
        source.into(),
        receivers.into(),
    ]);
    let a = run_rows("dc-quarter", &scene(&quarter));
    let b = run_rows("dc-full", &scene(&full));
    let d = relative_difference(&a, &b);
    assert!(d < 1e-11, "relative difference {d:e}");
}

#[test]
fn a_source_that_is_not_its_own_mirror_image_is_refused() {
    let base = |extra: &str| {
        let mut o = galerkin(0.65);
        o.extend([
            "domain.min=[2,0,0]".to_string(),
            "domain.max=[4,4,4]".into(),
            "lattice.n=[5,9,9]".into(),
            "loads=[]".into(),
            "receivers=[]".into(),
            extra.into(),
        ]);
        o
    };
    for (face, source, key) in [
        (
            "antisymmetry",
            "sources=[{type=\"moment_tensor\",position=[2,2,2],moment={xx=1,yy=0,zz=0,xy=1,xz=0,yz=0},time={type=\"gaussian\",frequency=1.0}}]",
            "sources[0].moment.xx",
        ),
        (
            "symmetry",
            "sources=[{type=\"moment_tensor\",position=[2,2,2],moment={xx=1,yy=0,zz=0,xy=1,xz=0,yz=0},time={type=\"gaussian\",frequency=1.0}}]",
            "sources[0].moment.xy",
        ),
        (
            "symmetry",
            "sources=[{type=\"force\",position=[2,2,2],force=[1,0,0],time={type=\"gaussian\",frequency=1.0}}]",
            "sources[0].force[0]",
        ),
        (
            "antisymmetry",
            "sources=[{type=\"moment_tensor\",position=[2,2,2],double_couple={strike=45,dip=90,rake=0,m0=1},time={type=\"gaussian\",frequency=1.0}}]",
            "sources[0].double_couple",
        ),
    ] {
        let mut o = base(source);
        o.push(format!("boundary.x_min=\"{face}\""));
        let e = super::common::parse_paper(&o).unwrap_err().to_string();
        assert!(e.contains(key) && e.contains("mirror image"), "{face}: {e}");
    }
    // Off the plane the source stands for itself and its image: accepted.
    let mut o = base("sources=[{type=\"force\",position=[2.5,2,2],force=[1,0,0],time={type=\"gaussian\",frequency=1.0}}]");
    o.push("boundary.x_min=\"symmetry\"".into());
    super::common::parse_paper(&o).unwrap();
}

#[test]
fn galerkin_mirror_faces_refuse_an_odd_sub_cell_split_and_the_filter() {
    for (extra, key) in [
        ("formulation.subcells=3", "formulation.subcells"),
        ("filter.alpha=0.1", "filter.alpha"),
    ] {
        let mut o = galerkin(0.65);
        o.extend(["boundary.x_min=\"symmetry\"".to_string(), extra.into()]);
        let e = super::common::parse_paper(&o).unwrap_err().to_string();
        assert!(e.contains(key) && e.contains("symmetry"), "{extra}: {e}");
    }
}

#[test]
fn a_mirror_plane_closer_than_the_support_is_refused() {
    let e = super::common::parse_paper::<String>(&[
        "lattice.n=[3,15,15]".into(),
        "domain.min=[6,0,0]".into(),
        "boundary.x_min=\"symmetry\"".into(),
        "kernel.h_over_dx=1.5".into(),
        "loads=[]".into(),
        "receivers=[]".into(),
        "reference.kind=\"none\"".into(),
    ])
    .map(|s| spm::assembly::assemble_scene(&s, Default::default()).map(|_| ()));
    let msg = match e {
        Err(e) => e.to_string(),
        Ok(Err(e)) => e.to_string(),
        Ok(Ok(())) => panic!("accepted"),
    };
    assert!(
        msg.contains("boundary.x_min") && msg.contains("kernel support"),
        "{msg}"
    );
}

/// galerkin's folded L on a free cube with one mirror face: real, non-positive, with as many
/// zero eigenvalues as the rigid motions the mirror allows (3 of 6) plus the components the
/// particles on the plane do not have (1 each on a symmetry plane, 2 on an antisymmetry
/// plane), for the lumped and the reciprocal mass.
#[test]
fn a_folded_spectrum_is_real_non_positive_with_the_symmetric_rigid_modes() {
    use spm::spectra::spectrum::{dense_eigenvalues, stats, Tolerances};
    let n = 7;
    for (face, per_point) in [("symmetry", 1), ("antisymmetry", 2)] {
        for gamma in [0.0, 0.13] {
            let o = [
                "formulation.variant=galerkin".to_string(),
                format!("lattice.n={n}"),
                "boundary={}".into(),
                format!("boundary.x_min=\"{face}\""),
                format!("formulation.reciprocal_mass={gamma}"),
                "loads=[]".into(),
                "receivers=[]".into(),
                "reference.kind=\"none\"".into(),
            ];
            let spec = super::common::parse_paper(&o).unwrap();
            let (_, ops) = spm::assembly::assemble_run(&spec, Default::default()).unwrap();
            let v = dense_eigenvalues(&ops.system, 1.0);
            let s = stats(
                &v,
                Tolerances::default(),
                spm::run::Scheme::CentralDifference,
            );
            let case = format!("{face}, γ = {gamma}");
            assert_eq!(s.n_complex, 0, "{case}: complex eigenvalues");
            assert_eq!(s.n_positive_real, 0, "{case}: positive eigenvalues");
            assert_eq!(s.n_near_zero, 3 + per_point * n * n, "{case}: zero modes");
        }
    }
}

/// A body force given per particle with a component a particle on a mirror plane does not
/// have (here f_x on a symmetry plane x = 0): galerkin drops it there for both masses, so
/// that component's coefficient stays exactly 0 (its row of L is zero: it would otherwise
/// drift without bound).
#[test]
fn galerkin_drops_the_forcing_of_the_components_a_mirror_plane_removes() {
    for gamma in [0.0, 0.13] {
        let mut o = galerkin(0.65);
        o.extend([
            "lattice.n=9".to_string(),
            "domain.max=[4,4,4]".into(),
            "boundary.x_min=\"symmetry\"".into(),
            format!("formulation.reciprocal_mass={gamma}"),
            "loads=[]".into(),
            "body_forces=[{force=[1,0,0.5],max=[1,4,4]}]".into(),
            "receivers=[{name=\"on\",position=[0,2,2]},{name=\"off\",position=[0.5,2,2]}]".into(),
        ]);
        let spec = scene(&o);
        let (_, dir) = super::common::run_quiet(&spec, &format!("sym-body-{gamma}"));
        let column = |name: &str, c: usize| -> Vec<f64> {
            std::fs::read_to_string(dir.join("receivers").join(format!("{name}.smoothed.csv")))
                .unwrap()
                .lines()
                .skip(1)
                .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
                .collect()
        };
        assert!(
            column("on", 1).iter().all(|&u| u == 0.0),
            "γ = {gamma}: u_x on the plane"
        );
        // The force does move the particles: u_z on the plane, u_x beside it.
        assert!(
            column("on", 3).iter().any(|&u| u.abs() > 1e-3),
            "γ = {gamma}"
        );
        assert!(
            column("off", 1).iter().any(|&u| u.abs() > 1e-3),
            "γ = {gamma}"
        );
    }
}
