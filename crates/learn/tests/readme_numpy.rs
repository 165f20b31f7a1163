//! The README's numpy snippet, run as written against a dSML model file over two distributions:
//! it must reproduce the Rust prediction (before the drift guard) to float rounding. It needs a
//! python with numpy (`SLAMCORR_PYTHON`, else `python3`) and fails without one.

mod common;

use common::Rng;
use slamcorr_geom::Pose2;
use slamcorr_learn::*;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The python to run the snippet with: `SLAMCORR_PYTHON` when set, else `python3`; an error
/// saying what to do when it has no numpy.
fn python_with_numpy() -> Result<PathBuf, String> {
    let (python, from_env) = match std::env::var_os("SLAMCORR_PYTHON") {
        Some(p) => (PathBuf::from(p), true),
        None => (PathBuf::from("python3"), false),
    };
    if Command::new(&python).args(["-c", "import numpy"]).output().is_ok_and(|o| o.status.success()) {
        return Ok(python);
    }
    Err(format!(
        "{} ({}) cannot import numpy: set SLAMCORR_PYTHON to a python with numpy (.ci/run does so), e.g. \
         `python3 -m venv /tmp/venv && /tmp/venv/bin/pip install numpy && SLAMCORR_PYTHON=/tmp/venv/bin/python`",
        python.display(),
        if from_env { "SLAMCORR_PYTHON" } else { "SLAMCORR_PYTHON is not set" }
    ))
}

/// The ```python block of the README's model-file section.
fn readme_snippet() -> String {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md")).expect("README.md");
    let at = readme.find("numpy alone reads it").expect("the README's model-file paragraph");
    let rest = &readme[at..];
    let start = rest.find("```python\n").expect("a python block") + "```python\n".len();
    let end = rest[start..].find("```").expect("end of the python block");
    rest[start..start + end].to_string()
}

fn track(seed: u64, frames: usize) -> TrainTrack {
    let mut r = Rng::new(seed);
    let layout = CandidateLayout::paper();
    let (mut gt, mut est) = (vec![Pose2::identity()], vec![Pose2::identity()]);
    let mut values = vec![0f32; frames * layout.len()];
    for t in 1..frames {
        let v = 1.0 + 0.3 * (t as f64 / 40.0).sin();
        let delta = Pose2::new(v, 0.0, 0.02 * (t as f64 / 70.0 + seed as f64).cos());
        let e = Pose2::new(0.02 * v * if t % 3 == 0 { 1.0 } else { -0.5 }, 0.0, 1e-3 * (r.next_f64() - 0.5));
        gt.push(gt[t - 1].compose(&delta));
        est.push(est[t - 1].compose(&delta.compose(&e.inverse())));
        let peak = (t % 65) * 13 + 6;
        for c in 0..layout.len() {
            // the rest spread over [0, 2e-3]: about half of it under the test model's floor
            values[t * layout.len() + c] = if c == peak { 0.5 } else { 2e-3 * r.next_f64() as f32 };
        }
    }
    TrainTrack {
        name: format!("s{seed}"),
        reference: gt,
        estimate: est,
        likelihoods: Some(Likelihoods { candidates: 845, values }),
    }
}

#[test]
fn the_readme_numpy_snippet_reproduces_the_prediction() {
    let python = python_with_numpy().unwrap_or_else(|e| panic!("the README's numpy snippet cannot run: {e}"));
    let mut cfg = TrainConfig::paper(Features::DSML);
    cfg.spec.k = 6;
    cfg.spec.ml_frames = 2;
    cfg.pca_floor = 1e-3; // high, so that a snippet without the floor would be far off
    cfg.ensemble.members = 3;
    cfg.ensemble.optim.max_epochs = 20;
    let tracks: Vec<TrainTrack> = (0..3).map(|s| track(s, 300)).collect();
    let model = Trainer::new(cfg).unwrap().fit(&tracks).unwrap();
    let dir = std::env::temp_dir().join(format!("slamcorr-readme-numpy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("ds.model"), model.to_bytes().unwrap()).unwrap();

    // Frames of a fourth track: the dS part and the likelihoods go to Python, which computes the
    // ML part itself with the snippet's `ml_part`.
    // Turning through every quarter (0 to 6 rad), so that every quarter turn of the vehicle axes
    // is exercised.
    let mut test = track(7, 60);
    for (t, p) in test.estimate.iter_mut().enumerate() {
        *p = Pose2::new(0.0, 0.0, 0.1 * t as f64).compose(p);
    }
    let l = test.likelihoods.as_ref().unwrap();
    let (mut ws, mut mean, mut spread) = (model.workspace(), vec![0f64; 2], vec![0f64; 2]);
    let n_ds = 2 * model.spec.n;
    let mut cases = String::new();
    let mut expected = Vec::new();
    for t in (model.spec.first_frame()..60).step_by(7) {
        model.raw_inputs(&test.estimate, t, Some(l), &mut ws);
        model.predict(&mut ws, &mut mean, &mut spread);
        expected.push((mean.clone(), spread.clone()));
        let ds: Vec<String> = ws.raw()[..n_ds].iter().map(|v| format!("{v:e}")).collect();
        // the frame's likelihoods and the previous frame's, current first
        let liks: Vec<String> = (0..model.spec.ml_frames)
            .map(|i| format!("[{}]", l.row(t - i).iter().map(|v| format!("{v:e}")).collect::<Vec<_>>().join(",")))
            .collect();
        let thetas: Vec<String> =
            (0..model.spec.ml_frames).map(|i| format!("{:e}", test.estimate[t - i].theta)).collect();
        cases.push_str(&format!("cases.append(([{}], [{}], [{}]))\n", ds.join(","), liks.join(","), thetas.join(",")));
    }
    let script = format!(
        "{}\nassert meta['spec']['ml_frames'] == 2 and meta['spec']['ml_axes'] == 'Vehicle'\ncases = []\n{cases}for ds, liks, thetas in cases:\n    m, s = predict(np.concatenate([np.array(ds)] + [ml_part(np.array(l, dtype=np.float32), th) for l, th in zip(liks, thetas)]))\n    print(*[repr(float(v)) for v in list(m) + list(s)])\n",
        readme_snippet()
    );
    std::fs::write(dir.join("check.py"), &script).unwrap();
    let out = Command::new(&python).arg("check.py").current_dir(&dir).output().unwrap();
    assert!(out.status.success(), "the README snippet failed: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), expected.len(), "{text}");
    for (line, (m, s)) in lines.iter().zip(&expected) {
        let got: Vec<f64> = line.split_whitespace().map(|v| v.parse().unwrap()).collect();
        for (g, e) in got.iter().zip(m.iter().chain(s)) {
            // f32 network, numpy's tanh vs slamcorr's rational tanh: agreement to float rounding.
            assert!(
                (g - e).abs() <= 1e-4 * m.iter().map(|v| v.abs()).fold(0.0, f64::max) + 1e-9,
                "numpy {got:?} vs slamcorr {m:?} {s:?}"
            );
        }
    }
    assert!(expected.iter().any(|(m, _)| m[0] != 0.0), "non-trivial predictions");
    std::fs::remove_dir_all(&dir).unwrap();
}
