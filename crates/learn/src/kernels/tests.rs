//! Every copy of the kernels this CPU can run gives the portable copy's bits (the module doc's
//! determinism claim), and the packed layout round-trips.
//!
//! A copy the CPU cannot run cannot be compared here; each test prints (eprintln) which copies it
//! did not compare and why, fails when an x86-64 CPU with AVX2 + FMA compared none, and, with
//! `SLAMCORR_REQUIRE_AVX512=1` (a CI machine with AVX-512), fails when the AVX-512 copy was not
//! compared.

use super::*;
use slamcorr_geom::SplitMix64;

/// Of the non-portable copies `exist` (those the kernel has), the ones this CPU runs; prints the
/// others with the reason and applies the requirements of the module doc.
fn runnable(kernel: &str, exist: &[Simd]) -> Vec<Simd> {
    let cpu = detected();
    let mut compared = Vec::new();
    for &copy in exist {
        if copy <= cpu {
            compared.push(copy);
            continue;
        }
        let why = if cfg!(not(target_arch = "x86_64")) {
            "not an x86-64 CPU"
        } else if copy == Simd::Avx2 {
            "the CPU has no AVX2 + FMA"
        } else {
            "the CPU has no AVX-512F"
        };
        eprintln!("{kernel}: the {} copy was not compared with the portable one: {why}", copy.name());
    }
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        assert!(
            compared.contains(&Simd::Avx2),
            "{kernel}: an x86-64 CPU with AVX2 + FMA, but the AVX2 copy was not compared (detected {cpu:?})"
        );
    }
    if exist.contains(&Simd::Avx512) && std::env::var("SLAMCORR_REQUIRE_AVX512").as_deref() == Ok("1") {
        assert!(
            compared.contains(&Simd::Avx512),
            "{kernel}: SLAMCORR_REQUIRE_AVX512=1, but this CPU cannot run the AVX-512 copy (detected {cpu:?})"
        );
    }
    compared
}

fn uniform(r: &mut SplitMix64, n: usize, lo: f64, hi: f64) -> Vec<f32> {
    (0..n).map(|_| (lo + (hi - lo) * r.next_f64()) as f32).collect()
}

/// A packing of `[inputs × hidden × 2]` with random parameters (padding zero).
fn net(r: &mut SplitMix64, inputs: usize, hidden: usize) -> (Packing, Vec<f32>) {
    let pk = Packing::new(inputs, hidden, 2);
    let params = uniform(r, inputs * hidden + hidden + 2 * hidden + 2, -0.5, 0.5);
    (pk, pk.pack(&params))
}

#[test]
fn pack_unpack_round_trips_and_pads_with_zeros() {
    let pk = Packing::new(3, 5, 2);
    assert_eq!(pk.lanes, 8);
    let params: Vec<f32> = (0..3 * 5 + 5 + 5 * 2 + 2).map(|i| i as f32 + 1.0).collect();
    let p = pk.pack(&params);
    assert_eq!(p.iter().filter(|v| **v == 0.0).count(), pk.len() - params.len());
    assert_eq!(pk.unpack(&p), params);
    // W2 is output-major in the packed layout: W2[h = 1][o = 0] (numpy index 15 + 5 + 2)
    assert_eq!(p[pk.w2() + 1], params[3 * 5 + 5 + 2]);
}

#[test]
fn every_copy_of_the_forward_passes_gives_the_portable_bits() {
    let single = runnable("forward", &[Simd::Avx2]);
    let many = runnable("forward_many", &[Simd::Avx2, Simd::Avx512]);
    let mut r = SplitMix64::new(3);
    // 8, 16, 32 and 64 lanes: the AVX-512 copy takes the multiples of 16
    for hidden in [4usize, 16, 25, 64] {
        let (pk, p) = net(&mut r, 30, hidden);
        let x = uniform(&mut r, 30, -2.0, 2.0);
        let mut want = [0f32; 2];
        pk.forward_at(Simd::Portable, &p, &x, &mut want);
        for &level in &single {
            let mut got = [0f32; 2];
            pk.forward_at(level, &p, &x, &mut got);
            assert_eq!(got, want, "hidden {hidden}, {level:?}");
        }
        // nine members (a batch of eight and one) equal nine single passes, in every copy
        let all: Vec<f32> = (0..9).flat_map(|m| p.iter().map(move |v| v * (1.0 + m as f32 * 0.1))).collect();
        let mut one = [0f32; 2];
        let mut want = vec![0f32; 18];
        for m in 0..9 {
            pk.forward_at(Simd::Portable, &all[m * pk.len()..(m + 1) * pk.len()], &x, &mut one);
            want[2 * m..2 * m + 2].copy_from_slice(&one);
        }
        for &level in [Simd::Portable].iter().chain(&many) {
            let mut got = vec![0f32; 18];
            pk.forward_many_at(level, &all, &x, &mut got);
            assert_eq!(got, want, "hidden {hidden}, {level:?}");
        }
    }
}

#[test]
fn every_copy_of_the_gradient_and_the_loss_gives_the_portable_bits() {
    let grads = runnable("gradient", &[Simd::Avx2, Simd::Avx512]);
    let losses = runnable("squared error", &[Simd::Avx2]);
    let mut r = SplitMix64::new(4);
    for hidden in [4usize, 16, 25, 48, 64] {
        let (pk, p) = net(&mut r, 30, hidden);
        // 600 rows: two blocks of 256 and a tail; the AVX-512 copy's blocks of 4 and its tail
        let n = 603;
        let x = uniform(&mut r, n * 30, -2.0, 2.0);
        let y = uniform(&mut r, n * 2, -0.5, 0.5);
        let rows: Vec<u32> = (0..n as u32).rev().collect();
        let mut want = vec![0f32; pk.len()];
        let batch = pk.batch(&x, &y, &rows);
        let sq = pk.sq_error_grad_at(Simd::Portable, &p, batch, &mut want);
        assert!(want.iter().any(|g| *g != 0.0));
        for &level in &grads {
            let mut got = vec![0f32; pk.len()];
            assert_eq!(pk.sq_error_grad_at(level, &p, batch, &mut got), sq, "hidden {hidden}, {level:?}");
            assert_eq!(got, want, "hidden {hidden}, {level:?}");
        }
        let loss = pk.sq_error_at(Simd::Portable, &p, batch);
        // the gradient pass sums the same squared errors in blocks of rows
        assert!((loss - sq).abs() <= 1e-12 * sq, "{loss} vs {sq}");
        for &level in &losses {
            assert_eq!(pk.sq_error_at(level, &p, batch), loss, "hidden {hidden}, {level:?}");
        }
    }
}

#[test]
fn every_copy_of_the_gradient_scaling_gives_the_portable_bits() {
    let copies = runnable("scale", &[Simd::Avx2]);
    let mut r = SplitMix64::new(5);
    let g = uniform(&mut r, 1001, -1.0, 1.0);
    let p = uniform(&mut r, 1001, -1.0, 1.0);
    for penalty in [None, Some((3e-4f32, &p[..]))] {
        let mut want = g.clone();
        scale_at(Simd::Portable, &mut want, 1.0 / 17.0, penalty);
        // the arithmetic itself, to an f32 rounding: g / 17 (+ c p)
        for ((w, g), p) in want.iter().zip(&g).zip(&p) {
            let (scaled, pen) = (*g as f64 / 17.0, penalty.map_or(0.0, |(c, _)| c as f64 * *p as f64));
            let tol = 2.0 * f32::EPSILON as f64 * (scaled.abs() + pen.abs());
            assert!((*w as f64 - (scaled + pen)).abs() <= tol, "{w} vs {}", scaled + pen);
        }
        for &level in &copies {
            let mut got = g.clone();
            scale_at(level, &mut got, 1.0 / 17.0, penalty);
            assert_eq!(got, want, "{level:?}");
        }
    }
}

#[test]
fn every_copy_of_the_projections_gives_the_portable_bits() {
    let dense = runnable("dense projection", &[Simd::Avx2]);
    let floored = runnable("floored projection", &[Simd::Avx2, Simd::Avx512]);
    let mut r = SplitMix64::new(6);
    let dim = 845;
    // 8, 16, 24 and 32 lanes (every register split of the AVX-512 copy) and the slice path
    for lanes in [8usize, 16, 24, 32, 40] {
        let bt = uniform(&mut r, dim * lanes, -0.5, 0.5);
        // a peak of ~90 candidates above the floor, the rest far below it (and some exact 0)
        let l: Vec<f32> = crate::test_data::peaked_likelihoods(&mut r, dim);
        let mut want = vec![0f32; lanes];
        project_at(Simd::Portable, &bt, lanes, &l, &mut want);
        // the lane kernel and the slice version are two codes for one sum
        let mut slices = vec![0f32; lanes];
        portable::project_slices(&bt, lanes, &l, &mut slices);
        assert_eq!(want, slices, "lanes {lanes}");
        for &level in &dense {
            let mut got = vec![0f32; lanes];
            project_at(level, &bt, lanes, &l, &mut got);
            assert_eq!(got, want, "lanes {lanes}, {level:?}");
        }
        let mut bad = l.clone();
        bad[5] = f32::NAN;
        for v in [&l, &bad] {
            let mut want = vec![0f32; lanes];
            project_floored_at(Simd::Portable, &bt, lanes, v, 1e-6, &mut want);
            let mut slices = vec![0f32; lanes];
            portable::sparse_slices(&bt, lanes, v, 1e-6, &mut slices);
            assert!(same(&want, &slices), "lanes {lanes}: {want:?} vs {slices:?}");
            for &level in &floored {
                let mut got = vec![0f32; lanes];
                project_floored_at(level, &bt, lanes, v, 1e-6, &mut got);
                assert!(same(&got, &want), "lanes {lanes}, {level:?}: {got:?} vs {want:?}");
            }
        }
        // the NaN propagates (it counts as above the floor) in every lane
        let mut out = vec![0f32; lanes];
        project_floored_at(Simd::Portable, &bt, lanes, &bad, 1e-6, &mut out);
        assert!(out.iter().all(|v| v.is_nan()), "lanes {lanes}");
    }
}

/// The same bits, or both NaN (a NaN's payload may differ between a hardware and a software fma).
fn same(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}
