//! Killed commands leave complete outputs or none. `slam`, `simulate`, `convert` and `experiment
//! --scale tiny` are SIGKILLed at fixed delays and at the moment a late file appears in the
//! directory they are writing; each output must then be absent, the previous complete one (a
//! first run with other settings, so that old and new differ), the new complete one (the
//! command had finished), or refused by its reader (exit 2, "incomplete"); and the next full run
//! must leave no temporary file or directory behind. Each test prints the state of every kill.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn shared_data(rel: &str) -> PathBuf {
    crate::pinned_figures::shared_data().join(rel)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slamcorr-kill-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn slamcorr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slamcorr")).args(args).output().unwrap()
}

fn ok(args: &[&str]) {
    let o = slamcorr(args);
    assert!(o.status.success(), "slamcorr {args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// When to kill.
enum At {
    Ms(u64),
    /// When this file (relative to the directory the command is writing, `.NAME.tmp-PID` beside
    /// `out`) exists.
    Staged(&'static str),
    /// When this path exists.
    Exists(PathBuf),
}

impl std::fmt::Display for At {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            At::Ms(ms) => write!(f, "{ms} ms"),
            At::Staged(name) => write!(f, "{name} staged"),
            At::Exists(p) => write!(f, "{} appears", p.file_name().unwrap().to_string_lossy()),
        }
    }
}

/// Runs `args` and SIGKILLs it at `at` (polling every millisecond); true when it was killed,
/// false when it had finished first (successfully).
fn run_and_kill(args: &[&str], out: &Path, at: &At) -> bool {
    let mut child = Command::new(env!("CARGO_BIN_EXE_slamcorr"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let staging = out.with_file_name(format!(".{}.tmp-{}", out.file_name().unwrap().to_string_lossy(), child.id()));
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "slamcorr {args:?} failed before the kill at {at}");
            return false;
        }
        let now = match at {
            At::Ms(ms) => started.elapsed() >= Duration::from_millis(*ms),
            At::Staged(name) => staging.join(name).exists(),
            At::Exists(p) => p.exists(),
        };
        if now {
            // SIGKILL. A child that exited 0 between the check and the signal was not killed: it
            // finished (a loaded machine can let it commit in that window) and must have left the
            // new output.
            child.kill().unwrap();
            return !child.wait().unwrap().success();
        }
        assert!(started.elapsed() < Duration::from_secs(60), "slamcorr {args:?}: {at} never came");
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Every file under `dir` with its bytes, but for `memory.csv` (resident memory differs from run
/// to run) and the manifest (which lists its size); None when `dir` does not exist.
fn snapshot(dir: &Path) -> Option<BTreeMap<PathBuf, Vec<u8>>> {
    fn walk(root: &Path, dir: &Path, into: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, into);
            } else if !p.ends_with("memory.csv") && !p.ends_with("manifest.toml") {
                into.insert(p.strip_prefix(root).unwrap().to_path_buf(), std::fs::read(&p).unwrap());
            }
        }
    }
    dir.is_dir().then(|| {
        let mut m = BTreeMap::new();
        walk(dir, dir, &mut m);
        m
    })
}

/// Our temporaries under `dir` (any depth): `.NAME.PID.tmp`, `.NAME.tmp-PID`, `.NAME.old-PID`.
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with('.') && (name.ends_with(".tmp") || name.contains(".tmp-") || name.contains(".old-")) {
            found.push(p);
        } else if p.is_dir() {
            found.extend(temporaries(&p));
        }
    }
    found
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum State {
    Absent,
    Previous,
    New,
    Refused,
}

/// What a kill left at `out`: compared with the previous and the new complete outputs, else
/// put to `reader` (which must exit 2 saying the output is incomplete).
fn state(
    out: &Path,
    previous: &Option<BTreeMap<PathBuf, Vec<u8>>>,
    new: &BTreeMap<PathBuf, Vec<u8>>,
    reader: &dyn Fn() -> Output,
) -> State {
    let now = snapshot(out);
    if now.is_none() {
        return State::Absent;
    }
    let complete = || slamcorr_io::check_manifest(out).is_ok_and(|checked| checked);
    if &now == previous {
        assert!(complete(), "{}: the previous output no longer matches its manifest", out.display());
        return State::Previous;
    }
    if now.as_ref() == Some(new) {
        assert!(complete(), "{}: the new output does not match its manifest", out.display());
        return State::New;
    }
    let o = reader();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "a mixed or partial {} was accepted: {stderr}", out.display());
    assert!(stderr.contains("incomplete"), "{}: {stderr}", out.display());
    State::Refused
}

/// Kills `args` at each of `points` with the output at `out` (after `previous_args`, if any, made
/// the previous complete output; `new` is a complete output of `args`), checks each state, and
/// that a full run afterwards leaves the new output and no temporary in `parent`.
fn kill_points(
    what: &str,
    args: &[&str],
    previous_args: Option<&[&str]>,
    out: &Path,
    points: &[At],
    reader: &dyn Fn() -> Output,
) -> Vec<(String, State)> {
    let parent = out.parent().unwrap();
    // The new output, for comparison (the same command gives the same bytes).
    let _ = std::fs::remove_dir_all(out);
    ok(args);
    let new = snapshot(out).unwrap();
    let mut states = Vec::new();
    for at in points {
        let _ = std::fs::remove_dir_all(out);
        if let Some(p) = previous_args {
            ok(p);
        }
        let previous = snapshot(out);
        assert_ne!(previous.as_ref(), Some(&new), "{what}: the previous output must differ from the new one");
        let killed = run_and_kill(args, out, at);
        let st = state(out, &previous, &new, reader);
        if killed {
            // Refused would be allowed too, but the design promises better: the previous output
            // stays until the rename (absent only for a kill between the two renames).
            assert!(matches!(st, State::Previous | State::Absent), "{what}: killed at {at}, left {st:?}");
        } else {
            assert_eq!(st, State::New, "{what}: finished before the kill at {at} but left {st:?}");
        }
        states.push((format!("{at}{}", if killed { "" } else { " (had finished)" }), st));
        // The next full run replaces whatever was left and leaves no temporary.
        ok(args);
        assert_eq!(snapshot(out).as_ref(), Some(&new), "{what}: the run after the kill at {at}");
        let left = temporaries(parent);
        assert!(left.is_empty(), "{what}: temporaries after the run that followed the kill at {at}: {left:?}");
    }
    println!("{what}: {states:?}");
    states
}

/// A small simulated track (about 80 scans of 4000 beams at 80 m).
fn track(dir: &Path, length_m: &str) -> PathBuf {
    let t = dir.join(format!("track-{length_m}"));
    ok(&["simulate", "--world", "city", "--length-m", length_m, "--seed", "3", "--out", s(&t)]);
    t
}

#[test]
fn a_killed_slam_leaves_the_previous_run_or_none() {
    let dir = scratch("slam");
    let t = track(&dir, "80");
    let out = dir.join("run");
    let full = ["slam", "--quiet", "--track", s(&t), "--out", s(&out)];
    let previous = ["slam", "--quiet", "--track", s(&t), "--out", s(&out), "--max-scans", "20"];
    let gt = t.join("groundtruth.tum");
    let model = dir.join("m.model");
    let reader = || slamcorr(&["train", "--features", "ds", "--gt", s(&gt), "--run", s(&out), "--out", s(&model)]);
    let points = [
        At::Ms(50),
        At::Ms(200),
        At::Ms(800),
        At::Staged("likelihoods.npy"),
        At::Staged("trajectory.tum"),
        At::Staged("slam.toml"),
        At::Staged("map.png"),
    ];
    let states = kill_points("slam", &full, Some(&previous), &out, &points, &reader);
    assert!(states.iter().filter(|(at, _)| !at.contains("finished")).count() >= 5, "{states:?}");
    // With --spill-tiles the tiles live in the directory being written and go with it.
    let spill = [&full[..], &["--spill-tiles"]].concat();
    kill_points("slam --spill-tiles", &spill, Some(&previous), &out, &[At::Staged(".tiles")], &reader);
    // A temporary directory is not a run.
    let _ = std::fs::remove_dir_all(&out);
    let probe = [&full[..], &["--spill-tiles"]].concat();
    assert!(run_and_kill(&probe, &out, &At::Staged("likelihoods.npy")));
    let staged = temporaries(&dir);
    assert_eq!(staged.len(), 1, "{staged:?}");
    let o = slamcorr(&["train", "--features", "ds", "--gt", s(&gt), "--run", s(&staged[0]), "--out", s(&model)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(2) && stderr.contains("incomplete"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_killed_simulate_or_convert_leaves_the_previous_track_or_none() {
    let dir = scratch("track");
    let out = dir.join("track");
    let probe = dir.join("probe");
    let reader = || slamcorr(&["slam", "--quiet", "--track", s(&out), "--out", s(&probe), "--max-scans", "2"]);
    let sim = |m: &'static str| ["simulate", "--world", "city", "--length-m", m, "--seed", "3", "--out", s(&out)];
    let points = [At::Ms(50), At::Ms(200), At::Ms(800), At::Staged("scans.npy"), At::Staged("world.png")];
    kill_points("simulate", &sim("150"), Some(&sim("40")), &out, &points, &reader);

    let bag = shared_data("freiburg/bags/mit-csail.orig.bag");
    let conv = |sensor: &'static str| ["convert", "--in", s(&bag), "--out", s(&out), "--sensor", sensor];
    let points = [At::Ms(50), At::Ms(200), At::Staged("scans.npy"), At::Staged("odometry.tum")];
    kill_points("convert", &conv("lms"), Some(&conv("sick")), &out, &points, &reader);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_killed_experiment_is_refused_by_report_until_a_run_completes() {
    let dir = scratch("experiment");
    let out = dir.join("results");
    let missing_data = dir.join("no-data"); // the real-data sections are skipped: the protocol alone
    let exp = ["experiment", "--scale", "tiny", "--jobs", "2", "--data", s(&missing_data), "--out", s(&out)];
    let report = || slamcorr(&["report", s(&out)]);
    let refused = |at: &str| {
        let o = report();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.code() == Some(2) && stderr.contains("incomplete"), "report after the kill at {at}: {stderr}");
    };
    // From nothing: every kill leaves a directory that report refuses; each run goes further
    // (its finished stages are cached).
    let mut log = Vec::new();
    for at in [
        At::Ms(50),
        At::Ms(200),
        At::Ms(800),
        At::Exists(out.join("slam")),
        At::Exists(out.join("models")),
        At::Exists(out.join("corrected")),
    ] {
        let killed = run_and_kill(&exp, &out, &at);
        assert!(killed, "the experiment finished before {at}");
        refused(&at.to_string());
        log.push(at.to_string());
    }
    ok(&exp);
    let complete = snapshot(&out).unwrap();
    assert_eq!(report().status.code(), Some(0));
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    // A forced rerun killed late: refused again; the next run completes it with the same results.
    let force = [&exp[..], &["--force"]].concat();
    for at in [At::Ms(300), At::Ms(1500), At::Ms(4000)] {
        if run_and_kill(&force, &out, &at) {
            refused(&at.to_string());
            log.push(format!("--force {at}"));
        }
        ok(&exp);
        assert_eq!(report().status.code(), Some(0), "report after the run that followed the kill at {at}");
        let left = temporaries(&dir);
        assert!(left.is_empty(), "after the kill at {at}: {left:?}");
    }
    // The same numbers as the run that was never killed.
    let tracks = |m: &BTreeMap<PathBuf, Vec<u8>>| -> serde_json::Value {
        serde_json::from_slice::<serde_json::Value>(&m[Path::new("results.json")]).unwrap()["tracks"].clone()
    };
    assert_eq!(tracks(&snapshot(&out).unwrap()), tracks(&complete));
    println!("experiment: killed at {log:?}, each refused by report; complete after the next full run");
    std::fs::remove_dir_all(&dir).unwrap();
}
