//! CI-sized wrinkling checks on the paper's membranes (Kashiwa & Onoda 2009 §V.B–C), coarse
//! meshes. Wrinkles come from pseudo-bifurcation: the seeded imperfection is 10 % of the
//! thickness (0.0025 mm), so wrinkles must grow at least 20× beyond it. If the hybrid and kinetic
//! DR land on different equilibria from the same seed, the test prints both strain energies and
//! negative-pivot counts (a finding), and asserts agreement only for the same equilibrium.

use wrinkle::post::wrinkles::{count_and_wavelength, section_profile, SectionLine};
use wrinkle::scene::membrane::Membrane;
use wrinkle::solver::{solve, Method, SolverSettings, SolveReport};

struct Run {
    report: SolveReport,
    profile: Vec<(f64, f64)>,
    max_w: f64,
}

fn run(m: &Membrane, method: Method, line: SectionLine) -> Run {
    let (model, mut state) = m.build().unwrap();
    let st = SolverSettings { method, history_stride: 1000, ..SolverSettings::default() };
    let report = solve(&model, &st, &mut state, 1.0).unwrap();
    let z: Vec<f64> = (0..model.mesh.n_nodes()).map(|n| state.position(&model, n)[2]).collect();
    let max_w = z.iter().fold(0.0f64, |a, w| a.max(w.abs()));
    let profile = section_profile(&z, m.nx, m.ny, m.lx, m.ly, line);
    Run { report, profile, max_w }
}

/// What the hybrid and kinetic final states must share when they reach the same equilibrium.
#[derive(PartialEq)]
enum Agreement {
    /// Sections within 1 % of max |w|.
    Sections,
    /// Finding (tension): the wrinkled sheet has a soft mode (smallest pivot ~1e-8 of the
    /// diagonal) that R ≤ 1e-10 does not pin down, and Newton cannot polish past R ~ 1e-13, so
    /// the two states differ along it (sections by ~25 % of max |w| at 76 × 40) at the same
    /// energy (to 5e-9) and inertia. Asserted instead: the wrinkle metrics the study reports
    /// (crest count equal, wavelength and max |w| within 5 %); the section difference is printed.
    WrinkleMetrics,
}

fn check(name: &str, m: Membrane, line: SectionLine, agreement: Agreement) {
    let amplitude = m.imperfection.amplitude * m.thickness;
    let h = run(&m, Method::Hybrid, line);
    let k = run(&m, Method::Kinetic, line);
    for (label, r) in [("hybrid", &h), ("kinetic", &k)] {
        let (count, wl) = count_and_wavelength(&r.profile);
        eprintln!(
            "{name} {label}: {} | max|w| {:.4} mm ({:.0}x imperfection) | {count} crests, wavelength {wl:?} mm | {} residual evals | energy {:.6} mJ | negative pivots {:?}",
            r.report.outcome,
            r.max_w,
            r.max_w / amplitude,
            r.report.residual_evals,
            r.report.strain_energy,
            r.report.final_inertia.map(|i| i.negative)
        );
        assert!(r.report.converged(), "{name} {label}: {}", r.report.outcome);
        assert!(r.max_w >= 20.0 * amplitude, "{name} {label}: wrinkles must grow from the imperfection");
    }
    let same_equilibrium = ((h.report.strain_energy - k.report.strain_energy) / k.report.strain_energy).abs() < 1e-6
        && h.report.final_inertia.map(|i| i.negative) == k.report.final_inertia.map(|i| i.negative);
    // Both methods start from the same imperfect state; on these coarse sheets they reach the
    // same equilibrium (measured: energies within 5e-9, same inertia). A different one would
    // be a finding about the methods, and it fails here so that it is looked at.
    assert!(
        same_equilibrium,
        "{name}: hybrid and kinetic reached different equilibria from the same seed: {} vs {} mJ, negative pivots {:?} vs {:?}",
        h.report.strain_energy,
        k.report.strain_energy,
        h.report.final_inertia.map(|i| i.negative),
        k.report.final_inertia.map(|i| i.negative)
    );
    {
        let dev = h.profile.iter().zip(&k.profile).map(|(a, b)| (a.1 - b.1).abs()).fold(0.0, f64::max);
        eprintln!("{name}: sections differ by {:.3} % of max|w|", 100.0 * dev / k.max_w);
        if agreement == Agreement::Sections {
            assert!(dev <= 0.01 * k.max_w, "{name}: sections must agree within 1 % of max|w|");
        } else {
            let ((ch, wh), (ck, wk)) = (count_and_wavelength(&h.profile), count_and_wavelength(&k.profile));
            assert_eq!(ch, ck, "{name}: crest counts");
            let (wh, wk) = (wh.expect("hybrid wavelength"), wk.expect("kinetic wavelength"));
            assert!((wh - wk).abs() <= 0.05 * wk, "{name}: wavelengths {wh} vs {wk} mm");
            assert!((h.max_w - k.max_w).abs() <= 0.05 * k.max_w, "{name}: max|w| {} vs {} mm", h.max_w, k.max_w);
        }
    }
    eprintln!("{name}: residual evaluations hybrid {} vs kinetic {}; hybrid switches {:?}", h.report.residual_evals, k.report.residual_evals, h.report.switches.iter().map(|s| s.reason.name()).collect::<Vec<_>>());
    assert!(h.report.residual_evals < k.report.residual_evals, "{name}: hybrid {} vs kinetic {} residual evaluations", h.report.residual_evals, k.report.residual_evals);
    // Either way the hybrid must not stop on an unstable equilibrium.
    assert_eq!(h.report.final_inertia.map(|i| i.negative), Some(0), "{name}: hybrid final state is stable");
}

#[test]
fn a_coarse_sheared_sheet_wrinkles_and_the_methods_agree() {
    check("shear 10 mm", Membrane { nx: 38, ny: 13, ..Membrane::shear() }, SectionLine::AtY(64.0), Agreement::Sections);
}

/// In tension DR first creeps to the flat, unstable equilibrium, where the loose tolerances
/// hold; the hybrid's stability gate (`SolverSettings::stability_gate`) keeps Newton from
/// starting there again, which is what makes it cheaper than kinetic DR here (measured 1485
/// against 2137 residual evaluations; 2146 without the gate).
#[test]
fn a_coarse_stretched_sheet_wrinkles_and_the_methods_agree() {
    check("tension 5 mm", Membrane { nx: 76, ny: 40, ..Membrane::tension() }, SectionLine::AtX(190.0), Agreement::WrinkleMetrics);
}

/// `[imperfection] mode`: the same seed gives the same offsets either way; as geometry they
/// make a stress-free reference (W = 0 with no load), as an initial displacement of the flat
/// sheet they strain it (W > 0). Invariants of the two definitions (design.md §2.2).
#[test]
fn the_imperfection_modes_put_the_same_offsets_into_the_reference_or_the_start() {
    use wrinkle::scene::imperfection::{Imperfection, ImperfectionMode};
    use wrinkle::solver::{Counted, Shell};
    let base = Membrane { nx: 19, ny: 7, delta: 0.0, ..Membrane::shear() };
    let geometry = Membrane { imperfection: Imperfection { mode: ImperfectionMode::Geometry, ..base.imperfection }, ..base };
    let displacement = Membrane { imperfection: Imperfection { mode: ImperfectionMode::Displacement, ..base.imperfection }, ..base };
    let (mg, sg) = geometry.build().unwrap();
    let (md, sd) = displacement.build().unwrap();
    let mut moved = 0;
    for n in 0..mg.mesh.n_nodes() {
        assert_eq!(md.mesh.nodes[n][2], 0.0, "displacement mode: flat reference");
        assert_eq!(sg.displacement[n][2], 0.0, "geometry mode: no initial w");
        assert_eq!(mg.mesh.nodes[n][2], sd.displacement[n][2], "node {n}: the same offset");
        moved += usize::from(sd.displacement[n][2] != 0.0);
    }
    assert!(moved > 100, "the free nodes carry offsets");
    let energy = |model, state| Counted::new(Shell::new(model, 1).unwrap(), 1.0).unwrap().residual(state).energy;
    let (wg, wd) = (energy(&mg, &sg), energy(&md, &sd));
    eprintln!("W at delta = 0: geometry {wg:e}, displacement {wd:e} mJ");
    assert!(wg.abs() < 1e-20, "a stress-free reference stores nothing: {wg}");
    assert!(wd > 1e-9, "a displaced flat sheet is strained: {wd}");
}

#[test]
fn the_central_metrics_of_the_sheared_sheet_agree_with_each_other_and_with_the_tension_field() {
    // 8 mm shell, hybrid. Tension-field theory puts the crests along the tension lines at 45°
    // in the centre; the spectrum's dominant wavelength and the central crest spacing measure
    // one wavelength two ways; the energy parts add up to the strain energy.
    use wrinkle::post::wrinkles::{central_crests, crest_angle, dominant_wavelength, energy_parts, prominent_crests};
    let m = Membrane { nx: 48, ny: 16, ..Membrane::shear() };
    let (model, mut state) = m.build().unwrap();
    let report = solve(&model, &SolverSettings::default(), &mut state, 1.0).unwrap();
    assert!(report.converged());
    let z: Vec<f64> = (0..model.mesh.n_nodes()).map(|n| state.position(&model, n)[2]).collect();
    let profile = section_profile(&z, m.nx, m.ny, m.lx, m.ly, SectionLine::AtY(64.0));
    let central = central_crests(&profile);
    let dominant = dominant_wavelength(&profile).unwrap();
    let angle = crest_angle(&model, &state, |c| (c[0] - 190.0).abs() <= 95.0 && (c[1] - 64.0).abs() <= 32.0).unwrap();
    let parts = energy_parts(&model, &state);
    eprintln!("crests {} (central {}), spacing {:?} mm, dominant {dominant:.2} mm, amplitude {:?} mm, angle {angle:.2} deg, parts {parts:?} mJ", prominent_crests(&profile, 0.05).len(), central.count, central.spacing, central.amplitude);
    assert!((angle - 45.0).abs() < 5.0, "crests along the tension lines: {angle}");
    assert!((dominant / central.spacing.unwrap() - 1.0).abs() < 0.1, "{dominant} against {:?}", central.spacing);
    assert!(((parts.iter().sum::<f64>()) / report.strain_energy - 1.0).abs() < 1e-9);
    assert!(parts[1] > 0.0 && parts[1] < 0.01 * parts[0], "a wrinkled membrane stores little bending energy: {parts:?}");
}
