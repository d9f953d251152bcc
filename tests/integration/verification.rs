//! Reference tests: each published benchmark of `wrinkle verify` must pass every row.
//!
//! | test | source | values | tolerance |
//! |---|---|---|---|
//! | roll_up | Sze, Liu & Lo (2004) FEAD 40:1551 §3.2, exact elastica | tip −u, w at M/Mmax = ¼…1 | 0.5 % of L |
//! | end_shear | Sze, Liu & Lo (2004) §3.1 | tip −u, w at P/Pmax = ¼…1 | 2 % |
//! | hemisphere_18deg_hole | Sze, Liu & Lo (2004) §3.4 | pulled / pushed point at P/Pmax = ¼…1 | 2 % |
//! | scordelis_lo | MacNeal & Harder (1985) FEAD 1:3 | 0.3024 | 2 % |
//! | pinched_hemisphere | MacNeal & Harder (1985); 0.0924 for the closed hemisphere | 0.0924 | 2 % |
//! | membrane_patch | exact homogeneous deformation | E = ½(FᵀF − I) | 1e-10 |
//! Values live in `tests/data/*.csv` (copies of the shared reference tables).

use wrinkle::element::ElementKind;
use wrinkle::verify::{cantilever, hemisphere, patch, scordelis_lo, Row, VerifyError};

fn check(rows: Result<Vec<Row>, VerifyError>, expected_rows: usize) {
    let rows = rows.expect("benchmark evaluates");
    assert_eq!(rows.len(), expected_rows, "every reference value is compared");
    for r in &rows {
        eprintln!(
            "{} | {} | ref {} | got {} | err {:.3e} | tol {}",
            r.benchmark, r.quantity, r.reference, r.computed, r.rel_error, r.tolerance
        );
    }
    let failed: Vec<&Row> = rows.iter().filter(|r| !r.pass()).collect();
    assert!(failed.is_empty(), "failed rows: {failed:#?}");
}

#[test]
fn roll_up() {
    for f in ElementKind::SHELLS {
        check(cantilever::roll_up(f), 8);
    }
}

#[test]
fn end_shear() {
    for f in ElementKind::SHELLS {
        check(cantilever::end_shear(f), 8);
    }
}

#[test]
fn hemisphere_18deg_hole() {
    for f in ElementKind::SHELLS {
        check(hemisphere::sze_hemisphere(f), 8);
    }
}

#[test]
fn scordelis_lo() {
    for f in ElementKind::SHELLS {
        check(scordelis_lo::scordelis_lo(f), 1);
    }
}

#[test]
fn pinched_hemisphere() {
    for f in ElementKind::SHELLS {
        check(hemisphere::pinched_hemisphere(f), 2);
    }
}

#[test]
fn membrane_patch() {
    for f in ElementKind::SHELLS {
        check(patch::membrane_patch(f), 2);
    }
}

#[test]
fn scordelis_lo_converges_from_below_with_refinement() {
    // MITC4 approaches the roof's value monotonically from below (MacNeal & Harder's tables).
    let w: Vec<f64> =
        [4, 8, 16].iter().map(|&n| scordelis_lo::midside_deflection(n, ElementKind::Mitc4).unwrap()).collect();
    eprintln!("Scordelis-Lo 4x4, 8x8, 16x16: {w:?}");
    assert!(w[0] < w[1] && w[1] < w[2] && w[2] < 0.3024 * 1.02, "{w:?}");
}

/// Convergence tier for the claim in `verify/cantilever.rs`: a degenerated shell stores the
/// bending energy 2EI sin²(θₑ/2)/Lₑ of an element turned by θₑ, so the rolled-up strip
/// over-rotates by θₑ²/6 and the closing error falls as 1/n², 4× per mesh doubling. The
/// observed order between 16 and 32 elements must be 2 (within 0.2), and the error at 16 must
/// be the README's 2.7 % of L (within 0.2 %).
#[test]
fn the_roll_up_error_falls_with_the_square_of_the_element_size() {
    let e16 = cantilever::roll_up_closing_error(16, ElementKind::Mitc4).unwrap();
    let e32 = cantilever::roll_up_closing_error(32, ElementKind::Mitc4).unwrap();
    let order = (e16 / e32).log2();
    eprintln!("closing error / L: 16 x 1 {e16:.4e}, 32 x 1 {e32:.4e}, order {order:.3}");
    assert!((order - 2.0).abs() < 0.2, "observed order {order}");
    assert!((e16 - 0.027).abs() < 0.002, "16 x 1: {e16}");
}

/// The corrugation table of issue 9 (both formulations, 0°, 30°, 45°, 3.5 / 7 / 14 elements
/// per wavelength). Paper-scale: run it with `cargo test --release -- --ignored corrugation`.
#[test]
#[ignore = "about a minute: the full table for the README"]
fn corrugation_table() {
    use wrinkle::verify::corrugation::evaluate;
    for f in ElementKind::SHELLS {
        for angle in [0.0, 30.0, 45.0] {
            for n in [14, 28, 56] {
                let c = evaluate(n, angle, f).unwrap();
                eprintln!(
                    "| {} | {angle} | {} | {:.4} | {:.4} | {:.4} | {:.4} |",
                    f.name(),
                    c.per_wavelength,
                    c.total,
                    c.parts[0],
                    c.parts[1],
                    c.parts[2]
                );
            }
        }
    }
}

/// CI's corrugation check, against the exact bending energy: along the mesh lines both
/// formulations are within 8 % at 7 elements per wavelength; across them MITC4 locks as first
/// measured (design.md §2.1a: W / W_b = 1.30 at 7, 10.3 at 3.5, membrane part 0.35), and
/// `mitc4_notwist` stores less spurious membrane energy than MITC4 at 45° on both meshes;
/// `mitc4_rm` meets every row, 45° included.
#[test]
fn corrugation_under_twist() {
    use wrinkle::verify::corrugation::evaluate;
    for f in ElementKind::SHELLS {
        let rows = wrinkle::verify::corrugation::rows(f).unwrap();
        assert_eq!(rows.len(), 4);
        let counted: Vec<_> = rows.into_iter().filter(|r| r.counts()).collect();
        let expected = if f == ElementKind::Mitc4Rm { 4 } else { 1 };
        check(Ok(counted), expected);
    }
    let m7 = evaluate(28, 45.0, ElementKind::Mitc4).unwrap();
    let m35 = evaluate(14, 45.0, ElementKind::Mitc4).unwrap();
    assert!(
        (m7.total - 1.30).abs() < 0.03 && (m35.total - 10.3).abs() < 0.5 && (m7.parts[0] - 0.35).abs() < 0.02,
        "{m7:?} {m35:?}"
    );
    let n7 = evaluate(28, 45.0, ElementKind::Mitc4NoTwist).unwrap();
    let n14 = evaluate(56, 45.0, ElementKind::Mitc4NoTwist).unwrap();
    let m14 = evaluate(56, 45.0, ElementKind::Mitc4).unwrap();
    assert!(n7.parts[0] < 0.6 * m7.parts[0] && n14.parts[0] < 0.3 * m14.parts[0], "{n7:?} {n14:?}");
}
