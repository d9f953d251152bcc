//! What one `lbfgs` iteration costs against one factorization: the LDLᵀ of the sheared sheet's
//! shifted tangent (`mitc4_rm`, seed 1, δ = 3 mm, at the seeded start, K + σ diag K with the
//! smallest σ = 4ᵏ·1e-3 that is positive definite, as PTC's M/Δτ makes it), its
//! factorization and one solve with it. Run with `cargo bench --bench factor`;
//! `WRINKLE_NX`/`WRINKLE_NY` (default 190 × 64, 2 mm) and `WRINKLE_REPEATS` (default 5) set
//! the mesh and the runs; prints medians and the bandwidth a solve reaches (it reads L twice).

use std::time::Instant;
use wrinkle::assembly::Assembler;
use wrinkle::element::mitc4::Stiffness;
use wrinkle::element::Formulation;
use wrinkle::model::dofs::DOFS_PER_NODE;
use wrinkle::post::statistics::median;
use wrinkle::scene::membrane::Membrane;
use wrinkle::solver::linear::SparseLdlt;

fn main() {
    let env = |k: &str, d: usize| std::env::var(k).ok().and_then(|s| s.parse().ok()).unwrap_or(d);
    let (nx, ny, repeats) = (env("WRINKLE_NX", 190), env("WRINKLE_NY", 64), env("WRINKLE_REPEATS", 5));
    let mut m = Membrane { nx, ny, formulation: Formulation::Mitc4Rm, ..Membrane::shear() };
    m.imperfection.seed = 1;
    let (model, start) = m.build().expect("sheet builds");
    let asm = Assembler::new(&model);
    let mut k = vec![0.0; asm.nnz()];
    let mut q = vec![0.0; model.dofs.n_nodes() * DOFS_PER_NODE];
    asm.tangent_of(&model, &start, &mut q, &mut k, Stiffness::Consistent);
    let (cp, ri) = (asm.col_ptr(), asm.row_idx());
    let diagonal: Vec<usize> = (0..asm.n()).filter_map(|c| (cp[c]..cp[c + 1]).find(|&p| ri[p] == c)).collect();
    let mut ldlt = SparseLdlt::new(&asm).expect("symbolic analysis");
    let mut sigma = 1e-3;
    let shifted = loop {
        let mut ks = k.clone();
        diagonal.iter().for_each(|&p| ks[p] *= 1.0 + sigma);
        if ldlt.factorize(&ks).is_ok_and(|i| i.negative == 0) {
            break ks;
        }
        sigma *= 4.0;
    };
    println!("shear {nx} × {ny}: {} equations, {} entries in L, σ = {sigma:.3e}; medians of {repeats} runs", asm.n(), ldlt.factor_len());
    let (mut factor, mut solve) = (Vec::new(), Vec::new());
    for _ in 0..repeats {
        let t = Instant::now();
        std::hint::black_box(ldlt.factorize(&shifted).expect("factorizes"));
        factor.push(1e3 * t.elapsed().as_secs_f64());
        let mut x: Vec<f64> = (0..asm.n()).map(|i| (i % 7) as f64 - 3.0).collect();
        let solves = 10;
        let t = Instant::now();
        for _ in 0..solves {
            ldlt.solve_in_place(&mut x);
            std::hint::black_box(&x);
        }
        solve.push(1e3 * t.elapsed().as_secs_f64() / solves as f64);
    }
    let med = |v: Vec<f64>| median(v).unwrap_or(f64::NAN);
    let (f, s) = (med(factor), med(solve));
    println!("| factorization (ms) | solve (ms) | factorization / solve | solve's bandwidth (GB/s) |");
    println!("|---|---|---|---|");
    println!("| {f:.1} | {s:.2} | {:.1} | {:.1} |", f / s, 16.0 * ldlt.factor_len() as f64 / (s * 1e6));
}
