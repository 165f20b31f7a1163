//! A corpus of malformed inputs run through every command (info, convert, slam, train, correct,
//! eval, simulate, report). Each case asserts: exit code 2 (1 for an unwritable output), no
//! panic, a message naming the bad file (and its line or byte where there is one), and every
//! input's bytes unchanged. The inputs are generated here from small valid fixtures (written by
//! this test, then turned into a track, a SLAM run and models by the binary itself), from the
//! files under `tests/corpus/`, and from the real mit-csail bag mutated in memory.
//!
//! A mutated track, run or experiment directory gets a `manifest.toml` that matches its files, so
//! that what refuses it is the reader of the bad file; the `stale` cases keep the manifest it was
//! written with (or break the manifest itself) and expect the directory called incomplete.

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_slamcorr");
const TIMEOUT: Duration = Duration::from_secs(10);

struct Case {
    name: String,
    args: Vec<OsString>,
    /// Files and directories that must keep their bytes.
    inputs: Vec<PathBuf>,
    code: i32,
    /// Substrings stderr must contain: the bad file, and its line or byte where there is one.
    expect: Vec<String>,
}

/// A file of a directory and its new bytes (None: removed).
type Edit<'a> = (&'a str, Option<Vec<u8>>);

struct Corpus {
    dir: PathBuf,
    cases: Vec<Case>,
    n: usize,
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

impl Corpus {
    /// A new file of the corpus with these bytes.
    fn file(&mut self, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
        self.n += 1;
        let d = self.dir.join(format!("c{:04}", self.n));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    /// A copy of directory `src` with `edits` applied (None removes the file), its
    /// `manifest.toml` rewritten to match them: a directory whose files agree with its manifest,
    /// so that what refuses it is the reader of the edited file.
    fn dir_with(&mut self, src: &Path, edits: &[Edit]) -> PathBuf {
        let d = self.dir_stale(src, edits);
        write_manifest(&d);
        d
    }

    /// A copy of directory `src` with `edits` applied and `src`'s `manifest.toml` kept as it was
    /// (unless an edit is to it): a directory changed after it was written.
    fn dir_stale(&mut self, src: &Path, edits: &[Edit]) -> PathBuf {
        self.n += 1;
        let d = self.dir.join(format!("c{:04}", self.n)).join(src.file_name().unwrap());
        std::fs::create_dir_all(&d).unwrap();
        for e in std::fs::read_dir(src).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_file() {
                std::fs::copy(e.path(), d.join(e.file_name())).unwrap();
            }
        }
        for (name, bytes) in edits {
            match bytes {
                Some(b) => std::fs::write(d.join(name), b).unwrap(),
                None => std::fs::remove_file(d.join(name)).unwrap(),
            }
        }
        d
    }

    /// An output path in a fresh directory.
    fn out(&mut self, name: &str) -> PathBuf {
        self.n += 1;
        let d = self.dir.join(format!("o{:04}", self.n));
        std::fs::create_dir_all(&d).unwrap();
        d.join(name)
    }

    fn case(&mut self, name: impl Into<String>, args: &[&dyn AsArg], inputs: &[&Path], code: i32, expect: &[&str]) {
        self.cases.push(Case {
            name: name.into(),
            args: args.iter().map(|a| a.os()).collect(),
            inputs: inputs.iter().map(|p| p.to_path_buf()).collect(),
            code,
            expect: expect.iter().map(|e| e.to_string()).collect(),
        });
    }
}

trait AsArg {
    fn os(&self) -> OsString;
}
impl AsArg for str {
    fn os(&self) -> OsString {
        self.into()
    }
}
impl AsArg for &str {
    fn os(&self) -> OsString {
        (*self).into()
    }
}
impl AsArg for PathBuf {
    fn os(&self) -> OsString {
        self.clone().into()
    }
}
impl AsArg for &Path {
    fn os(&self) -> OsString {
        self.as_os_str().to_owned()
    }
}
impl AsArg for String {
    fn os(&self) -> OsString {
        self.into()
    }
}

/// Every file under `p` (or `p` itself) with its bytes.
fn snapshot(p: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    if p.is_dir() {
        for e in std::fs::read_dir(p).unwrap() {
            out.extend(snapshot(&e.unwrap().path()));
        }
    } else if let Ok(b) = std::fs::read(p) {
        out.insert(p.to_path_buf(), b);
    }
    out
}

/// Writes `dir/manifest.toml` by hand (format of docs/design.md §8): every other file of `dir`
/// and its size.
fn write_manifest(dir: &Path) {
    let mut files: Vec<(String, u64)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file() && e.file_name() != "manifest.toml")
        .map(|e| (e.file_name().to_string_lossy().into_owned(), e.metadata().unwrap().len()))
        .collect();
    files.sort();
    let mut text = String::from("format = \"slamcorr-manifest\"\nversion = 1\n\n[files]\n");
    for (name, size) in files {
        text.push_str(&format!("\"{name}\" = {size}\n"));
    }
    std::fs::write(dir.join("manifest.toml"), text).unwrap();
}

/// Runs a case; returns the failure, if any.
fn run(case: &Case) -> Option<String> {
    let before: Vec<_> = case.inputs.iter().map(|p| snapshot(p)).collect();
    let mut child = Command::new(BIN)
        .args(&case.args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stderr, &mut s).ok();
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break Some(st);
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let err = reader.join().unwrap();
    let what = format!("{} ({:?})", case.name, case.args);
    let Some(status) = status else { return Some(format!("{what}: no exit within {TIMEOUT:?}")) };
    let mut problems = Vec::new();
    if status.code() != Some(case.code) {
        problems.push(format!("exit {:?}, expected {}", status.code(), case.code));
    }
    if err.contains("panicked") {
        problems.push("panicked".into());
    }
    // A cause printed twice ("RPE: RPE: ...", "X: msg: msg"): every part of the message once.
    let parts: Vec<&str> = err.lines().next().unwrap_or("").split(": ").filter(|p| p.len() > 12).collect();
    if let Some(p) = parts.iter().enumerate().find(|(i, p)| parts[..*i].contains(p)).map(|(_, p)| p) {
        problems.push(format!("message repeats {p:?}"));
    }
    for e in &case.expect {
        if !err.contains(e.as_str()) {
            problems.push(format!("message lacks {e:?}"));
        }
    }
    for (p, b) in case.inputs.iter().zip(&before) {
        if snapshot(p) != *b {
            problems.push(format!("input {} changed", p.display()));
        }
    }
    (!problems.is_empty()).then(|| format!("{what}: {}; stderr: {}", problems.join(", "), err.trim()))
}

// ---- valid fixtures -----------------------------------------------------------------------

const FRAMES: usize = 60;

fn pose(i: usize) -> (f64, f64, f64, f64) {
    let t = 100.0 + 0.2 * i as f64;
    let th = 0.3 * (i as f64 / 15.0).sin();
    (t, 0.2 * i as f64, 0.5 * (i as f64 / 10.0).sin(), th)
}

fn tum(n: usize) -> String {
    (0..n)
        .map(|i| {
            let (t, x, y, th) = pose(i);
            format!("{t} {x} {y} 0 0 0 {} {}\n", (th / 2.0).sin(), (th / 2.0).cos())
        })
        .collect()
}

fn kitti(n: usize) -> String {
    (0..n)
        .map(|i| {
            let (_, x, y, th) = pose(i);
            let (s, c) = th.sin_cos();
            format!("{c} 0 {} {} 0 1 0 0 {s} 0 {c} {x}\n", -s, -y)
        })
        .collect()
}

fn csv(n: usize) -> String {
    let mut out = String::from("t,x,y,theta\n");
    for i in 0..n {
        let (t, x, y, th) = pose(i);
        out.push_str(&format!("{t},{x},{y},{th}\n"));
    }
    out
}

/// A FLASER line of 180 beams in a 6 m × 4 m box seen from pose i.
fn flaser(i: usize) -> String {
    let (t, x, y, th) = pose(i);
    let mut ranges = Vec::new();
    for k in 0..180 {
        let a = th - std::f64::consts::FRAC_PI_2 + (k as f64).to_radians();
        let (s, c) = a.sin_cos();
        let mut r = f64::INFINITY;
        for (wall, dir, pos) in [(20.0, c, x), (-2.0, c, x), (3.0, s, y), (-3.0, s, y)] {
            let d = (wall - pos) / dir;
            if d > 0.0 {
                r = r.min(d);
            }
        }
        ranges.push(format!("{:.3}", r.min(50.0)));
    }
    format!("FLASER 180 {} {x} {y} {th} {x} {y} {th} {t} host {t}\n", ranges.join(" "))
}

fn carmen(n: usize) -> String {
    let mut out = String::from("# a small CARMEN log\nPARAM robot_name test 0 host 0\n");
    for i in 0..n {
        out.push_str(&flaser(i));
    }
    out
}

fn slamcorr(args: &[&dyn AsArg]) {
    let out = Command::new(BIN).args(args.iter().map(|a| a.os())).output().unwrap();
    assert!(
        out.status.success(),
        "setup {:?}: {}",
        args.iter().map(|a| a.os()).collect::<Vec<_>>(),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn mit_bag() -> Vec<u8> {
    let p = crate::pinned_figures::shared_data().join("freiburg/bags/mit-csail.orig.bag");
    assert!(p.is_file(), "shared data missing: {}", p.display());
    std::fs::read(p).unwrap()
}

/// 64-bit FNV-1a, as documented for the model file's checksum (written here independently).
fn fnv1a64(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for p in parts {
        for &b in *p {
            h = (h ^ b as u64).wrapping_mul(0x100000001b3);
        }
    }
    h
}

/// The safetensors layout of a model file: header JSON and, per tensor, (dtype, absolute data range).
fn tensors(bytes: &[u8]) -> (serde_json::Value, BTreeMap<String, (String, usize, usize)>) {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let h: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let mut out = BTreeMap::new();
    for (k, v) in h.as_object().unwrap() {
        if k == "__metadata__" {
            continue;
        }
        let o = &v["data_offsets"];
        let (a, b) = (o[0].as_u64().unwrap() as usize, o[1].as_u64().unwrap() as usize);
        out.insert(k.clone(), (v["dtype"].as_str().unwrap().to_string(), 8 + n + a, 8 + n + b));
    }
    (h, out)
}

/// `bytes` with one f32 of tensor `name` set to `value` and the checksum recomputed, so that
/// only the finiteness check can refuse it.
fn with_weight(bytes: &[u8], name: &str, value: f32) -> Vec<u8> {
    let (h, t) = tensors(bytes);
    let mut b = bytes.to_vec();
    let (_, a, _) = t[name];
    b[a..a + 4].copy_from_slice(&value.to_le_bytes());
    let json = h["__metadata__"]["slamcorr"].as_str().unwrap().to_string();
    let mut parts: Vec<&[u8]> = vec![json.as_bytes()];
    for (k, (_, a, e)) in &t {
        if k != "checksum" {
            parts.push(&b[*a..*e]);
        }
    }
    let sum = fnv1a64(&parts);
    let (_, ca, _) = t["checksum"];
    b[ca..ca + 8].copy_from_slice(&sum.to_le_bytes());
    b
}

fn replace_line(text: &str, line: usize, new: &str) -> String {
    text.lines().enumerate().map(|(i, l)| if i + 1 == line { format!("{new}\n") } else { format!("{l}\n") }).collect()
}

#[test]
fn malformed_inputs_exit_2_naming_the_file_and_keep_every_input() {
    let dir = std::env::temp_dir().join(format!("slamcorr-corpus-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut c = Corpus { dir: dir.clone(), cases: Vec::new(), n: 0 };

    // Valid fixtures, and a track, a SLAM run and two models made from them by the binary.
    let good = dir.join("good");
    std::fs::create_dir_all(&good).unwrap();
    let gt_tum = good.join("gt.tum");
    std::fs::write(&gt_tum, tum(FRAMES)).unwrap();
    let gt_kitti = good.join("gt.txt");
    std::fs::write(&gt_kitti, kitti(FRAMES)).unwrap();
    let gt_csv = good.join("gt.csv");
    std::fs::write(&gt_csv, csv(FRAMES)).unwrap();
    let log = good.join("good.log");
    std::fs::write(&log, carmen(FRAMES)).unwrap();
    let track = good.join("track");
    slamcorr(&[&"convert", &"--in", &log, &"--out", &track]);
    let run_dir = good.join("run");
    slamcorr(&[&"slam", &"--track", &track, &"--out", &run_dir, &"--quiet"]);
    let est = run_dir.join("trajectory.tum");
    let quick: [&dyn AsArg; 6] = [&"--epochs", &"3", &"--polish", &"2", &"--members", &"1"];
    let ds_model = good.join("ds.model");
    let mut train_args: Vec<&dyn AsArg> = vec![&"train", &"--features", &"ds", &"--gt", &gt_tum, &"--est", &est];
    train_args.extend_from_slice(&quick);
    train_args.extend_from_slice(&[&"--out", &ds_model]);
    slamcorr(&train_args);
    let dsml_model = good.join("dsml.model");
    let mut train_args: Vec<&dyn AsArg> =
        vec![&"train", &"--features", &"dsml", &"--gt", &gt_tum, &"--run", &run_dir, &"--k", &"2"];
    train_args.extend_from_slice(&quick);
    train_args.extend_from_slice(&[&"--out", &dsml_model]);
    slamcorr(&train_args);

    trajectories(&mut c, &gt_tum, &gt_kitti, &est, &ds_model);
    laser_logs(&mut c, &log);
    bags(&mut c);
    track_dirs(&mut c, &track);
    runs(&mut c, &run_dir, &gt_tum, &dsml_model);
    models(&mut c, &ds_model, &dsml_model, &est);
    arguments(&mut c, &gt_tum, &est, &ds_model, &log, &track);
    committed(&mut c, &gt_tum);
    let _ = gt_csv;

    // Run the cases on 3 threads.
    let cases = c.cases;
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let start = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..3 {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = cases.get(i) else { break };
                if let Some(f) = run(case) {
                    failures.lock().unwrap().push(f);
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    println!("corpus: {} cases in {:.1} s, {} failed", cases.len(), start.elapsed().as_secs_f64(), failures.len());
    assert!(cases.len() >= 300, "only {} cases", cases.len());
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// TUM, KITTI, CSV and times files, each bad line through convert, eval, correct and train.
fn trajectories(c: &mut Corpus, gt_tum: &Path, gt_kitti: &Path, est: &Path, model: &Path) {
    let good_tum = tum(10);
    let q = "0 0 0 1";
    // (name, text, line the message names; 0: none)
    let mut bad_tum: Vec<(&str, String, usize)> = vec![
        ("empty", String::new(), 0),
        ("comments-only", "# t x y z qx qy qz qw\n\n# nothing\n".into(), 0),
        ("nan-x", replace_line(&good_tum, 3, &format!("100.4 NaN 0 0 {q}")), 3),
        ("inf-y", replace_line(&good_tum, 3, &format!("100.4 0 inf 0 {q}")), 3),
        ("huge-x", replace_line(&good_tum, 3, &format!("100.4 1e308 0 0 {q}")), 3),
        ("beyond-1e7", replace_line(&good_tum, 3, &format!("100.4 2e7 0 0 {q}")), 3),
        ("huge-z", replace_line(&good_tum, 3, &format!("100.4 0 0 1e300 {q}")), 3),
        ("huge-t", replace_line(&good_tum, 10, &format!("1e300 0 0 0 {q}")), 10),
        ("text", replace_line(&good_tum, 2, "hello world"), 2),
        ("7-fields", replace_line(&good_tum, 2, "100.2 0 0 0 0 0 1"), 2),
        ("9-fields", replace_line(&good_tum, 2, "100.2 0 0 0 0 0 0 1 5"), 2),
        ("zero-quaternion", replace_line(&good_tum, 4, "100.6 1 1 0 0 0 0 0"), 4),
        ("non-unit-quaternion", replace_line(&good_tum, 4, "100.6 1 1 0 0 0 0 2"), 4),
        ("duplicate-stamp", replace_line(&good_tum, 3, &format!("100.2 0 0 0 {q}")), 3),
        ("backward-stamp", replace_line(&good_tum, 3, &format!("99 0 0 0 {q}")), 3),
        ("comma-separated", replace_line(&good_tum, 5, "100.8,0,0,0,0,0,0,1"), 5),
        ("hex-number", replace_line(&good_tum, 5, "100.8 0x10 0 0 0 0 0 1"), 5),
        ("bom-then-garbage", format!("\u{feff}garbage\n{good_tum}"), 1),
        ("readme", "# slamcorr\n\nPredict and correct the errors of a 2D SLAM.\n".into(), 3),
    ];
    let mut invalid_utf8 = good_tum.clone().into_bytes();
    invalid_utf8.extend_from_slice(b"100.9 \xff\xfe 0 0 0 0 0 1\n");
    let bad_kitti: Vec<(&str, String, usize)> = vec![
        ("empty", String::new(), 0),
        ("zero-rotation", replace_line(&kitti(10), 2, "0 0 0 1 0 0 0 2 0 0 0 3"), 2),
        ("scaled-rotation", replace_line(&kitti(10), 2, "2 0 0 1 0 2 0 2 0 0 2 3"), 2),
        ("reflection", replace_line(&kitti(10), 2, "1 0 0 1 0 1 0 2 0 0 -1 3"), 2),
        ("huge-t", replace_line(&kitti(10), 3, "1 0 0 1e308 0 1 0 2 0 0 1 3"), 3),
        ("nan", replace_line(&kitti(10), 3, "1 0 0 NaN 0 1 0 2 0 0 1 3"), 3),
        ("11-fields", replace_line(&kitti(10), 3, "1 0 0 0 0 1 0 2 0 0 1"), 3),
        ("tum-line", replace_line(&kitti(10), 3, "1 0 0 0 0 0 0 1"), 3),
    ];
    let bad_csv: Vec<(&str, String, usize)> = vec![
        ("header-only", "t,x,y,theta\n".into(), 0),
        ("huge", replace_line(&csv(10), 3, "100.4,1e308,0,0"), 3),
        ("huge-theta", replace_line(&csv(10), 3, "100.4,0,0,1e300"), 3),
        ("nan-theta", replace_line(&csv(10), 3, "100.4,0,0,nan"), 3),
        ("3-fields", replace_line(&csv(10), 3, "100.4,0,0"), 3),
        ("backward", replace_line(&csv(10), 4, "1,0,0,0"), 4),
        ("semicolons", replace_line(&csv(10), 4, "100.6;0;0;0"), 4),
    ];
    let mut files: Vec<(String, PathBuf, usize)> = Vec::new();
    for (name, text, line) in bad_tum.drain(..) {
        files.push((format!("tum {name}"), c.file("bad.tum", text), line));
    }
    files.push(("tum invalid-utf8".into(), c.file("bad.tum", &invalid_utf8), 11));
    for (name, text, line) in bad_kitti {
        files.push((format!("kitti {name}"), c.file("bad.txt", text), line));
    }
    for (name, text, line) in bad_csv {
        files.push((format!("csv {name}"), c.file("bad.csv", text), line));
    }
    for (name, bad, line) in &files {
        let b = s(bad);
        let at = if *line > 0 { format!("{b}:{line}:") } else { format!("{b}: ") };
        let out = c.out("out.tum");
        c.case(format!("convert {name}"), &[&"convert", &"--in", bad, &"--out", &out], &[bad], 2, &[&at]);
        let gt = if bad.extension().unwrap() == "txt" { gt_kitti } else { gt_tum };
        let fmt: &str = if bad.extension().unwrap() == "txt" { "kitti" } else { "tum" };
        let _ = fmt;
        c.case(format!("eval --gt {name}"), &[&"eval", &"--gt", bad, &"--est", &gt], &[bad, gt], 2, &[&at]);
        c.case(format!("eval --est {name}"), &[&"eval", &"--gt", &gt, &"--est", bad], &[bad, gt], 2, &[&at]);
        let out = c.out("corrected.tum");
        c.case(
            format!("correct --est {name}"),
            &[&"correct", &"--model", &model, &"--est", bad, &"--out", &out],
            &[bad, model],
            2,
            &[&at],
        );
        let out = c.out("m.model");
        c.case(
            format!("train --gt {name}"),
            &[&"train", &"--features", &"ds", &"--gt", bad, &"--est", &est, &"--out", &out],
            &[bad, est],
            2,
            &[&at],
        );
    }
    // Times files (KITTI): convert --times and eval --times.
    let times: Vec<(&str, String, usize)> = vec![
        ("empty", String::new(), 0),
        ("nan", "0\n0.1\nnan\n".into(), 3),
        ("huge", "0\n0.1\n1e300\n".into(), 3),
        ("backward", "0\n0.1\n0.05\n".into(), 3),
        ("two-columns", "0 1\n".into(), 1),
        ("too-few", "0\n0.1\n".into(), 0),
    ];
    for (name, text, line) in times {
        let bad = c.file("times.txt", text);
        let b = s(&bad);
        let at = if line > 0 { format!("{b}:{line}:") } else { format!("{b}: ") };
        let out = c.out("out.tum");
        c.case(
            format!("convert --times {name}"),
            &[&"convert", &"--in", &gt_kitti, &"--times", &bad, &"--out", &out],
            &[&bad, gt_kitti],
            2,
            &[&at],
        );
        c.case(
            format!("eval --times {name}"),
            &[&"eval", &"--gt", &gt_kitti, &"--est", &gt_kitti, &"--times", &bad],
            &[&bad, gt_kitti],
            2,
            &[&at],
        );
    }
    // Relations files.
    let relations: Vec<(&str, String, usize)> = vec![
        ("empty", String::new(), 0),
        ("nan", "100 100.2 0.2 0 0 0 0 nan\n".into(), 1),
        ("huge", "100 100.2 1e300 0 0 0 0 0\n".into(), 1),
        ("7-fields", "100 100.2 0.2 0 0 0 0\n".into(), 1),
        ("text", "relations of the intel log\n".into(), 1),
        ("no-match", "5 6 0.2 0 0 0 0 0\n".into(), 0),
    ];
    for (name, text, line) in relations {
        let bad = c.file("bad.relations", text);
        let b = s(&bad);
        let at = if line > 0 { format!("{b}:{line}:") } else { b.clone() };
        c.case(
            format!("eval --relations {name}"),
            &[&"eval", &"--est", &gt_tum, &"--relations", &bad],
            &[&bad, gt_tum],
            2,
            &[&at],
        );
    }
    // Degenerate alignment: every position the same.
    let still: String = (0..10).map(|i| format!("{} 1 1 0 0 0 0 1\n", 100.0 + 0.2 * i as f64)).collect();
    let still = c.file("still.tum", still);
    c.case(
        "eval --align se2 degenerate",
        &[&"eval", &"--gt", &still, &"--est", &gt_tum, &"--align", &"se2"],
        &[&still, gt_tum],
        2,
        &[&s(&still), "alignment"],
    );
    // Unwritable outputs: exit 1, inputs kept.
    let blocker = c.file("not-a-dir", "x");
    let out = blocker.join("out.tum");
    c.case("convert unwritable", &[&"convert", &"--in", &gt_tum, &"--out", &out], &[gt_tum], 1, &[&s(&out)]);
    let out = blocker.join("eval.json");
    c.case(
        "eval --json unwritable",
        &[&"eval", &"--gt", &gt_tum, &"--est", &gt_tum, &"--json", &out],
        &[gt_tum],
        1,
        &[&s(&out)],
    );
    let out = blocker.join("c.tum");
    c.case(
        "correct unwritable",
        &[&"correct", &"--model", &model, &"--est", &est, &"--out", &out],
        &[est, model],
        1,
        &[&s(&out)],
    );
}

/// CARMEN logs, each bad variant through info, convert (to CARMEN and to a track) and slam.
fn laser_logs(c: &mut Corpus, log: &Path) {
    let good = std::fs::read_to_string(log).unwrap();
    let line = |i: usize| flaser(i);
    let ranges_of = |l: &str| l.split_whitespace().skip(2).take(180).collect::<Vec<_>>().join(" ");
    let first = line(0);
    let r = ranges_of(&first);
    let with = |n: usize, new: &str| replace_line(&good, n, new);
    let tail = "0 0 0 0 0 0 100 host 100";
    let variants: Vec<(&str, Vec<u8>, usize)> = vec![
        ("empty", vec![], 0),
        ("readme", b"# slamcorr\n\nA README, not a log.\n\n## Usage\n\nslamcorr info LOG\n".to_vec(), 0),
        ("csv", csv(5).into_bytes(), 0),
        ("only-param", b"PARAM robot_name test 0 host 0\n".to_vec(), 0),
        ("only-odom", b"ODOM 0 0 0 0 0 0 1 host 1\nODOM 0.1 0 0 0 0 0 2 host 2\n".to_vec(), 0),
        (
            "negative-range",
            with(3, &format!("FLASER 180 -1.5 {} {tail}", r.split_once(' ').unwrap().1)).into_bytes(),
            3,
        ),
        ("nan-range", with(3, &format!("FLASER 180 nan {} {tail}", r.split_once(' ').unwrap().1)).into_bytes(), 3),
        (
            "f32-overflow-range",
            with(3, &format!("FLASER 180 1e39 {} {tail}", r.split_once(' ').unwrap().1)).into_bytes(),
            3,
        ),
        ("huge-odometry", with(3, &format!("FLASER 180 {r} 1e300 0 0 1e300 0 0 100 host 100")).into_bytes(), 3),
        ("huge-theta", with(3, &format!("FLASER 180 {r} 0 0 1e300 0 0 1e300 100 host 100")).into_bytes(), 3),
        ("huge-stamp", with(3, &format!("FLASER 180 {r} 0 0 0 0 0 0 1e300 host 1e300")).into_bytes(), 3),
        ("short-flaser", with(3, &format!("FLASER 180 {r} 0 0 0 100 host 100")).into_bytes(), 3),
        ("count-overflow", with(3, "FLASER 18446744073709551615 1 2 3").into_bytes(), 3),
        ("count-not-a-number", with(3, "FLASER many 1 2 3").into_bytes(), 3),
        ("one-beam", with(3, "FLASER 1 2.0 0 0 0 0 0 0 100 host 100").into_bytes(), 3),
        ("rawlaser-zero-increment", with(3, "RAWLASER1 0 -1.5 3.0 0 30 0.01 0 3 1 2 3 0 100 host 100").into_bytes(), 3),
        (
            "rawlaser-negative-range-max",
            with(3, "RAWLASER1 0 -1.5 3.0 0.1 -30 0.01 0 3 1 2 3 0 100 host 100").into_bytes(),
            3,
        ),
        (
            "rawlaser-range-max-below-min",
            with(3, "RAWLASER1 0 -1.5 3.0 0.1 0.05 0.01 0 3 1 2 3 0 100 host 100").into_bytes(),
            3,
        ),
        (
            "rawlaser-more-than-a-turn",
            with(3, "RAWLASER1 0 -1.5 3.0 4.0 30 0.01 0 3 1 2 3 0 100 host 100").into_bytes(),
            3,
        ),
        ("rawlaser-nan-start", with(3, "RAWLASER1 0 nan 3.0 0.1 30 0.01 0 3 1 2 3 0 100 host 100").into_bytes(), 3),
        ("odom-huge", with(3, "ODOM 1e300 0 0 0 0 0 100 host 100").into_bytes(), 3),
        ("odom-huge-velocity", with(3, "ODOM 0 0 0 1e300 0 0 100 host 100").into_bytes(), 3),
        ("odom-short", with(3, "ODOM 0 0 0 0 0 100 host 100").into_bytes(), 3),
        ("truepos-huge", with(3, "TRUEPOS 0 1e300 0 0 0 0 100 host 100").into_bytes(), 3),
        ("truepos-nan", with(3, "TRUEPOS 0 0 nan 0 0 0 100 host 100").into_bytes(), 3),
        ("invalid-utf8", [good.as_bytes(), b"FLASER 2 \xff 1 0 0 0 0 0 0 1 h 1\n"].concat(), FRAMES + 3),
        ("nul-bytes", [good.as_bytes(), b"\0\0\0\0\n"].concat(), 0),
    ];
    let gz = c.out("good.log.gz");
    slamcorr(&[&"convert", &"--in", &log, &"--out", &gz]);
    let gz_bad = std::fs::read(&gz).unwrap();
    let gz_cut = gz_bad[..gz_bad.len() / 2].to_vec();
    let mut gz_flip = gz_bad.clone();
    let mid = gz_flip.len() / 2;
    gz_flip[mid] ^= 0xff;
    let mut all = variants;
    all.push(("gzip-truncated", gz_cut, 0));
    all.push(("gzip-corrupt", gz_flip, 0));
    all.push(("gzip-header-only", gz_bad[..10].to_vec(), 0));
    for (name, bytes, line) in all {
        let ext = if name.starts_with("gzip") { "log.gz" } else { "log" };
        let bad = c.file(&format!("bad.{ext}"), &bytes);
        let b = s(&bad);
        let at = if line > 0 { format!("{b}:{line}:") } else { format!("{b}:") };
        c.case(format!("info {name}"), &[&"info", &bad], &[&bad], 2, &[&at]);
        let out = c.out("out.log");
        c.case(
            format!("convert carmen {name}"),
            &[&"convert", &"--in", &bad, &"--in-format", &"log", &"--out", &out],
            &[&bad],
            2,
            &[&at],
        );
        let out = c.out("track");
        c.case(
            format!("convert track {name}"),
            &[&"convert", &"--in", &bad, &"--in-format", &"log", &"--out", &out, &"--out-format", &"track"],
            &[&bad],
            2,
            &[&at],
        );
        let out = c.out("run");
        c.case(format!("slam {name}"), &[&"slam", &"--log", &bad, &"--out", &out, &"--quiet"], &[&bad], 2, &[&at]);
    }
    // Scans of two geometries read as a log, but cannot become a track: the error names the
    // log, not the track that was not written.
    let mixed = c.file("mixed.log", format!("{good}{}", line(FRAMES).replacen("FLASER 180", "FLASER 181 5.0", 1)));
    let out = c.out("track");
    c.case(
        "convert track mixed geometry",
        &[&"convert", &"--in", &mixed, &"--in-format", &"log", &"--out", &out, &"--out-format", &"track"],
        &[&mixed],
        2,
        &[&format!("{}: the scan at", s(&mixed)), "one scan geometry"],
    );
    // A BOM is skipped: the same log with a BOM reads as the log; with a BOM before garbage the
    // line number is 1.
    let bad = c.file("bom.log", format!("\u{feff}FLASER 3 1 2 {tail}\n{good}"));
    c.case("info bom-then-bad-flaser", &[&"info", &bad], &[&bad], 2, &[&format!("{}:1:", s(&bad))]);
}

/// The real mit-csail bag, truncated and with its length fields broken.
fn bags(c: &mut Corpus) {
    let bytes = mit_bag();
    let len = bytes.len();
    let mut variants: Vec<(String, Vec<u8>)> =
        vec![("empty".into(), vec![]), ("magic-only".into(), bytes[..13].to_vec())];
    for k in 1..40 {
        let cut = (len as u64 * k / 40) as usize;
        variants.push((format!("truncated at {cut}"), bytes[..cut].to_vec()));
    }
    for cut in [14, 17, 20, 100, 4116, 4117, 4120, 4200, len - 1, len - 4, len - 100] {
        variants.push((format!("truncated at {cut}"), bytes[..cut].to_vec()));
    }
    // Length fields of the first records: the bag header record at 13, the first chunk at 4117.
    for at in [13usize, 4117] {
        let hlen = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        for (what, pos) in [("header length", at), ("data length", at + 4 + hlen)] {
            for v in [0u32, 1, 0xffff_fff0, u32::MAX] {
                let mut b = bytes.clone();
                b[pos..pos + 4].copy_from_slice(&v.to_le_bytes());
                variants.push((format!("record at {at}: {what} = {v:#x}"), b));
            }
        }
    }
    let mut wrong_magic = bytes.clone();
    wrong_magic[..13].copy_from_slice(b"#ROSBAG V1.2\n");
    variants.push(("version 1.2".into(), wrong_magic));
    let mut no_magic = bytes.clone();
    no_magic[0] = b'%';
    variants.push(("no magic".into(), no_magic));
    for (name, b) in variants {
        let bad = c.file("bad.bag", &b);
        let at = format!("{}:", s(&bad));
        c.case(format!("info bag {name}"), &[&"info", &bad], &[&bad], 2, &[&at]);
    }
    // A few through convert and slam too.
    for cut in [len / 3, len - 10] {
        let bad = c.file("bad.bag", &bytes[..cut]);
        let at = format!("{}: byte ", s(&bad));
        let out = c.out("out.log");
        c.case(format!("convert bag cut {cut}"), &[&"convert", &"--in", &bad, &"--out", &out], &[&bad], 2, &[&at]);
        let out = c.out("run");
        c.case(
            format!("slam bag cut {cut}"),
            &[&"slam", &"--log", &bad, &"--out", &out, &"--quiet"],
            &[&bad],
            2,
            &[&at],
        );
    }
}

/// Track directories with a bad track.toml, scans.npy or times.txt, through slam.
fn track_dirs(c: &mut Corpus, track: &Path) {
    let toml = std::fs::read_to_string(track.join("track.toml")).unwrap();
    let set = |key: &str, value: &str| -> String {
        toml.lines()
            .map(|l| if l.starts_with(&format!("{key} =")) { format!("{key} = {value}\n") } else { format!("{l}\n") })
            .collect()
    };
    let scans = std::fs::read(track.join("scans.npy")).unwrap();
    let hlen = u16::from_le_bytes([scans[8], scans[9]]) as usize;
    let data = 10 + hlen;
    let mut negative = scans.clone();
    negative[data + 8..data + 12].copy_from_slice(&(-2.0f32).to_le_bytes());
    let mut f64_dtype = scans.clone();
    let at = scans.windows(3).position(|w| w == b"<f4").unwrap();
    f64_dtype[at..at + 3].copy_from_slice(b"<f8");
    let variants: Vec<(&str, &str, Option<Vec<u8>>, &str)> = vec![
        ("rate NaN", "track.toml", Some(set("rate_hz", "nan").into_bytes()), ":"),
        ("rate inf", "track.toml", Some(set("rate_hz", "inf").into_bytes()), ":"),
        ("rate negative", "track.toml", Some(set("rate_hz", "-5.0").into_bytes()), ":"),
        ("angle_increment 0", "track.toml", Some(set("angle_increment_rad", "0.0").into_bytes()), ":"),
        ("angle_increment nan", "track.toml", Some(set("angle_increment_rad", "nan").into_bytes()), ":"),
        ("angle_min huge", "track.toml", Some(set("angle_min_rad", "1e300").into_bytes()), ":"),
        ("range_max negative", "track.toml", Some(set("range_max_m", "-1.0").into_bytes()), ":"),
        ("range_min above max", "track.toml", Some(set("range_min_m", "100.0").into_bytes()), ":"),
        ("range_min negative", "track.toml", Some(set("range_min_m", "-1.0").into_bytes()), ":"),
        ("mounting huge", "track.toml", Some(set("robot_from_sensor", "[1e300, 0.0, 0.0]").into_bytes()), ":"),
        ("mounting nan", "track.toml", Some(set("robot_from_sensor", "[nan, 0.0, 0.0]").into_bytes()), ":"),
        ("frames wrong", "track.toml", Some(set("frames", "7").into_bytes()), ""),
        ("frames 0", "track.toml", Some(set("frames", "0").into_bytes()), ":"),
        ("beams wrong", "track.toml", Some(set("beams", "3").into_bytes()), ""),
        ("version 9", "track.toml", Some(set("format_version", "9").into_bytes()), ""),
        ("toml garbage", "track.toml", Some(b"[track\nrate_hz = ".to_vec()), ":"),
        ("toml empty", "track.toml", Some(vec![]), ":"),
        ("toml missing", "track.toml", None, ""),
        ("scans missing", "scans.npy", None, ""),
        ("scans truncated", "scans.npy", Some(scans[..scans.len() - 3].to_vec()), ": byte "),
        ("scans header cut", "scans.npy", Some(scans[..20].to_vec()), ": byte "),
        ("scans not npy", "scans.npy", Some(b"hello".to_vec()), ": byte 0"),
        ("scans negative range", "scans.npy", Some(negative), ": frame 0, beam 2:"),
        ("scans f8", "scans.npy", Some(f64_dtype), ": byte "),
        ("times missing", "times.txt", None, ""),
        ("times nan", "times.txt", Some(b"nan\n".to_vec()), ":1:"),
        ("times count", "times.txt", Some(b"1\n2\n".to_vec()), ""),
        ("groundtruth garbage", "groundtruth.tum", Some(b"1 2 3\n".to_vec()), ":1:"),
    ];
    for (name, file, bytes, loc) in variants {
        let d = c.dir_with(track, &[(file, bytes)]);
        // A wrong frame or beam count is found where the data disagrees with it.
        let named =
            if name.starts_with("frames wrong") || name.starts_with("beams wrong") { "scans.npy" } else { file };
        let at = format!("{}{loc}", s(&d.join(named)));
        let out = c.out("run");
        c.case(
            format!("slam --track {name}"),
            &[&"slam", &"--track", &d, &"--out", &out, &"--quiet"],
            &[&d],
            2,
            &[&at],
        );
    }
    // The manifest: a file changed or removed after the track was written, or a bad manifest.
    let manifest = std::fs::read_to_string(track.join("manifest.toml")).unwrap();
    let stale: Vec<(&str, Edit, &str, &str)> = vec![
        ("scans truncated", ("scans.npy", Some(scans[..scans.len() - 3].to_vec())), "scans.npy", "incomplete"),
        ("times edited", ("times.txt", Some(b"1\n2\n".to_vec())), "times.txt", "incomplete"),
        ("track.toml missing", ("track.toml", None), "track.toml", "missing"),
        ("scans missing", ("scans.npy", None), "scans.npy", "missing"),
        ("manifest garbage", ("manifest.toml", Some(b"[files\n".to_vec())), "manifest.toml:1:", ""),
        (
            "manifest other format",
            ("manifest.toml", Some(manifest.replace("slamcorr-manifest", "other").into_bytes())),
            "manifest.toml",
            "slamcorr-manifest",
        ),
        (
            "manifest negative size",
            ("manifest.toml", Some(manifest.replace("\"times.txt\" = ", "\"times.txt\" = -").into_bytes())),
            "manifest.toml:",
            "",
        ),
        (
            "manifest lists an absent file",
            ("manifest.toml", Some(format!("{manifest}\"extra.npy\" = 10\n").into_bytes())),
            "extra.npy",
            "missing",
        ),
        (
            "manifest lists a file outside",
            ("manifest.toml", Some(format!("{manifest}\"../outside.txt\" = 10\n").into_bytes())),
            "manifest.toml",
            "\"../outside.txt\"",
        ),
    ];
    for (name, edit, named, what) in stale {
        let d = c.dir_stale(track, &[edit]);
        let out = c.out("run");
        c.case(
            format!("slam --track stale {name}"),
            &[&"slam", &"--track", &d, &"--out", &out, &"--quiet"],
            &[&d],
            2,
            &[&s(&d.join(named)), what],
        );
    }
    // The temporary directory of an unfinished write is never read as a track.
    let d = c.dir_stale(track, &[]);
    let tmp = d.with_file_name(".track.tmp-4194304");
    std::fs::rename(&d, &tmp).unwrap();
    let out = c.out("run");
    c.case(
        "slam --track temporary directory",
        &[&"slam", &"--track", &tmp, &"--out", &out, &"--quiet"],
        &[&tmp],
        2,
        &[&s(&tmp), "incomplete"],
    );
}

/// SLAM run directories with bad likelihoods, slam.toml or trajectory, through correct and train.
fn runs(c: &mut Corpus, run: &Path, gt: &Path, dsml: &Path) {
    let l = std::fs::read(run.join("likelihoods.npy")).unwrap();
    let hlen = u16::from_le_bytes([l[8], l[9]]) as usize;
    let data = 10 + hlen;
    let cols = 845usize;
    let put = |v: f32, at: usize| {
        let mut b = l.clone();
        b[data + 4 * at..data + 4 * at + 4].copy_from_slice(&v.to_le_bytes());
        b
    };
    let mut all_minus = l.clone();
    for k in (data..all_minus.len()).step_by(4) {
        all_minus[k..k + 4].copy_from_slice(&(-1e30f32).to_le_bytes());
    }
    let mut doubled = l.clone();
    for k in (data + 4 * cols * 3..data + 4 * cols * 4).step_by(4) {
        let v = f32::from_le_bytes(doubled[k..k + 4].try_into().unwrap()) * 2.0;
        doubled[k..k + 4].copy_from_slice(&v.to_le_bytes());
    }
    let meta = std::fs::read_to_string(run.join("slam.toml")).unwrap();
    let traj = std::fs::read_to_string(run.join("trajectory.tum")).unwrap();
    let variants: Vec<(&str, &str, Option<Vec<u8>>, &str)> = vec![
        ("likelihoods -1e30", "likelihoods.npy", Some(all_minus), ": byte "),
        ("likelihood NaN", "likelihoods.npy", Some(put(f32::NAN, cols * 5 + 7)), ": byte "),
        ("likelihood inf", "likelihoods.npy", Some(put(f32::INFINITY, cols * 5 + 7)), ": byte "),
        ("likelihood negative", "likelihoods.npy", Some(put(-0.5, cols * 2)), ": byte "),
        ("likelihood row sums to 2", "likelihoods.npy", Some(doubled), ": byte "),
        ("likelihood 1e30", "likelihoods.npy", Some(put(1e30, 10)), ": byte "),
        ("likelihoods truncated", "likelihoods.npy", Some(l[..l.len() - 1].to_vec()), ": byte "),
        ("likelihoods missing", "likelihoods.npy", None, ""),
        ("likelihoods 1-d", "likelihoods.npy", Some(npy_f32(&[4], &[0.25; 4])), ""),
        ("slam.toml garbage", "slam.toml", Some(b"format_version = [".to_vec()), ":1:"),
        (
            "slam.toml no candidates",
            "slam.toml",
            Some(b"format_version = 1\ninput = \"x\"\nframes = 60\n".to_vec()),
            "",
        ),
        (
            "slam.toml step 0",
            "slam.toml",
            Some(
                meta.lines()
                    .map(|x| {
                        if x.starts_with("position_step_m") {
                            "position_step_m = 0.0\n".to_string()
                        } else {
                            format!("{x}\n")
                        }
                    })
                    .collect::<String>()
                    .into_bytes(),
            ),
            "",
        ),
        ("trajectory nan", "trajectory.tum", Some(replace_line(&traj, 5, "1 nan 0 0 0 0 0 1").into_bytes()), ":5:"),
        (
            "trajectory shorter",
            "trajectory.tum",
            Some(traj.lines().take(20).map(|x| format!("{x}\n")).collect::<String>().into_bytes()),
            "",
        ),
        ("trajectory missing", "trajectory.tum", None, ""),
    ];
    for (name, file, bytes, loc) in variants {
        let d = c.dir_with(run, &[(file, bytes)]);
        let at = format!("{}{loc}", s(&d.join(file)));
        let out = c.out("c.tum");
        c.case(
            format!("correct --run {name}"),
            &[&"correct", &"--model", &dsml, &"--run", &d, &"--out", &out],
            &[&d, dsml],
            2,
            &[&at],
        );
        let out = c.out("m.model");
        c.case(
            format!("train --run {name}"),
            &[&"train", &"--features", &"dsml", &"--gt", &gt, &"--run", &d, &"--k", &"2", &"--out", &out],
            &[&d, gt],
            2,
            &[&at],
        );
    }
    // A file changed or removed after the run was written: the manifest no longer matches.
    let stale: Vec<(&str, &str, Option<Vec<u8>>, &str)> = vec![
        ("likelihoods truncated", "likelihoods.npy", Some(l[..l.len() - 1].to_vec()), "incomplete"),
        ("likelihoods missing", "likelihoods.npy", None, "missing"),
        ("slam.toml garbage", "slam.toml", Some(b"format_version = [".to_vec()), "incomplete"),
        ("trajectory missing", "trajectory.tum", None, "missing"),
        ("manifest garbage", "manifest.toml", Some(b"version = [".to_vec()), ""),
    ];
    for (name, file, bytes, what) in stale {
        let d = c.dir_stale(run, &[(file, bytes)]);
        let at = if file == "manifest.toml" { format!("{}:1:", s(&d.join(file))) } else { s(&d.join(file)) };
        let out = c.out("c.tum");
        c.case(
            format!("correct --run stale {name}"),
            &[&"correct", &"--model", &dsml, &"--run", &d, &"--out", &out],
            &[&d, dsml],
            2,
            &[&at, what],
        );
        let out = c.out("m.model");
        c.case(
            format!("train --run stale {name}"),
            &[&"train", &"--features", &"dsml", &"--gt", &gt, &"--run", &d, &"--k", &"2", &"--out", &out],
            &[&d, gt],
            2,
            &[&at, what],
        );
    }
}

fn npy_f32(shape: &[usize], data: &[f32]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut h = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Model files: bit flips, truncations, NaN and infinite weights, garbage.
fn models(c: &mut Corpus, ds: &Path, dsml: &Path, est: &Path) {
    let bytes = std::fs::read(ds).unwrap();
    let (_, t) = tensors(&bytes);
    let mut variants: Vec<(String, Vec<u8>)> = vec![
        ("empty".into(), vec![]),
        ("text".into(), b"not a model".to_vec()),
        ("huge header length".into(), [&u64::MAX.to_le_bytes()[..], &bytes[8..]].concat()),
    ];
    for k in 1..12 {
        let cut = bytes.len() * k / 12;
        variants.push((format!("truncated at {cut}"), bytes[..cut].to_vec()));
    }
    // A flipped bit in every tensor's data and in the header JSON.
    for (name, (_, a, e)) in &t {
        for pos in [*a, (*a + *e) / 2, *e - 1] {
            let mut b = bytes.clone();
            b[pos] ^= 0x01;
            variants.push((format!("bit flip in {name} at {pos}"), b));
        }
    }
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let json = std::str::from_utf8(&bytes[8..8 + n]).unwrap();
    for key in ["\\\"members\\\"", "\\\"hidden\\\"", "\\\"lin\\\"", "\\\"features\\\""] {
        if let Some(at) = json.find(key) {
            let pos = 8 + at + key.len() + 2;
            let mut b = bytes.clone();
            b[pos] ^= 0x01;
            variants.push((format!("bit flip after {key} at {pos}"), b));
        }
    }
    for (name, (dtype, _, _)) in &t {
        if dtype == "F32" {
            variants.push((format!("NaN in {name}"), with_weight(&bytes, name, f32::NAN)));
            variants.push((format!("inf in {name}"), with_weight(&bytes, name, f32::INFINITY)));
        }
    }
    let version = json.find("\\\"version\\\":").unwrap();
    let mut v9 = bytes.clone();
    v9[8 + version + 13] = b'9';
    variants.push(("version 9".into(), v9));
    for (name, b) in variants {
        let bad = c.file("bad.model", &b);
        let out = c.out("c.tum");
        c.case(
            format!("correct --model {name}"),
            &[&"correct", &"--model", &bad, &"--est", &est, &"--out", &out],
            &[&bad, est],
            2,
            &[&s(&bad)],
        );
    }
    // dsml model on a bare trajectory (no likelihoods).
    let out = c.out("c.tum");
    c.case(
        "correct dsml on --est",
        &[&"correct", &"--model", &dsml, &"--est", &est, &"--out", &out],
        &[dsml, est],
        2,
        &[&s(dsml)],
    );
}

/// Bad arguments of every command: NaN, infinite, negative and out-of-range numbers.
fn arguments(c: &mut Corpus, gt: &Path, est: &Path, model: &Path, log: &Path, track: &Path) {
    for (flag, v) in [
        ("--t-max-diff", "nan"),
        ("--t-max-diff", "-1"),
        ("--t-max-diff", "inf"),
        ("--delta", "nan"),
        ("--delta", "0"),
        ("--delta", "-3"),
        ("--delta", "1.5"),
        ("--delta-tol", "nan"),
        ("--delta-tol", "-0.1"),
        ("--delta-tol", "inf"),
    ] {
        let arg = format!("{flag}={v}");
        c.case(format!("eval {arg}"), &[&"eval", &"--gt", &gt, &"--est", &gt, &arg], &[gt], 2, &[flag]);
    }
    for (flag, v) in [
        ("--tol", "nan"),
        ("--tol", "-1"),
        ("--tol", "inf"),
        ("--lr", "nan"),
        ("--lr", "0"),
        ("--lr", "-1"),
        ("--guard-lin", "nan"),
        ("--guard-lin", "0.5"),
        ("--guard-rot", "inf"),
        ("--guard-rot", "-2"),
    ] {
        let out = c.out("m.model");
        let arg = format!("{flag}={v}");
        c.case(
            format!("train {arg}"),
            &[&"train", &"--features", &"ds", &"--gt", &gt, &"--est", &est, &arg, &"--out", &out],
            &[gt, est],
            2,
            &[flag],
        );
    }
    for (flag, v) in [("--length-m", "nan"), ("--length-m", "inf"), ("--length-m", "-5"), ("--length-m", "0")] {
        let out = c.out("track");
        let arg = format!("{flag}={v}");
        c.case(
            format!("simulate {arg}"),
            &[&"simulate", &"--world", &"city", &arg, &"--out", &out],
            &[],
            2,
            &["length"],
        );
    }
    let out = c.out("track");
    c.case("simulate unknown world", &[&"simulate", &"--world", &"atlantis", &"--out", &out], &[], 2, &["atlantis"]);
    let out = c.out("track");
    c.case(
        "simulate unknown sensor",
        &[&"simulate", &"--world", &"city", &"--sensor", &"abacus", &"--out", &out],
        &[],
        2,
        &["abacus"],
    );
    let out = c.out("run");
    c.case(
        "slam --every 0",
        &[&"slam", &"--track", &track, &"--every", &"0", &"--out", &out, &"--quiet"],
        &[track],
        2,
        &["every"],
    );
    let bad_cfg = c.file("slam.toml", "[field]\ntemperature = nan\n");
    let out = c.out("run");
    c.case(
        "slam --config nan",
        &[&"slam", &"--track", &track, &"--config", &bad_cfg, &"--out", &out, &"--quiet"],
        &[track, &bad_cfg],
        2,
        &[],
    );
    let bad_cfg = c.file("slam.toml", "[field\n");
    let out = c.out("run");
    c.case(
        "slam --config garbage",
        &[&"slam", &"--log", &log, &"--config", &bad_cfg, &"--out", &out, &"--quiet"],
        &[log, &bad_cfg],
        2,
        &[&format!("{}:1:", s(&bad_cfg))],
    );
    let _ = model;
    // report on directories that are not experiments.
    let empty = c.dir.join("empty-experiment");
    std::fs::create_dir_all(&empty).unwrap();
    c.case("report empty dir", &[&"report", &empty], &[&empty], 2, &[&s(&empty)]);
    // A results.json that its manifest lists (the experiment finished), but that is not one.
    let garbage = c.file("results.json", "{ not json");
    let gdir = garbage.parent().unwrap().to_path_buf();
    write_manifest(&gdir);
    c.case("report garbage results.json", &[&"report", &gdir], &[&gdir], 2, &[&format!("{}:1:", s(&garbage))]);
    let wrong = c.file("results.json", "{\"format_version\": 99}");
    let wdir = wrong.parent().unwrap().to_path_buf();
    write_manifest(&wdir);
    c.case("report wrong results.json", &[&"report", &wdir], &[&wdir], 2, &[&s(&wrong)]);
    // Without a manifest the experiment did not finish; with a stale one it was changed.
    let bare = c.file("results.json", "{ not json");
    let bdir = bare.parent().unwrap().to_path_buf();
    c.case("report no manifest", &[&"report", &bdir], &[&bdir], 2, &[&s(&bdir), "incomplete"]);
    let stale = c.file("results.json", "{ not json");
    let sdir = stale.parent().unwrap().to_path_buf();
    write_manifest(&sdir);
    std::fs::write(&stale, "{ not json, longer }").unwrap();
    c.case("report stale manifest", &[&"report", &sdir], &[&sdir], 2, &[&s(&stale), "incomplete"]);
}

/// The malformed files committed under `tests/corpus/`: each named `<stem>.<ext>` is given to
/// the command its extension selects; the message must name it.
fn committed(c: &mut Corpus, gt: &Path) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    assert!(!files.is_empty(), "no committed corpus files in {}", dir.display());
    for f in files {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let ext = f.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
        match ext.as_str() {
            "tum" | "txt" | "csv" => {
                let out = c.out("out.tum");
                c.case(
                    format!("committed convert {name}"),
                    &[&"convert", &"--in", &f, &"--out", &out],
                    &[&f],
                    2,
                    &[&s(&f)],
                );
                c.case(format!("committed eval {name}"), &[&"eval", &"--gt", &f, &"--est", &gt], &[&f], 2, &[&s(&f)]);
            }
            "log" | "clf" | "bag" | "gz" => {
                c.case(format!("committed info {name}"), &[&"info", &f], &[&f], 2, &[&s(&f)]);
            }
            "relations" => {
                c.case(
                    format!("committed relations {name}"),
                    &[&"eval", &"--est", &gt, &"--relations", &f],
                    &[&f],
                    2,
                    &[&s(&f)],
                );
            }
            "md" => {}
            other => panic!("corpus file {name}: unknown extension {other:?}"),
        }
    }
}
