//! Kernel benchmarks on the paper's sheared-membrane mesh: 380 × 128 × 0.025 mm Kapton,
//! 95 × 32 = 3040 MITC4 elements, 3168 nodes. Run with `cargo bench --bench kernel`. The
//! element passes also run with `mitc4_rm` (the sheared sheet's default), on the same state.
//!
//! The state is the reference plus the shear field u_x = δ y/128 (δ = 3 mm) and a seeded
//! out-of-plane ripple of 10 % of the thickness with small rotations, so every kernel branch
//! does real work.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use wrinkle::assembly::Assembler;
use wrinkle::element::section::{Material, ShellSection};
use wrinkle::element::ElementKind;
use wrinkle::model::dofs::{DOFS_PER_NODE, UX};
use wrinkle::model::mesh::rectangle;
use wrinkle::model::state::State;
use wrinkle::model::{Model, ModelBuilder};
use wrinkle::solver::SparseLdlt;

fn shear_model(formulation: ElementKind) -> Model {
    let mesh = rectangle(380.0, 128.0, 95, 32).unwrap();
    let section =
        ShellSection::new(Material { youngs_modulus: 3530.0, poisson_ratio: 0.3, density: 1.13e-9 }, 0.025).unwrap();
    let mut b = ModelBuilder::new(mesh, section);
    b.element_kind(formulation);
    for n in b.mesh().nodes_where(|x| x[1].abs() < 1e-9) {
        b.clamp(n).unwrap();
    }
    for n in b.mesh().nodes_where(|x| (x[1] - 128.0).abs() < 1e-9) {
        b.clamp(n).unwrap();
        b.prescribe(n, UX, 3.0).unwrap();
    }
    b.build().unwrap()
}

fn perturbed_state(model: &Model) -> State {
    let mut s = State::reference(model);
    s.apply_prescribed(model, 1.0);
    let mut du = vec![0.0; model.dofs.n_free()];
    let mut seed = 1u64;
    for (i, v) in du.iter_mut().enumerate() {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let r = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        *v = if i % DOFS_PER_NODE == 2 { 0.005 * r } else { 1e-3 * r };
    }
    s.apply_increment(model, &du, 1.0);
    for n in 0..model.mesh.n_nodes() {
        if model.dofs.equation(n, UX).is_some() {
            s.displacement[n][0] += 3.0 * model.mesh.nodes[n][1] / 128.0;
        }
    }
    s
}

fn kernels(c: &mut Criterion) {
    let model = shear_model(ElementKind::Mitc4);
    let state = perturbed_state(&model);
    let asm = Assembler::new(&model);
    let nodal = model.mesh.n_nodes() * DOFS_PER_NODE;
    let mut q = vec![0.0; nodal];
    let mut k = vec![0.0; asm.nnz()];
    let n_el = model.elements.len() as u64;

    let mut g = c.benchmark_group("shear_95x32");
    g.sample_size(30);
    g.throughput(Throughput::Elements(n_el));
    g.bench_function(BenchmarkId::new("internal_force", n_el), |b| {
        b.iter(|| black_box(asm.internal_force(&model, &state, &mut q)))
    });
    g.bench_function(BenchmarkId::new("tangent_assembly", n_el), |b| {
        b.iter(|| black_box(asm.tangent(&model, &state, &mut q, &mut k)))
    });
    // The same passes on the calling thread plus one helper (`--threads-per-case 2`).
    let mut asm2 = asm.clone();
    asm2.set_threads(2).unwrap();
    g.bench_function(BenchmarkId::new("internal_force_2_threads", n_el), |b| {
        b.iter(|| black_box(asm2.internal_force(&model, &state, &mut q)))
    });
    g.bench_function(BenchmarkId::new("tangent_assembly_2_threads", n_el), |b| {
        b.iter(|| black_box(asm2.tangent(&model, &state, &mut q, &mut k)))
    });
    let rm = shear_model(ElementKind::Mitc4Rm);
    let asm_rm = Assembler::new(&rm);
    g.bench_function(BenchmarkId::new("internal_force_mitc4_rm", n_el), |b| {
        b.iter(|| black_box(asm_rm.internal_force(&rm, &state, &mut q)))
    });
    g.bench_function(BenchmarkId::new("tangent_assembly_mitc4_rm", n_el), |b| {
        b.iter(|| black_box(asm_rm.tangent(&rm, &state, &mut q, &mut k)))
    });
    asm.tangent(&model, &state, &mut q, &mut k);
    let mut ldlt = SparseLdlt::new(&asm).unwrap();
    let rhs: Vec<f64> = (0..asm.n()).map(|i| (i as f64).sin()).collect();
    let mut x = rhs.clone();
    g.throughput(Throughput::Elements(asm.n() as u64));
    g.bench_function(BenchmarkId::new("ldlt_factor_solve", asm.n()), |b| {
        b.iter(|| {
            ldlt.factorize(&k).unwrap();
            x.copy_from_slice(&rhs);
            ldlt.solve_in_place(&mut x);
            black_box(x[0])
        })
    });
    g.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
