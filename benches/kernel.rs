//! One evaluation of the arm's forward dynamics, the O(N) kernel (`arm::fast`) against the dense
//! generic model (`arm::accelerations`), at N = 3, 7, 20, 50: thesis links, every joint elastic,
//! gravity and a tip force (the most work either version does). Prints medians and the ratio.
//! Then what the portable math costs: the `libm` crate's functions (which the model and the laws
//! call, src/math/portable.rs) against the platform's C library (`f64::sin` and friends) on the
//! same arguments.
mod common;
use flexarm::arm::{self, ArmParams, ArmState};
use nalgebra::{SVector, Vector2};
use std::hint::black_box;

fn compare<const N: usize>(per_batch: usize) {
    let mut arm = ArmParams::<N>::thesis();
    arm.gravity = Vector2::new(0.0, -9.81);
    arm.inertia = SVector::repeat(0.1);
    arm.com = SVector::repeat(0.6);
    let q = SVector::<f64, N>::from_fn(|i, _| 0.3 + 0.1 * i as f64);
    let state = ArmState { q, dq: SVector::from_fn(|i, _| 0.2 - 0.05 * i as f64), qm: q.add_scalar(0.01), dqm: SVector::repeat(0.1) };
    let tau = SVector::<f64, N>::from_fn(|i, _| 1.0 - 0.1 * i as f64);
    let force = Vector2::new(3.0, -2.0);
    let (fast, _) = common::time_ns(201, per_batch, || {
        black_box(arm::fast::accelerations(black_box(&arm), black_box(&state), &tau, &force));
    });
    let (dense, _) = common::time_ns(201, per_batch.div_ceil(8).max(1), || {
        black_box(arm::accelerations(black_box(&arm), black_box(&state), &tau, &force));
    });
    println!("| {N:>2} | {fast:>9.0} | {dense:>10.0} | {:>6.1}× |", dense / fast);
}

/// Median ns per call of `f` over a sweep of arguments in [-4, 4].
fn per_call(f: impl Fn(f64) -> f64) -> f64 {
    const ARGUMENTS: usize = 256;
    let arguments: Vec<f64> = (0..ARGUMENTS).map(|k| -4.0 + 8.0 * k as f64 / ARGUMENTS as f64).collect();
    let (batch, _) = common::time_ns(201, 20, || {
        for &x in &arguments {
            black_box(f(black_box(x)));
        }
    });
    batch / ARGUMENTS as f64
}

fn portable_math() {
    println!("## Portable math (libm crate) against the platform's libm (load {})", common::load());
    println!("| function | libm crate (ns) | platform (ns) | libm/platform |");
    println!("|---|---:|---:|---:|");
    let rows: [(&str, fn(f64) -> f64, fn(f64) -> f64); 4] = [
        ("sin_cos", |x| { let (s, c) = libm::sincos(x); s + c }, |x| { let (s, c) = x.sin_cos(); s + c }),
        ("exp", libm::exp, f64::exp),
        ("tanh", libm::tanh, f64::tanh),
        ("pow(x, 0.2)", |x| libm::pow(x.abs(), 0.2), |x| x.abs().powf(0.2)),
    ];
    for (name, portable, platform) in rows {
        let (ours, theirs) = (per_call(portable), per_call(platform));
        println!("| {name} | {ours:.1} | {theirs:.1} | {:.2}× |", ours / theirs);
    }
}

fn main() {
    println!("## Dynamics kernel, one evaluation (load {})", common::load());
    println!("|  N | fast (ns) | dense (ns) | dense/fast |");
    println!("|---:|---:|---:|---:|");
    compare::<3>(2000);
    compare::<7>(1000);
    compare::<20>(200);
    compare::<50>(50);
    println!();
    portable_math();
}
