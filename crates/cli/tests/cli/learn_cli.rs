//! End-to-end tests of `slamcorr train` and `slamcorr correct`: a real KITTI run, the
//! determinism of the model file, exit code 2 with a clear message for each bad input, and
//! `correct --spread` (a +dS model of KITTI 00–02 on 08: a spread line per corrected frame, never
//! over an input or the corrected trajectory).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn kitti(rel: &str) -> String {
    crate::pinned_figures::shared_data().join("kitti").join(rel).display().to_string()
}

fn slamcorr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slamcorr")).args(args).output().expect("the slamcorr binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slamcorr-learn-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The `[candidates]` section `slamcorr slam` writes for its default layout (diamond of radius 2,
/// sorted by dy then dx; headings −3.2..3.2° in 0.1° steps; heading-major).
/// A run directory: `trajectory.tum` (a gentle curve) and, if asked, `likelihoods.npy`.
fn run_dir(dir: &Path, frames: usize, likelihoods: bool) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let mut tum = String::new();
    let mut gt = String::new();
    for i in 0..frames {
        let t = i as f64 * 0.1;
        let th: f64 = 0.01 * i as f64;
        let (qz, qw) = (0.5 * th).sin_cos();
        let wobble = if i % 2 == 0 { 0.01 } else { -0.01 };
        tum.push_str(&format!("{t} {} {} 0 0 0 {qz} {qw}\n", i as f64 + wobble, 0.1 * i as f64));
        gt.push_str(&format!("{t} {} {} 0 0 0 {qz} {qw}\n", i as f64, 0.1 * i as f64));
    }
    if likelihoods {
        // A run directory as `slamcorr slam` writes it (slamcorr_io's writer), with a peaked
        // distribution over the paper's 845 candidates at every frame.
        let layout = slamcorr_geom::CandidateLayout::paper();
        let traj = slamcorr_io::parse_trajectory(&tum, Path::new("t.tum"), slamcorr_io::TrajectoryFormat::Tum).unwrap();
        let mut w = slamcorr_io::SlamRunWriter::create(dir, frames, &layout).unwrap();
        for (t, (stamp, pose)) in traj.stamps().iter().zip(traj.poses()).enumerate() {
            let row: Vec<f32> = (0..845).map(|k| if k == t % 845 { 0.5 } else { 0.5 / 844.0 }).collect();
            w.push(*stamp, *pose, None, &row).unwrap();
        }
        w.finish("a test run", &std::collections::BTreeMap::<String, String>::new(), b"").unwrap();
    }
    std::fs::write(dir.join("gt.tum"), gt).unwrap();
    // The trajectory as written above (the writer rounds poses as TUM does): the directory is
    // then assembled by hand, so it goes without the writer's manifest.
    std::fs::write(dir.join("trajectory.tum"), tum).unwrap();
    let _ = std::fs::remove_file(dir.join(slamcorr_io::MANIFEST));
    dir.to_path_buf()
}

/// `slamcorr train --features ds --format kitti` on the SiMpLE estimates of KITTI 03 and 05,
/// seed 3, into `out`, with `extra` arguments.
fn train_ds_03_05(out: &Path, extra: &[&str]) -> Output {
    let (gt3, est3, gt5, est5) =
        (kitti("poses/03.txt"), kitti("simple_online/03.txt"), kitti("poses/05.txt"), kitti("simple_online/05.txt"));
    let mut args = vec![
        "train",
        "--features",
        "ds",
        "--format",
        "kitti",
        "--gt",
        &gt3,
        "--est",
        &est3,
        "--gt",
        &gt5,
        "--est",
        &est5,
    ];
    args.extend_from_slice(&["--out", s(out), "--seed", "3"]);
    args.extend_from_slice(extra);
    slamcorr(&args)
}

#[test]
fn train_and_correct_kitti_and_the_model_is_deterministic() {
    let dir = scratch("kitti");
    let (m1, m2, out) = (dir.join("a.model"), dir.join("b.model"), dir.join("04.txt"));
    for m in [&m1, &m2] {
        let o = train_ds_03_05(m, &[]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&m1).unwrap(), std::fs::read(&m2).unwrap(), "same command, same bytes");
    let o = slamcorr(&[
        "correct",
        "--model",
        s(&m1),
        "--format",
        "kitti",
        "--est",
        &kitti("simple_online/04.txt"),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().count(), 271, "one pose per input pose");
    assert_ne!(text, std::fs::read_to_string(kitti("simple_online/04.txt")).unwrap());
    // the model file is safetensors with our JSON header
    let bytes = std::fs::read(&m1).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header = String::from_utf8_lossy(&bytes[8..8 + n]);
    assert!(header.contains("slamcorr-correction-model") && header.contains("member4_w1"), "{header}");
}

#[test]
fn the_optimiser_options_reach_the_training() {
    let dir = scratch("optim");
    let train = |name: &str, extra: &[&str]| {
        let m = dir.join(name);
        (train_ds_03_05(&m, extra), m)
    };
    let (o, plain) = train("plain.model", &["--epochs", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The defaults are Adam at a cosine step size from 2e-2 then L-BFGS: scikit-learn's constant
    // Adam at 1e-3 alone must give another model.
    let (o, cosine) =
        train("constant.model", &["--epochs", "4", "--optimizer", "adam", "--lr", "1e-3", "--schedule", "constant"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(
        std::fs::read(&plain).unwrap(),
        std::fs::read(&cosine).unwrap(),
        "another step size and schedule, another model"
    );
    let (o, bad) = train("bad.model", &["--lr", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--lr 0"), "{}", stderr(&o));
    assert!(!bad.exists(), "no model written on bad input");
}

#[test]
fn bad_inputs_exit_2_with_a_clear_message() {
    let dir = scratch("bad");
    let run = run_dir(&dir.join("run"), 60, true);
    let bare = run_dir(&dir.join("bare"), 60, false);
    let dsml = dir.join("dsml.model");
    let gt = run.join("gt.tum");
    let o = slamcorr(&[
        "train",
        "--features",
        "dsml",
        "--gt",
        s(&gt),
        "--run",
        s(&run),
        "--gt",
        s(&gt),
        "--run",
        s(&run),
        "--k",
        "4",
        "--hidden",
        "3",
        "--out",
        s(&dsml),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));

    // a model for other features: dsml model on a trajectory without likelihoods
    let out = dir.join("out.tum");
    let o = slamcorr(&["correct", "--model", s(&dsml), "--est", s(&bare.join("trajectory.tum")), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("trained on dsml features"), "{}", stderr(&o));

    // a truncated model file
    let bytes = std::fs::read(&dsml).unwrap();
    let cut = dir.join("cut.model");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = slamcorr(&["correct", "--model", s(&cut), "--run", s(&run), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("cut.model") && stderr(&o).contains("truncated"), "{}", stderr(&o));

    // a run directory without likelihoods
    let o =
        slamcorr(&["train", "--features", "ml", "--gt", s(&gt), "--run", s(&bare), "--out", s(&dir.join("x.model"))]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("likelihoods.npy: missing"), "{}", stderr(&o));
    let o = slamcorr(&["correct", "--model", s(&dsml), "--run", s(&bare), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("likelihoods.npy: missing"), "{}", stderr(&o));

    // fewer frames than n
    let short = run_dir(&dir.join("short"), 3, true);
    let o = slamcorr(&["correct", "--model", s(&dsml), "--run", s(&short), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("3 frames") && stderr(&o).contains("at least 4"), "{}", stderr(&o));
    let o = slamcorr(&[
        "train",
        "--features",
        "ds",
        "--gt",
        s(&short.join("gt.tum")),
        "--est",
        s(&short.join("trajectory.tum")),
        "--out",
        s(&dir.join("y.model")),
    ]);
    // The ds default is n = 7 displacements: 8 frames at least.
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("3 frames") && stderr(&o).contains("at least 8"), "{}", stderr(&o));
    assert!(!out.exists(), "no output written on bad input");
}

#[test]
fn the_paper_layout_is_the_order_the_slam_writes() {
    // learn's built-in layout (bench, defaults) must be what `slamcorr slam` writes by default,
    // or a model built with it would turn, mirror and check the wrong candidates.
    // One type (slamcorr_geom::CandidateLayout) for both: the SLAM's default set equals the paper's.
    let set = slamcorr_slam::candidate_layout(&slamcorr_slam::CandidateConfig::default());
    assert_eq!(set, slamcorr_learn::CandidateLayout::paper());
    assert_eq!(set.order, slamcorr_learn::CandidateOrder::HeadingMajor);
}

/// Poses of a KITTI file (one a line).
fn kitti_poses(rel: &str) -> usize {
    std::fs::read_to_string(kitti(rel)).unwrap().lines().filter(|l| !l.trim().is_empty()).count()
}

/// The +dS model (defaults: n = 7, five members) of KITTI 00–02, trained once for the file's
/// tests; a short Adam run and polish keep it quick, the members still differ.
fn ds_model_00_02() -> &'static Path {
    static MODEL: OnceLock<PathBuf> = OnceLock::new();
    MODEL.get_or_init(|| {
        let m = scratch("spread-model").join("ds.model");
        let mut args = vec!["train".to_string(), "--features".into(), "ds".into(), "--format".into(), "kitti".into()];
        for seq in ["00", "01", "02"] {
            args.extend(["--gt".into(), kitti(&format!("poses/{seq}.txt"))]);
            args.extend(["--est".into(), kitti(&format!("simple_online/{seq}.txt"))]);
        }
        args.extend(["--epochs", "10", "--polish", "20", "--seed", "1", "--out", s(&m)].map(String::from));
        let o = slamcorr(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(o.status.success(), "{}", stderr(&o));
        m
    })
}

fn correct_with_spread(est: &str, out: &Path, spread: &Path) -> Output {
    slamcorr(&[
        "correct",
        "--model",
        s(ds_model_00_02()),
        "--format",
        "kitti",
        "--est",
        est,
        "--out",
        s(out),
        "--spread",
        s(spread),
    ])
}

#[test]
fn kitti_08_spread_has_a_line_per_corrected_frame() {
    let dir = scratch("spread-08");
    let (out, spread) = (dir.join("08.txt"), dir.join("08.spread"));
    let o = correct_with_spread(&kitti("simple_online/08.txt"), &out, &spread);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&spread).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("# stamp_s spread_x_m spread_y_m spread_theta_rad"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect::<Vec<f64>>()).collect();
    // KITTI without a times file: stamps are the frame indices; with n = 7 displacements the
    // first corrected frame is 7, then every frame to the last.
    let frames = kitti_poses("simple_online/08.txt");
    assert_eq!(frames, 4071);
    assert_eq!(rows.len(), frames - 7);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 4);
        assert_eq!(r[0], (i + 7) as f64, "row {i}");
        assert!(r[1] >= 0.0 && r[3] >= 0.0, "row {i}: {r:?}");
        assert_eq!(r[2], 0.0, "a two-output model has no lateral spread (row {i})");
    }
    // The members disagree, and by how much depends on the frame; a spread of a centimetre
    // along track or 0.01 rad in a frame of KITTI's ~1 m would be garbage.
    for col in [1, 3] {
        let v: Vec<f64> = rows.iter().map(|r| r[col]).collect();
        let (min, max) = v.iter().fold((f64::MAX, 0f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(min < max && max > 0.0, "column {col}: spread {min} .. {max}");
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean < 0.01, "column {col}: mean spread {mean}");
    }
    // The corrected trajectory is still written, one pose per input pose.
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), frames);

    // eval --spread: every corrected frame has ground truth, ten quantile bins of the spread.
    let json = dir.join("08.json");
    let eval = |spread: &Path| {
        slamcorr(&[
            "eval",
            "--format",
            "kitti",
            "--gt",
            &kitti("poses/08.txt"),
            "--est",
            &kitti("simple_online/08.txt"),
            "--corrected",
            s(&out),
            "--spread",
            s(spread),
            "--json",
            s(&json),
            "--plot",
            s(&dir.join("plots")),
        ])
    };
    let o = eval(&spread);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let png = std::fs::read(dir.join("plots/spread.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG", "the calibration figure");
    let cal = &v["spread"];
    assert_eq!(cal["frames"], frames - 7);
    for part in ["lin_m", "rot_rad"] {
        let rho = cal[part]["spearman"].as_f64().unwrap();
        assert!((-1.0..=1.0).contains(&rho), "{part}: {rho}");
        let bins = cal[part]["bins"].as_array().unwrap();
        assert_eq!(bins.len(), 10);
        let counts: Vec<u64> = bins.iter().map(|b| b["count"].as_u64().unwrap()).collect();
        assert_eq!(counts.iter().sum::<u64>(), (frames - 7) as u64);
        assert!(counts.iter().all(|&c| c == 406 || c == 407), "{counts:?}");
        let spreads: Vec<f64> = bins.iter().map(|b| b["mean_spread"].as_f64().unwrap()).collect();
        assert!(spreads.windows(2).all(|w| w[0] <= w[1]), "bins of increasing spread: {spreads:?}");
        assert!(stdout.contains(&format!("{rho:+.3}")), "{part} {rho} printed: {stdout}");
    }
    // A spread file that is not the correction's (here one frame short: its first line is
    // stamped 7 where the estimate's last 4063 frames start at 8) is refused, naming both.
    let short = dir.join("short.spread");
    std::fs::write(&short, text.lines().take(frames - 7).collect::<Vec<_>>().join("\n")).unwrap();
    let o = eval(&short);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("frame 1 of the file is stamped 7, but the corrected estimate"), "{}", stderr(&o));
}

#[test]
fn the_spread_file_never_overwrites_an_input_or_the_output() {
    let dir = scratch("spread-refuse");
    let est = dir.join("08.txt");
    std::fs::copy(kitti("simple_online/08.txt"), &est).unwrap();
    let before = std::fs::read(&est).unwrap();
    let out = dir.join("out.txt");
    let o = correct_with_spread(s(&est), &out, &est);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the output is also an input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&est).unwrap(), before);
    let o = correct_with_spread(s(&est), &out, &dir.join(".").join("out.txt"));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--spread and --out name the same file"), "{}", stderr(&o));
    assert!(!out.exists(), "nothing written");
    // An unwritable spread file (its parent is a file): exit 1.
    let o = correct_with_spread(s(&est), &out, &est.join("s.txt"));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
}
