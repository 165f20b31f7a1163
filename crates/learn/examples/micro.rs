//! Micro-timings of the prediction parts (PCA projection, one ensemble forward pass).
use slamcorr_learn::pca::Pca;
use slamcorr_learn::rng::SplitMix64;
use std::time::Instant;
fn main() {
    let mut r = SplitMix64::new(1);
    let (dim, k) = (845, 24);
    let basis: Vec<f32> = (0..k * dim).map(|_| r.next_f64() as f32 - 0.5).collect();
    let pca = Pca::from_parts(dim, k, vec![0.001; dim], basis, vec![1.0; k], 1.0);
    let rows: Vec<Vec<f32>> = (0..1000).map(|_| (0..dim).map(|_| r.next_f64() as f32).collect()).collect();
    let mut z = vec![0f32; k];
    let mut acc = 0f32;
    for _ in 0..3 {
        let t = Instant::now();
        for _ in 0..10 {
            for l in &rows {
                pca.project(l, &mut z);
                acc += z[0];
            }
        }
        println!("pca project {:.3} µs", t.elapsed().as_secs_f64() * 1e6 / 10000.0);
    }
    std::hint::black_box(acc);
}
