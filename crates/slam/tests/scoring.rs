//! The scorer on a hand-built grid and scan (the Cartographer habit: a small map whose answer
//! is known), the distribution, the order and the configuration errors.

use slamcorr_geom::Pose2;
use slamcorr_slam::grid::Grid;
use slamcorr_slam::matcher::{distribution, score_fine, score_generic, Centre, FieldView};
use slamcorr_slam::{CandidateConfig, CandidateSet, PositionLayout, SlamConfig, Slam};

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
    let (ox, oy) = grid.window_origin_m();
    FieldView { field: grid.field_slice(), width: grid.width(), origin_x_m: ox, origin_y_m: oy, cell_m: 0.05, floor: 0.05f32.ln() }
}

#[test]
fn the_best_candidate_on_a_hand_built_grid_is_the_known_one() {
    let set = CandidateSet::new(&CandidateConfig::default());
    let truth = Pose2::new(0.4, 0.3, 0.2);
    let (grid, pts) = l_shaped_map(&truth);
    // Centre the candidates so that the truth is candidate (h = 35, offset (1, -1)).
    let step_rad = 0.1f64.to_radians();
    let centre = Centre { x_m: truth.x - 0.05, y_m: truth.y + 0.05, theta_rad: truth.theta - 3.0 * step_rad };
    let p = set.offsets.iter().position(|&o| o == (1, -1)).unwrap();
    let known = set.index(35, p);
    let mut scores = vec![0.0; set.len()];
    score_fine(&view(&grid), &set, 1, &pts, centre, &mut scores, None);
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
        for (radius, step) in [(1, 0.05), (2, 0.05), (3, 0.05), (1, 0.1), (4, 0.05)] {
            let set = CandidateSet::from_layout(layout, radius, step, 9, 0.3f64.to_radians());
            let centre = Centre { x_m: 0.437, y_m: 0.291, theta_rad: 0.23 };
            let (mut fast, mut slow) = (vec![0.0; set.len()], vec![0.0; set.len()]);
            score_fine(&view(&grid), &set, (step / 0.05f64).round() as i32, &pts, centre, &mut fast, None);
            score_generic(&view(&grid), &set, &pts, centre, &mut slow, None);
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
    let set = CandidateSet::new(&CandidateConfig::default());
    let far = vec![[10_000.0f32, 0.0]; 7];
    let mut scores = vec![0.0; set.len()];
    score_fine(&view(&grid), &set, 1, &far, Centre { x_m: 0.0, y_m: 0.0, theta_rad: 0.0 }, &mut scores, None);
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

#[test]
fn the_avx_build_of_the_kernel_gives_the_same_bits_as_the_portable_one() {
    let truth = Pose2::new(0.41, 0.33, 0.25);
    let (grid, pts) = l_shaped_map(&truth);
    let set = CandidateSet::new(&CandidateConfig::default());
    let centre = Centre { x_m: 0.437, y_m: 0.291, theta_rad: 0.23 };
    let (mut a, mut b) = (vec![0.0; set.len()], vec![0.0; set.len()]);
    score_fine(&view(&grid), &set, 1, &pts, centre, &mut a, None);
    slamcorr_slam::matcher::score_fine_portable(&view(&grid), &set, 1, &pts, centre, &mut b);
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}
