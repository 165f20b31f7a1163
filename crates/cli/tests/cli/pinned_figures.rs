//! The real-data figures that the CLI tests pin (the modules `freiburg_relations` and `experiment_cli`), as
//! the README printed them up to b176b05 (its table "SLAM on the Freiburg benchmark" and its
//! paragraph on the paper-scale study; the README now leaves them to the experiment's report), and
//! the check "this number prints as the pinned figure". Shared by two test binaries, each of which
//! uses a part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// `../shared/data` beside the repository; panics (never skips) when it is missing. Every module
/// of this test binary finds the real data through it.
pub fn shared_data() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    assert!(
        root.join("freiburg").is_dir() && root.join("kitti").is_dir(),
        "real data missing: {} must hold freiburg/ and kitti/ (the repo's ../shared/data, see its README.md)",
        root.display()
    );
    root
}

/// One row of the table "SLAM on the Freiburg benchmark" (README at b176b05).
pub struct FreiburgRow {
    pub log: &'static str,
    pub relations: u64,
    pub trans_mean_m: &'static str,
    pub trans_std_m: &'static str,
    pub rot_mean_deg: &'static str,
    pub rot_std_deg: &'static str,
}

/// The SLAM on the Freiburg benchmark with the default configuration: log, relations, trans |e| m
/// and rot |e| deg (mean ± std). Measured when the motion model gained its second hypothesis
/// (`slam::motion::Prediction::alternative`); before it (README at b176b05): intel 0.069 ± 0.067,
/// aces 0.120 ± 0.413, mit-csail 0.036 ± 0.036, fr079 0.216 ± 0.572 m.
pub const FREIBURG: [FreiburgRow; 4] = [
    FreiburgRow {
        log: "intel",
        relations: 2984,
        trans_mean_m: "0.090",
        trans_std_m: "0.138",
        rot_mean_deg: "0.56",
        rot_std_deg: "0.63",
    },
    FreiburgRow {
        log: "aces",
        relations: 1279,
        trans_mean_m: "0.120",
        trans_std_m: "0.413",
        rot_mean_deg: "0.44",
        rot_std_deg: "0.66",
    },
    FreiburgRow {
        log: "mit-csail",
        relations: 1172,
        trans_mean_m: "0.035",
        trans_std_m: "0.031",
        rot_mean_deg: "0.43",
        rot_std_deg: "0.41",
    },
    FreiburgRow {
        log: "fr079",
        relations: 1685,
        trans_mean_m: "0.058",
        trans_std_m: "0.042",
        rot_mean_deg: "0.60",
        rot_std_deg: "0.62",
    },
];

pub fn freiburg_row(log: &str) -> &'static FreiburgRow {
    FREIBURG.iter().find(|r| r.log == log).unwrap_or_else(|| panic!("no pinned row for {log}"))
}

/// KITTI +dS NRMSE lin / rot (%) on 08, 09, 10 in the experiment's KITTI section, measured at
/// e116dd7 (the default optimiser Adam then L-BFGS; the README at b176b05 printed 57.8 / 81.2,
/// 47.0 / 79.3, 46.5 / 78.6 with scikit-learn's Adam).
pub const KITTI_DS_NRMSE_PCT: [(&str, &str, &str); 3] =
    [("08", "57.9", "80.8"), ("09", "46.7", "78.2"), ("10", "46.7", "76.8")];

/// The KITTI target (BENCHMARKS.md "learn" at b176b05; `learn/tests/kitti_acceptance.rs`): +dS's
/// KITTI t_err and r_err at most this times the raw ones.
pub const KITTI_SEGMENT_RATIO_MAX: f64 = 1.02;

/// `value` printed with as many decimals as `printed` has gives `printed` (so
/// |value − printed| ≤ half a unit of its last digit).
#[track_caller]
pub fn assert_prints_as(value: f64, printed: &str, what: &str) {
    let decimals = printed.split_once('.').map_or(0, |(_, d)| d.len());
    let got = format!("{value:.decimals$}");
    assert_eq!(got, printed, "{what}: {value:.6}, which prints as {got}; pinned: {printed} (README at b176b05)");
}

/// The relation count and the mean ± std of the absolute errors against a pinned row.
#[track_caller]
pub fn assert_relations_match(row: &FreiburgRow, count: u64, trans_m: (f64, f64), rot_deg: (f64, f64)) {
    let log = row.log;
    assert_eq!(count, row.relations, "{log}: relations scored");
    assert_prints_as(trans_m.0, row.trans_mean_m, &format!("{log} trans |e| mean (m)"));
    assert_prints_as(trans_m.1, row.trans_std_m, &format!("{log} trans |e| std (m)"));
    assert_prints_as(rot_deg.0, row.rot_mean_deg, &format!("{log} rot |e| mean (deg)"));
    assert_prints_as(rot_deg.1, row.rot_std_deg, &format!("{log} rot |e| std (deg)"));
}
