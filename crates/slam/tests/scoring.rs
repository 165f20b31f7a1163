//! The scorer on a hand-built grid and scan (the Cartographer habit: a small map whose answer
//! is known), the distribution, the order and the configuration errors.

use slamcorr_geom::Pose2;
use slamcorr_slam::grid::Grid;
use slamcorr_slam::matcher::{distribution, score, Backend, Centre, FieldView};
use slamcorr_slam::{candidate_lattice, candidate_layout, CandidateConfig, PositionLayout, Slam, SlamConfig};

/// An L-shaped wall of saturated cells, and the points of its cell centres seen from `truth`.
fn l_shaped_map(truth: &Pose2) -> (Grid, Vec<[f32; 2]>) {
    let cfg = SlamConfig::default();
    let mut grid = Grid::new(&cfg.grid, &cfg.field);
    grid.recentre(0.0, 0.0).unwrap();
    let mut pts = Vec::new();
    let cell = 0.05;
    let inv = truth.inverse();
    for k in 0..30 {
        // Cell centres: (k + 0.5)·cell.
        let wall_x = [(20 + k) as f64 * cell + cell / 2.0, 30.0 * cell + cell / 2.0];
        let wall_y = [50.0 * cell + cell / 2.0, (10 + k) as f64 * cell + cell / 2.0];
        for p in [wall_x, wall_y] {
            assert!(grid.set_log_odds(p[0], p[1], 3.5));
            let q = inv.transform_point(p);
            pts.push([q[0] as f32, q[1] as f32]);
        }
    }
    (grid, pts)
}

fn view(grid: &Grid) -> FieldView<'_> {
    grid.field_view()
}

#[test]
fn the_best_candidate_on_a_hand_built_grid_is_the_known_one() {
    let set = candidate_layout(&CandidateConfig::default());
    let truth = Pose2::new(0.4, 0.3, 0.2);
    let (grid, pts) = l_shaped_map(&truth);
    // Centre the candidates so that the truth is candidate (h = 35, offset (1, -1)).
    let step_rad = 0.1f64.to_radians();
    let centre = Centre { x_m: truth.x - 0.05, y_m: truth.y + 0.05, theta_rad: truth.theta - 3.0 * step_rad };
    let p = set.positions.iter().position(|&o| o == [1, -1]).unwrap();
    let known = set.index(p, 35);
    let mut scores = vec![0.0; set.len()];
    score(Backend::best(), &view(&grid), &set, Some(1), &pts, centre, &mut scores, None);
    let mut probs = vec![0.0; set.len()];
    let best = distribution(&scores, 0.02, pts.len(), &mut probs);
    assert_eq!(best, known, "best {best} {:?}, known {known} {:?}", set.offset(best), set.offset(known));
    // Every beam on a saturated cell centre: per-beam log-likelihood 0 (ln 1).
    assert!(scores[known].abs() < 1e-3, "{}", scores[known]);
    let sum: f64 = probs.iter().map(|&p| f64::from(p)).sum();
    assert!((sum - 1.0).abs() < 1e-5, "sum {sum}");
    assert!(probs[known] > probs.iter().enumerate().filter(|&(k, _)| k != known).map(|(_, &p)| p).fold(0.0, f32::max));
}

#[test]
fn the_fast_kernel_equals_one_lookup_per_candidate() {
    let truth = Pose2::new(0.41, 0.33, 0.25);
    let (grid, pts) = l_shaped_map(&truth);
    for layout in [PositionLayout::Diamond, PositionLayout::Square] {
        for (radius, step) in
            [(0, 0.05), (1, 0.05), (2, 0.05), (3, 0.05), (1, 0.1), (2, 0.1), (3, 0.1), (1, 0.15), (2, 0.15), (4, 0.05)]
        {
            let set = candidate_lattice(layout, radius, step, 9, 0.3f64.to_radians());
            let centre = Centre { x_m: 0.437, y_m: 0.291, theta_rad: 0.23 };
            let (mut fast, mut slow) = (vec![0.0; set.len()], vec![0.0; set.len()]);
            score(
                Backend::best(),
                &view(&grid),
                &set,
                Some((step / 0.05f64).round() as i32),
                &pts,
                centre,
                &mut fast,
                None,
            );
            score(Backend::best(), &view(&grid), &set, None, &pts, centre, &mut slow, None);
            for (k, (a, b)) in fast.iter().zip(&slow).enumerate() {
                assert!((a - b).abs() < 2e-3 * (1.0 + b.abs()), "{layout:?} r{radius} step {step} k{k}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn points_outside_the_window_score_the_floor_for_every_candidate() {
    let truth = Pose2::new(0.0, 0.0, 0.0);
    let (grid, _) = l_shaped_map(&truth);
    let set = candidate_layout(&CandidateConfig::default());
    let far = vec![[10_000.0f32, 0.0]; 7];
    let mut scores = vec![0.0; set.len()];
    score(
        Backend::best(),
        &view(&grid),
        &set,
        Some(1),
        &far,
        Centre { x_m: 0.0, y_m: 0.0, theta_rad: 0.0 },
        &mut scores,
        None,
    );
    for s in scores {
        assert!((s - 7.0 * 0.05f32.ln()).abs() < 1e-4, "{s}");
    }
}

#[test]
fn bad_configuration_is_a_clear_error() {
    type Change = Box<dyn Fn(&mut SlamConfig)>;
    let cases: Vec<(&str, Change)> = vec![
        ("candidates.heading_count", Box::new(|c| c.candidates.heading_count = 64)),
        ("candidates.heading_count", Box::new(|c| c.candidates.heading_count = 0)),
        ("candidates.position_step_m", Box::new(|c| c.candidates.position_step_m = 0.0)),
        ("candidates.position_step_m", Box::new(|c| c.candidates.position_step_m = 0.07)),
        ("candidates.heading_step_deg", Box::new(|c| c.candidates.heading_step_deg = 0.0)),
        ("grid.cell_size_m", Box::new(|c| c.grid.cell_size_m = -1.0)),
        ("coarse.heading_count", Box::new(|c| c.coarse.heading_count = 30)),
        ("coarse.beam_stride", Box::new(|c| c.coarse.beam_stride = 0)),
        ("coarse.position_step_m", Box::new(|c| c.coarse.position_step_m = f64::NAN)),
        ("field.z_rand", Box::new(|c| c.field.z_rand = 1.0)),
        ("grid.log_odds_miss", Box::new(|c| c.grid.log_odds_miss = 0.4)),
        ("grid.update_min_travel_m", Box::new(|c| c.grid.update_min_travel_m = -0.1)),
        ("motion.prior_sigma_deg", Box::new(|c| c.motion.prior_sigma_deg = f64::INFINITY)),
    ];
    for (field, change) in cases {
        let mut cfg = SlamConfig::default();
        change(&mut cfg);
        let err = Slam::new(cfg).err().unwrap_or_else(|| panic!("{field}: accepted"));
        assert_eq!(err.field, field, "{err}");
        assert!(err.to_string().contains(field), "{err}");
    }
    let err = Slam::with_threads(SlamConfig::default(), 0).err().unwrap();
    assert_eq!(err.field, "threads");
    // The even count is called out as such.
    let mut cfg = SlamConfig::default();
    cfg.candidates.heading_count = 64;
    assert!(Slam::new(cfg).err().unwrap().msg.contains("odd"));
}

/// The builds of the kernel this CPU cannot run, each with the CPU features it lacks.
#[cfg(target_arch = "x86_64")]
fn builds_not_run(available: &[Backend]) -> Vec<(Backend, Vec<&'static str>)> {
    let has = |f: &str| match f {
        "avx2" => std::is_x86_feature_detected!("avx2"),
        "avx512vl" => std::is_x86_feature_detected!("avx512vl"),
        "avx512vnni" => std::is_x86_feature_detected!("avx512vnni"),
        _ => unreachable!("{f}"),
    };
    // Every build and the features it needs (the match is exhaustive: a new build must be listed).
    let needs = |b: Backend| -> &'static [&'static str] {
        match b {
            Backend::Scalar | Backend::Sse2 => &[],
            Backend::Avx2 | Backend::Avx2Diamond => &["avx2"],
            Backend::VnniDiamond => &["avx2", "avx512vl", "avx512vnni"],
        }
    };
    [Backend::Scalar, Backend::Sse2, Backend::Avx2, Backend::Avx2Diamond, Backend::VnniDiamond]
        .into_iter()
        .filter(|b| !available.contains(b))
        .map(|b| (b, needs(b).iter().copied().filter(|f| !has(f)).collect()))
        .collect()
}

#[test]
fn every_build_of_the_kernel_gives_the_same_bits() {
    let truth = Pose2::new(0.41, 0.33, 0.25);
    let (grid, mut pts) = l_shaped_map(&truth);
    // A few points off the window too, and more than one chunk of 32 beams.
    pts.extend([[10_000.0f32, 0.0], [0.0, -10_000.0], [f32::NAN, 1.0]]);
    let backends = Backend::available();
    #[cfg(target_arch = "x86_64")]
    {
        assert!(backends.contains(&Backend::Sse2));
        // Say which builds are not compared (shown with --nocapture, or when this test fails);
        // SLAMCORR_REQUIRE_AVX512=1 (on a machine that must test the AVX-512 VNNI build) fails
        // when that build cannot run.
        let skipped = builds_not_run(&backends);
        for (b, missing) in &skipped {
            eprintln!("every_build_of_the_kernel_gives_the_same_bits: {b:?} not compared: the CPU lacks {missing:?}");
        }
        if std::env::var_os("SLAMCORR_REQUIRE_AVX512").is_some_and(|v| v == "1") {
            if let Some((_, missing)) = skipped.iter().find(|(b, _)| *b == Backend::VnniDiamond) {
                panic!(
                    "SLAMCORR_REQUIRE_AVX512=1 but the VnniDiamond build cannot run here: the CPU lacks {missing:?}"
                );
            }
        }
    }
    for layout in [PositionLayout::Diamond, PositionLayout::Square] {
        for (radius, step) in
            [(0, 0.05), (1, 0.05), (2, 0.05), (3, 0.05), (1, 0.1), (2, 0.1), (3, 0.1), (1, 0.15), (2, 0.15)]
        {
            let set = candidate_lattice(layout, radius, step, 9, 0.3f64.to_radians());
            let centre = Centre { x_m: 0.437, y_m: 0.291, theta_rad: 0.23 };
            let cps = (step / 0.05f64).round() as i32;
            let mut reference = vec![0.0f32; set.len()];
            score(Backend::Scalar, &view(&grid), &set, Some(cps), &pts, centre, &mut reference, None);
            for &b in &backends {
                let mut out = vec![0.0f32; set.len()];
                score(b, &view(&grid), &set, Some(cps), &pts, centre, &mut out, None);
                assert!(
                    out.iter().zip(&reference).all(|(x, y)| x.to_bits() == y.to_bits()),
                    "{b:?} {layout:?} r{radius}"
                );
            }
        }
    }
}

/// The field of the L-shaped map computed here from its definition (field.rs: σ 0.1 m = 2 cells,
/// kernel disc of radius 4 cells, z_rand 0.05), in f64, and interpolated bilinearly in f64.
fn reference_score(walls: &[(i64, i64)], pts: &[[f32; 2]], pose: &Pose2) -> f64 {
    let field = |cx: i64, cy: i64| -> f64 {
        let mut g = 0.0f64;
        for &(wx, wy) in walls {
            let d2 = ((wx - cx).pow(2) + (wy - cy).pow(2)) as f64;
            if d2 <= 16.0 {
                g = g.max((-d2 / 8.0).exp());
            }
        }
        (0.05 + 0.95 * g).ln()
    };
    let mut s = 0.0;
    for p in pts {
        let q = pose.transform_point([f64::from(p[0]), f64::from(p[1])]);
        // Cell centres at (k + 0.5)·cell; the window origin is a multiple of the cell.
        let (u, v) = (q[0] / 0.05 - 0.5, q[1] / 0.05 - 0.5);
        let (x, y) = (u.floor() as i64, v.floor() as i64);
        let (fu, fv) = (u - x as f64, v - y as f64);
        let lo = field(x, y) * (1.0 - fu) + field(x + 1, y) * fu;
        let hi = field(x, y + 1) * (1.0 - fu) + field(x + 1, y + 1) * fu;
        s += lo * (1.0 - fv) + hi * fv;
    }
    s
}

#[test]
fn fixed_point_scores_match_a_float_field_interpolated_in_f64() {
    let truth = Pose2::new(0.41, 0.33, 0.25);
    let (grid, pts) = l_shaped_map(&truth);
    let walls: Vec<(i64, i64)> = (0..30).flat_map(|k| [(20 + k, 30), (50, 10 + k)]).collect();
    let set = candidate_layout(&CandidateConfig::default());
    let centre = Centre { x_m: 0.437, y_m: 0.291, theta_rad: 0.23 };
    let mut scores = vec![0.0f32; set.len()];
    score(Backend::best(), &view(&grid), &set, Some(1), &pts, centre, &mut scores, None);
    let mut worst = 0.0f64;
    for (k, &s) in scores.iter().enumerate() {
        let (dx, dy, dth) = set.offset(k);
        let pose = Pose2::new(centre.x_m + dx, centre.y_m + dy, centre.theta_rad + dth);
        let r = reference_score(&walls, &pts, &pose);
        worst = worst.max((f64::from(s) - r).abs() / pts.len() as f64);
    }
    // Per beam: far below the temperature (0.02) and the spread of the scores.
    assert!(worst < 1e-3, "worst per-beam difference {worst}");
}
