//! Micro-timings of the prediction parts of a dSML frame through the public API: the PCA
//! projection (845 → 24, dense and floored) and the forward passes of 5 × [30 × 25 × 2], one
//! member at a time and batched (`cargo run --release -p slamcorr-learn --example micro`).
//! Prints the median and the minimum over 15 repetitions of 2000 frames, and which copy of the
//! kernels ran (`SLAMCORR_SIMD=avx2` or `portable` caps it).
use slamcorr_geom::SplitMix64;
use slamcorr_learn::{simd_level, Ensemble, Mlp, MlpShape, Pca};
use std::time::Instant;

fn time(label: &str, mut f: impl FnMut(usize) -> f32) {
    let mut times = Vec::new();
    let mut acc = 0f32;
    for _ in 0..15 {
        let t = Instant::now();
        for i in 0..2000 {
            acc += f(i);
        }
        times.push(t.elapsed().as_secs_f64() * 1e6 / 2000.0);
    }
    times.sort_by(f64::total_cmp);
    std::hint::black_box(acc);
    println!("{label}: median {:.3} µs, min {:.3} µs", times[7], times[0]);
}

fn main() {
    println!("kernels: {}", simd_level());
    let mut r = SplitMix64::new(1);
    let (dim, k) = (845, 24);
    let basis: Vec<f32> = (0..k * dim).map(|_| r.next_f64() as f32 - 0.5).collect();
    let pca = Pca::from_parts(dim, k, vec![0.001; dim], basis.clone(), vec![1.0; k], 1.0, 0.0);
    let floored = Pca::from_parts(dim, k, vec![0.001; dim], basis, vec![1.0; k], 1.0, 1e-6);
    let rows: Vec<Vec<f32>> = (0..2000).map(|_| (0..dim).map(|_| r.next_f64() as f32).collect()).collect();
    let mut z = vec![0f32; k];
    time("pca project", |i| {
        pca.project(&rows[i], &mut z);
        z[0]
    });
    // SLAM-like rows: a softmax over the candidates whose mass sits on about a tenth of them.
    let peaked: Vec<Vec<f32>> = (0..2000)
        .map(|i| {
            let centre = (i * 37) % dim;
            let v: Vec<f32> =
                (0..dim).map(|d| (-0.5 * ((d as f64 - centre as f64) / 12.0).powi(2)).exp() as f32).collect();
            let s: f32 = v.iter().sum();
            v.iter().map(|x| x / s).collect()
        })
        .collect();
    time("pca project, SLAM-like rows, dense", |i| {
        pca.project(&peaked[i], &mut z);
        z[0]
    });
    time("pca project, SLAM-like rows, floor 1e-6", |i| {
        floored.project(&peaked[i], &mut z);
        z[0]
    });
    time("pca project, SLAM-like rows, floor 1e-6, 8 rows (in cache, as a row the SLAM just wrote)", |i| {
        floored.project(&peaked[i % 8], &mut z);
        z[0]
    });
    time("pca project, uniform rows, dense, 8 rows (in cache)", |i| {
        pca.project(&rows[i % 8], &mut z);
        z[0]
    });
    let mut one_hit = vec![0f32; dim];
    one_hit[400] = 1.0;
    time("pca project, a row with one candidate above the floor", |_| {
        floored.project(&one_hit, &mut z);
        z[0]
    });
    let zeroed: Vec<Vec<f32>> =
        peaked.iter().map(|r| r.iter().map(|&v| if v < 1e-6 { 0.0 } else { v }).collect()).collect();
    time("pca project, SLAM-like rows cut at 1e-6 (no subnormals), floor 1e-6", |i| {
        floored.project(&zeroed[i], &mut z);
        z[0]
    });
    let shape = MlpShape { inputs: 30, hidden: 25, outputs: 2 };
    let members: Vec<Mlp> = (0..5)
        .map(|_| Mlp::new(shape, (0..shape.n_params()).map(|_| (r.next_f64() - 0.5) as f32 * 0.6).collect()))
        .collect();
    let xs: Vec<Vec<f32>> = (0..2000).map(|_| (0..30).map(|_| r.next_f64() as f32 - 0.5).collect()).collect();
    let mut out = [0f32; 2];
    time("5 forward passes", |i| {
        let mut s = 0f32;
        for m in &members {
            m.predict_into(&xs[i], &mut out);
            s += out[0];
        }
        s
    });
    let ensemble = Ensemble::new(members, vec![]);
    let mut outs = [0f32; 10];
    time("ensemble forward (5 members, batched tanh)", |i| {
        ensemble.predict_members(&xs[i], &mut outs);
        outs[0]
    });
}
