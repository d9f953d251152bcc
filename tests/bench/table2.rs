//! The paper's Table 2 in kind: Williams's toggle solved from rest at P = 100…800 N by the
//! hybrid, kinetic DR and adaptive DR (final tolerance 1e-10, hybrid initial 1e-5). Prints DR
//! steps, NR iterations, residual evaluations, median wall time over `REPEATS` runs and the
//! ratios kinetic/hybrid and adaptive/hybrid, each measured within the same run.
//! Run with `cargo bench --bench table2` (set WRINKLE_REPEATS to change the repeat count).

use wrinkle::model::state::State;
use wrinkle::scene::toggle::Toggle;
use wrinkle::solver::{solve, HybridSettings, Method, SolverSettings};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    // `cargo bench` passes `--bench`; ignore arguments.
    let repeats: usize = std::env::var("WRINKLE_REPEATS").ok().and_then(|s| s.parse().ok()).unwrap_or(5);
    let t = Toggle::default().build().expect("toggle builds");
    let methods = [Method::Hybrid, Method::Kinetic, Method::Adaptive];
    println!(
        "Williams's toggle, {} elements, {} free DOFs; medians of {repeats} runs",
        t.model.elements.len(),
        t.model.dofs.n_free()
    );
    println!("| P (N) | apex (mm) | neg. pivots | hybrid steps [NR] | kinetic steps | adaptive steps | hybrid s | kinetic s | adaptive s | kinetic/hybrid | adaptive/hybrid | kin/hyb residual evals |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let (mut rk, mut ra) = (Vec::new(), Vec::new());
    for i in 1..=8 {
        let p = 100.0 * i as f64;
        let mut times = vec![Vec::new(); 3];
        let mut ratio_k = Vec::new();
        let mut ratio_a = Vec::new();
        let mut last = Vec::new();
        for _ in 0..repeats {
            let mut run = Vec::new();
            for (j, m) in methods.iter().enumerate() {
                let st = SolverSettings {
                    method: *m,
                    hybrid: HybridSettings { r_tol_initial: 1e-5, u_tol_initial: 1e-5, ..HybridSettings::default() },
                    ..Default::default()
                };
                let mut s = State::reference(&t.model);
                let r = solve(&t.model, &st, &mut s, p).expect("solver set-up");
                assert!(r.converged(), "{m} at {p} N: {}", r.outcome);
                times[j].push(r.wall_s);
                run.push((r, t.apex_deflection(&s)));
            }
            ratio_k.push(run[1].0.wall_s / run[0].0.wall_s);
            ratio_a.push(run[2].0.wall_s / run[0].0.wall_s);
            last = run;
        }
        let (h, k, a) = (&last[0].0, &last[1].0, &last[2].0);
        let (mk, ma) = (median(ratio_k), median(ratio_a));
        rk.push(mk);
        ra.push(ma);
        println!(
            "| {p} | {:.4} | {} | {} [{}] | {} | {} | {:.4} | {:.4} | {:.4} | {:.2} | {:.2} | {:.2} |",
            last[0].1,
            h.final_inertia.map_or("-".to_string(), |i| i.negative.to_string()),
            h.dr_steps + h.nr_iterations,
            h.nr_iterations,
            k.dr_steps,
            a.dr_steps,
            median(times[0].clone()),
            median(times[1].clone()),
            median(times[2].clone()),
            mk,
            ma,
            k.residual_evals as f64 / h.residual_evals as f64,
        );
    }
    println!(
        "median over P: kinetic/hybrid {:.2}, adaptive/hybrid {:.2} (paper: 2.7–30.7 and 7.3–76.1)",
        median(rk),
        median(ra)
    );
}
