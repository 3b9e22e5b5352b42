//! Criterion benchmarks of the solver's hot paths: a warm-started Newton solve, the
//! operator (kernel) build, the dense LU it rests on, the stability tracker along a
//! branch (S in factored form against written out), and shape morphing (one chord-warm
//! point, one column build with the fine-grid kernel), and the contact penalty at a rod
//! overlapping itself (the search for close pairs, and the Jacobian's part).

use criterion::{Criterion, criterion_group, criterion_main};
use elastica::solver::{Lu, Operator};
use elastica::spectral::Grid;
use elastica::{Params, Resolution, Solver};
use std::hint::black_box;
use std::sync::Arc;

fn warm_solve(c: &mut Criterion) {
    for n in [64, 128] {
        let mut solver = Solver::new(Resolution::Fixed(n));
        let start = solver
            .reach(&Params::kernel(8.0, 1.5, 0.22, 0.0))
            .unwrap()
            .0;
        let target = Params::kernel(8.0, 1.51, 0.22, 0.0);
        c.bench_function(&format!("warm_solve_mixed_N{n}"), |b| {
            b.iter(|| solver.solve(black_box(&target), Some(&start)).unwrap())
        });
    }
}

fn operator_build(c: &mut Criterion) {
    let grid = Arc::new(Grid::new(64));
    c.bench_function("operator_nonlocal_N64", |b| {
        b.iter(|| Operator::new(grid.clone(), black_box(0.1), black_box(0.3)))
    });
}

fn dense_lu(c: &mut Criterion) {
    let grid = Grid::new(64);
    let a = grid.d2().clone();
    let rhs: Vec<f64> = (0..65).map(|i| i as f64).collect();
    c.bench_function("lu_solve_65", |b| {
        b.iter(|| {
            let mut lu = Lu::new(black_box(a.as_ref()));
            let mut x = rhs.clone();
            lu.solve_in_place(&mut x);
            x
        })
    });
}

/// The pieces of a warm solve at N = 64: one mat-vec, one pair of triangular solves
/// with a kept factorisation, one residual, one `Solution` (what continuation reads).
fn pieces(c: &mut Criterion) {
    use elastica::solver::System;
    let grid = Arc::new(Grid::new(64));
    let a = grid.d2().clone();
    let x: Vec<f64> = (0..65).map(|i| (i as f64 * 0.1).sin()).collect();
    c.bench_function("mat_vec_65", |b| {
        let mut y = vec![0.0; 65];
        b.iter(|| elastica::spectral::kernels::mat_vec_into(&a, black_box(&x), &mut y))
    });
    let mut solver = Solver::new(Resolution::Fixed(64));
    let p = Params::kernel(8.0, 1.5, 0.22, 0.0);
    let sol = solver.reach(&p).unwrap().0;
    let op = solver.operator(64, &p);
    let system = System::new(&op, &p);
    // the Jacobian at the solution (non-singular), the same right-hand side every time
    let mut lu = Lu::new(system.jacobian(&sol.theta).as_ref());
    c.bench_function("triangular_solves_65", |b| {
        let mut y = x.clone();
        b.iter(|| {
            y.copy_from_slice(&x);
            lu.solve_in_place(black_box(&mut y))
        })
    });
    c.bench_function("residual_mixed_N64", |b| {
        b.iter(|| system.residual(black_box(&sol.theta)))
    });
    c.bench_function("solution_mixed_N64", |b| {
        b.iter(|| solver.assemble(&p, black_box(sol.theta.clone()), 3, 1e-12))
    });
}

/// 400 consecutive points of the bench path (G = 8, W_s = 0.22, ΔA = 0.001 from A = 0.5)
/// classified by a fresh tracker: one full decomposition, then points followed. S in
/// factored form (as `Solver::stability` gives it) and written out at every point.
fn stability_path(c: &mut Criterion) {
    use elastica::continuation::{SweepOptions, SweepParam, natural};
    use elastica::solver::{StabilityTracker, System};
    let mut solver = Solver::new(Resolution::Fixed(64));
    let base = Params::kernel(8.0, 0.5, 0.22, 0.0);
    let start = solver.reach(&base).unwrap().0;
    let values: Vec<f64> = (0..400).map(|i| 0.5 + 0.001 * i as f64).collect();
    let opts = SweepOptions {
        keep_solutions: true,
        ..SweepOptions::default()
    };
    let branch = natural(
        &mut solver,
        &base,
        SweepParam::A,
        &values,
        Some(start),
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    let sols: Vec<_> = branch
        .solutions
        .iter()
        .map(|s| s.clone().unwrap())
        .collect();
    let op = solver.operator(64, &base);
    c.bench_function("stability_path_factored_N64_400pts", |b| {
        b.iter(|| {
            let mut tracker = StabilityTracker::default();
            for sol in &sols {
                let system = System::new(&op, &sol.params);
                let (form, point) = system.interior_factored(&sol.theta).unwrap();
                black_box(tracker.classify_factored(form, point));
            }
        })
    });
    c.bench_function("stability_path_written_N64_400pts", |b| {
        b.iter(|| {
            let mut tracker = StabilityTracker::default();
            for sol in &sols {
                let system = System::new(&op, &sol.params);
                black_box(
                    tracker
                        .classify_with(63, |s| system.interior_operator_and_point(&sol.theta, s)),
                );
            }
        })
    });
}

fn morph(c: &mut Criterion) {
    use elastica::morph::{MorphParams, Morpher, Target, Workspace};
    let morpher = Morpher::new(Target::default(), Resolution::Fixed(64));
    let p = MorphParams {
        w: 0.1,
        ..MorphParams::default()
    };
    let column = morpher.column(64, &p).unwrap();
    let start = column.solve(1.5, None);
    let mut ws = Workspace::default();
    c.bench_function("morph_point_N64", |b| {
        b.iter(|| column.solve_in(black_box(1.51), Some(&start.theta), &mut ws))
    });
    let grid = Arc::new(Grid::new(160));
    let f: Vec<f64> = grid.nodes().iter().map(|s| s.cos()).collect();
    c.bench_function("convolve_fine_N160_W0.01", |b| {
        b.iter(|| elastica::model::convolve(&grid, black_box(0.01), &[&f]))
    });
}

/// The contact penalty (h = 0.02, 800 samples) at a shape that overlaps itself by a
/// quarter of its length: θ = −2.5π s, a loop of 1.25 turns, as a far Newton iterate
/// gives (the continuation at G = 20, A = −3.2, W_s = 0.3 meets tens of thousands of
/// pairs in its trial steps). The Jacobian reuses the pairs found at the same θ.
fn contact(c: &mut Criterion) {
    use elastica::solver::System;
    let p = Params::kernel(20.0, -3.2, 0.3, 0.0);
    let mut solver = Solver::new(Resolution::Fixed(64));
    let op = solver.operator(64, &p);
    let system = System::new(&op, &p);
    let theta: Vec<f64> = op
        .grid
        .nodes()
        .iter()
        .map(|&s| -2.5 * std::f64::consts::PI * s)
        .collect();
    let pairs = system.touch(&theta).map_or(0, |t| t.pair_count());
    assert!(pairs > 1000, "the loop overlaps with {pairs} pairs");
    c.bench_function("contact_find_loop_N64", |b| {
        b.iter(|| system.touch(black_box(&theta)))
    });
    c.bench_function("contact_jacobian_loop_N64", |b| {
        b.iter(|| system.jacobian(black_box(&theta)))
    });
    // three turns of one circle (θ = −6π s) on a large grid: every sample is within h
    // of samples on the other turns, as in the trial steps on the tight coils at
    // G = 30, W_s = 0.05 (N = 1024, up to 2·10⁵ pairs)
    let op = solver.operator(1024, &p);
    let system = System::new(&op, &p);
    let theta: Vec<f64> = op
        .grid
        .nodes()
        .iter()
        .map(|&s| -6.0 * std::f64::consts::PI * s)
        .collect();
    let pairs = system.touch(&theta).map_or(0, |t| t.pair_count());
    assert!(pairs > 10_000, "the coil overlaps with {pairs} pairs");
    c.bench_function("contact_jacobian_coil_N1024", |b| {
        b.iter(|| system.jacobian(black_box(&theta)))
    });
}

criterion_group!(
    benches,
    warm_solve,
    operator_build,
    dense_lu,
    pieces,
    stability_path,
    morph,
    contact
);
criterion_main!(benches);
