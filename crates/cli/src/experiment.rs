//! `slamcorr experiment [--scale quick|paper] [--out DIR] [--force] [--jobs N]`: the paper's
//! protocol end to end (DESIGN §7): simulate → SLAM on every track → train +dS, +ML, +dSML and the
//! baselines on the training tracks only → correct the test tracks and the validation circuit →
//! evaluate → `DIR/report.md`, `DIR/results.json`, `DIR/figures/*.png`.
//!
//! Caching: every track's simulation, every track's SLAM run and every model lives in its own
//! directory with a `stage.json` holding the key of its inputs and configuration (a hash of the
//! stage's settings and its upstream keys). A rerun redoes a stage only when its key changed (or
//! with `--force`); correction, evaluation and the report are redone every time (seconds).
//!
//! Model selection: +dS, +ML and +dSML choose n, k, m (distributions: the current frame's, or
//! also the previous one's), λ (ξ = 5) and the drift guard (the KITTI default τ 5/3 frames,
//! 10/10, 30/30 or off: the best CV score among those whose corrected held-out tracks drift no
//! more than the raw ones, `learn::select`) by cross-validation grouped by
//! track over the training tracks only ([`selection_grid`], around the paper's Table VI sizes);
//! the baselines are fixed. The grid, every candidate's score and the trained configuration are
//! written to `models/<module>/selection.json` and summarised in the report's Table VI. No test
//! or validation frame is ever seen before evaluation. The ML models take the candidate layout
//! of the training runs (their `slam.toml`) and their distributions in the vehicle's axes
//! (`learn::MlAxes`, the default). `--scale tiny` (hidden) is the test suite's protocol: 4
//! training tracks, 2 test tracks and a 120 m circuit.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use slamcorr_geom::Trajectory;
use slamcorr_io::{read_trajectory, write_bytes_atomic, write_trajectory, TrajectoryFormat};
use slamcorr_learn::{self as learn, Features, ModelKind, TrainConfig, TrainTrack};
use slamcorr_metrics::{self as metrics, Evaluation, Pairing, Unmatched};
use slamcorr_report::{Module, Parameters, Results, TrackInfo, RESULTS_FORMAT_VERSION};
use slamcorr_sim::{paper_protocol, ProtocolTrack, Scale, SensorPreset, Split, TrackSpec, WorldKind};

use crate::bail_input;
use crate::common::BadInput;

#[derive(clap::Args, Debug)]
pub struct ExperimentArgs {
    /// Protocol scale: quick (a tenth of every track, minutes) or paper (the paper's lengths).
    #[arg(long, default_value = "quick")]
    pub scale: String,
    /// Output directory.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Redo every stage even when its cached outputs match.
    #[arg(long)]
    pub force: bool,
    /// Tracks (or models) processed at once; the results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// The shared real data (KITTI, Freiburg) for the real-data sections.
    #[arg(long, default_value = "../shared/data")]
    pub data: PathBuf,
    /// Seed of the protocol (worlds, drives, noise) and of the training.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// The protocol's scale, with the hidden test-suite `tiny`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExpScale {
    Tiny,
    Quick,
    Paper,
}

impl ExpScale {
    fn parse(s: &str) -> Result<ExpScale> {
        Ok(match s {
            "tiny" => ExpScale::Tiny,
            "quick" => ExpScale::Quick,
            "paper" => ExpScale::Paper,
            _ => bail_input!("--scale {s}: expected quick or paper"),
        })
    }
    fn name(self) -> &'static str {
        match self {
            ExpScale::Tiny => "tiny",
            ExpScale::Quick => "quick",
            ExpScale::Paper => "paper",
        }
    }
}

/// The tracks of the protocol at a scale.
fn protocol(scale: ExpScale, seed: u64) -> Result<Vec<ProtocolTrack>> {
    match scale {
        ExpScale::Quick => Ok(paper_protocol(Scale::Quick, seed)?),
        ExpScale::Paper => Ok(paper_protocol(Scale::Paper, seed)?),
        ExpScale::Tiny => {
            let all = paper_protocol(Scale::Quick, seed)?;
            let mut out: Vec<ProtocolTrack> = all.iter().filter(|t| t.split == Split::Train).take(4).cloned().collect();
            out.extend(all.iter().filter(|t| t.split == Split::Test).take(2).cloned());
            let spec = TrackSpec::new(
                "validation-01-circuit",
                WorldKind::Circuit,
                SensorPreset::IbeoLuxX5,
                120.0,
                seed,
                None,
            )?;
            out.push(ProtocolTrack { split: Split::Validation, spec, target_frames: 0 });
            Ok(out)
        }
    }
}

/// FNV-1a 64 of a stage description: the cache key (stable across runs and machines).
pub(crate) fn key_of(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[derive(serde::Serialize, serde::Deserialize)]
struct StageFile {
    key: String,
    description: String,
}

/// True when `dir/stage.json` holds `key` (the stage's outputs are current).
pub(crate) fn cached(dir: &Path, key: &str) -> bool {
    std::fs::read_to_string(dir.join("stage.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<StageFile>(&t).ok())
        .is_some_and(|s| s.key == key)
}

pub(crate) fn mark(dir: &Path, key: &str, description: &str) -> Result<()> {
    let text = serde_json::to_string_pretty(&StageFile { key: key.into(), description: description.into() })? + "\n";
    write_bytes_atomic(&dir.join("stage.json"), text.as_bytes())?;
    Ok(())
}

fn bar(stage: &str, len: usize) -> ProgressBar {
    let b = ProgressBar::new(len as u64);
    b.set_style(
        ProgressStyle::with_template("{prefix:>10} [{bar:30}] {pos}/{len} {msg} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b.set_prefix(stage.to_string());
    b
}

/// Runs `work(i)` for `0..n` on `jobs` threads; the first error wins.
pub(crate) fn parallel(n: usize, jobs: usize, work: &(dyn Fn(usize) -> Result<()> + Sync)) -> Result<()> {
    let next = AtomicUsize::new(0);
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, n.max(1)) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= n || failure.lock().map(|f| f.is_some()).unwrap_or(true) {
                    break;
                }
                if let Err(e) = work(i) {
                    if let Ok(mut f) = failure.lock() {
                        f.get_or_insert(e);
                    }
                }
            });
        }
    });
    match failure.into_inner().ok().flatten() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// The training configuration of each learned row of the tables.
fn module_config(m: Module, seed: u64) -> Option<TrainConfig> {
    let mut cfg = match m {
        Module::Slam => return None,
        Module::Ds => TrainConfig::paper(Features::DS),
        Module::Ml => TrainConfig::paper(Features::ML),
        Module::Dsml => TrainConfig::paper(Features::DSML),
        Module::Bias => TrainConfig { kind: ModelKind::Bias, ..TrainConfig::paper(Features::DS) },
        Module::Ridge => TrainConfig { kind: ModelKind::Ridge, ..TrainConfig::paper(Features::DSML) },
    };
    cfg.seed = seed;
    Some(cfg)
}

/// The model-selection grid of each ensemble row (DESIGN §6, issue 7): n, k, λ around the
/// paper's Table VI sizes, ξ = 5, cross-validated over the training tracks grouped by track
/// (`learn::select`: 4 folds, score = mean held-out (NRMSE lin + NRMSE rot) / 2). The tiny
/// test-suite scale uses two candidates so that the path is exercised in seconds.
fn selection_grid(m: Module, scale: ExpScale) -> Option<learn::SelectConfig> {
    let g = |n: &[usize], k: &[usize], ml_frames: &[usize], hidden: &[usize]| learn::SelectConfig {
        n: n.to_vec(),
        k: k.to_vec(),
        ml_frames: ml_frames.to_vec(),
        hidden: hidden.to_vec(),
        members: vec![5],
        folds: 4,
        guards: learn::guard_ladder(),
    };
    if scale == ExpScale::Tiny {
        return match m {
            Module::Ds => Some(g(&[3, 5], &[24], &[1], &[4])),
            Module::Ml => Some(g(&[3], &[24], &[1, 2], &[9])),
            _ => None,
        };
    }
    match m {
        Module::Ds => Some(g(&[3, 5, 7], &[24], &[1], &[4, 8])),
        Module::Ml => Some(g(&[3], &[12, 24], &[1, 2], &[9, 25])),
        Module::Dsml => Some(g(&[3, 5], &[12, 24], &[1, 2], &[8, 25])),
        Module::Slam | Module::Bias | Module::Ridge => None,
    }
}

/// What `selection.json` in a model directory holds: the grid, every candidate's CV score and
/// the configuration that was trained.
#[derive(serde::Serialize, serde::Deserialize)]
struct SelectionRecord {
    grid: Option<learn::SelectConfig>,
    scores: Vec<learn::Scored>,
    chosen: TrainConfig,
}

/// `τ lin/rot` of a drift guard's high-pass filters, in frames, or `off`.
fn guard_label(g: &learn::DriftGuard) -> String {
    let f = |f: &learn::Filter| match f {
        learn::Filter::HighPass { frames } => format!("{frames}"),
        learn::Filter::Off => "off".into(),
        other => format!("{other:?}"),
    };
    match (f(&g.lin), f(&g.rot)) {
        (a, b) if a == "off" && b == "off" => "off".into(),
        (a, b) => format!("τ {a}/{b}"),
    }
}

/// The score of the configuration selection chose (the best admissible one, `learn::select`).
fn chosen_score(record: &SelectionRecord) -> &learn::Scored {
    let c = &record.chosen;
    record
        .scores
        .iter()
        .find(|s| {
            s.n == c.spec.n
                && s.k == c.spec.k
                && s.ml_frames == c.spec.ml_frames
                && s.hidden == c.ensemble.hidden
                && s.guard == c.guard
        })
        .unwrap_or(&record.scores[0])
}

/// Paths of one experiment directory.
pub(crate) struct Layout {
    pub root: PathBuf,
}

impl Layout {
    pub fn track(&self, t: &ProtocolTrack) -> PathBuf {
        self.root.join("tracks").join(t.split.name()).join(&t.spec.name)
    }
    pub fn track_by(&self, split: &str, name: &str) -> PathBuf {
        self.root.join("tracks").join(split).join(name)
    }
    pub fn slam(&self, name: &str) -> PathBuf {
        self.root.join("slam").join(name)
    }
    pub fn model(&self, m: Module) -> PathBuf {
        self.root.join("models").join(m.key())
    }
    pub fn corrected(&self, name: &str, m: Module) -> PathBuf {
        self.root.join("corrected").join(name).join(format!("{}.tum", m.key()))
    }
}

/// Ground truth paired frame by frame with a SLAM run, the run, and its likelihoods.
struct Loaded {
    reference: Trajectory,
    run: crate::train::Run,
}

fn load_pair(track_dir: &Path, slam_dir: &Path, likelihoods: bool) -> Result<Loaded> {
    let gt_path = track_dir.join(slamcorr_io::track::GROUNDTRUTH_TUM);
    let gt = read_trajectory(&gt_path, TrajectoryFormat::Tum, None)?;
    let run = crate::train::load_run(slam_dir, likelihoods)?;
    Ok(Loaded { reference: reference_of(&gt_path, &gt, &slam_dir.join("trajectory.tum"), &run.trajectory)?, run })
}

/// The ground-truth pose of every frame of a SLAM run (both TUM, stamped by the same clock).
pub(crate) fn reference_of(gt_path: &Path, gt: &Trajectory, run_path: &Path, run: &Trajectory) -> Result<Trajectory> {
    let pairing = Pairing::Timestamp { max_diff_s: 0.01, unmatched: Unmatched::Error };
    let a = metrics::pair_frames(gt, run, pairing).map_err(|e| {
        BadInput(format!("{}: {e}; the reference is the ground truth {}", run_path.display(), gt_path.display()))
    })?;
    Ok(gt.select(&a.reference))
}

/// Scores of one estimate against the ground truth (the experiment's metrics,
/// `EvalParams::default()`); relative fields against `raw` when given.
pub(crate) fn score(gt: &Trajectory, est: &Trajectory, raw: Option<&Evaluation>) -> Result<Evaluation> {
    Ok(metrics::evaluate(gt, est, raw, &metrics::EvalParams::default()).map_err(|e| BadInput(e.to_string()))?)
}

pub fn run(args: &ExperimentArgs) -> Result<()> {
    let started = Instant::now();
    let scale = ExpScale::parse(&args.scale)?;
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        bail_input!("--jobs must be at least 1");
    }
    let tracks = protocol(scale, args.seed)?;
    let lay = Layout { root: args.out.clone() };
    std::fs::create_dir_all(&lay.root).with_context(|| format!("creating {}", lay.root.display()))?;
    let mut stage_seconds = BTreeMap::new();

    // 1. Simulation, one cached stage per track.
    let t0 = Instant::now();
    let sim_keys: Vec<String> =
        tracks.iter().map(|t| key_of(&format!("simulate v1 {:?} {:?}", t.split, t.spec))).collect();
    let mut todo: Vec<usize> =
        (0..tracks.len()).filter(|&i| args.force || !cached(&lay.track(&tracks[i]), &sim_keys[i])).collect();
    todo.sort_by_key(|&i| std::cmp::Reverse(tracks[i].spec.length_m as u64));
    let b = bar("simulate", todo.len());
    parallel(todo.len(), jobs, &|j| {
        let t = &tracks[todo[j]];
        let dir = lay.track(t);
        b.set_message(t.spec.name.clone());
        crate::simulate::simulate_one(&t.spec, Some(t.split), &dir, &ProgressBar::hidden())
            .with_context(|| format!("simulating {}", t.spec.name))?;
        mark(&dir, &sim_keys[todo[j]], &format!("{:?}", t.spec))?;
        b.inc(1);
        Ok(())
    })?;
    b.finish_and_clear();
    stage_seconds.insert("1 simulate".to_string(), if todo.is_empty() { 0.0 } else { t0.elapsed().as_secs_f64() });

    // 2. SLAM on every track, tracks in parallel (one thread each).
    let t0 = Instant::now();
    let slam_cfg = toml::to_string(&slamcorr_slam::SlamConfig::default())?;
    let slam_keys: Vec<String> = sim_keys.iter().map(|k| key_of(&format!("slam v1 {k} {slam_cfg}"))).collect();
    let mut todo: Vec<usize> =
        (0..tracks.len()).filter(|&i| args.force || !cached(&lay.slam(&tracks[i].spec.name), &slam_keys[i])).collect();
    // Longest first, so the long validation circuit does not run alone at the end.
    todo.sort_by_key(|&i| std::cmp::Reverse(tracks[i].spec.length_m as u64));
    let b = bar("slam", todo.len());
    parallel(todo.len(), jobs, &|j| {
        let t = &tracks[todo[j]];
        let out = lay.slam(&t.spec.name);
        b.set_message(t.spec.name.clone());
        let a = crate::slam_cmd::SlamArgs::quiet_default(None, Some(lay.track(t)), out.clone());
        crate::slam_cmd::run(&a).with_context(|| format!("SLAM on {}", t.spec.name))?;
        mark(&out, &slam_keys[todo[j]], "slamcorr slam, default configuration")?;
        b.inc(1);
        Ok(())
    })?;
    b.finish_and_clear();
    stage_seconds.insert("2 slam".to_string(), if todo.is_empty() { 0.0 } else { t0.elapsed().as_secs_f64() });

    // 3. Training, on the training tracks only.
    let t0 = Instant::now();
    let train: Vec<usize> = (0..tracks.len()).filter(|&i| tracks[i].split == Split::Train).collect();
    let train_key = key_of(&train.iter().map(|&i| slam_keys[i].as_str()).collect::<Vec<_>>().join(" "));
    let learned: Vec<Module> = Module::ALL.into_iter().filter(|m| *m != Module::Slam).collect();
    let configs: BTreeMap<Module, TrainConfig> =
        learned.iter().filter_map(|&m| module_config(m, args.seed).map(|c| (m, c))).collect();
    let model_keys: BTreeMap<Module, String> = configs
        .iter()
        .map(|(m, c)| {
            Ok((
                *m,
                key_of(&format!(
                    "train v3 {train_key} {} {}",
                    serde_json::to_string(c)?,
                    serde_json::to_string(&selection_grid(*m, scale))?
                )),
            ))
        })
        .collect::<Result<_>>()?;
    let todo: Vec<Module> =
        learned.iter().copied().filter(|m| args.force || !cached(&lay.model(*m), &model_keys[m])).collect();
    let mut train_frames = 0;
    let mut train_tracks_data = Vec::new();
    // The candidate layout the SLAM really used (its slam.toml), as `slamcorr train` takes it:
    // vehicle-axes ML features turn the candidates by their offsets, so they must be the run's.
    let mut run_layout: Option<learn::CandidateLayout> = None;
    for &i in &train {
        let t = &tracks[i];
        let l = load_pair(&lay.track(t), &lay.slam(&t.spec.name), true)?;
        match (&run_layout, &l.run.layout) {
            (None, Some(x)) => run_layout = Some(x.clone()),
            (Some(a), Some(b)) if a != b => bail_input!(
                "{}: candidate layout (slam.toml) differs from the first training run's",
                lay.slam(&t.spec.name).display()
            ),
            _ => {}
        }
        train_frames += l.run.trajectory.len();
        if !todo.is_empty() {
            train_tracks_data.push(TrainTrack {
                name: t.spec.name.clone(),
                reference: l.reference.poses().to_vec(),
                estimate: l.run.trajectory.poses().to_vec(),
                likelihoods: l.run.likelihoods,
            });
        }
    }
    let mut configs = configs;
    for c in configs.values_mut().filter(|c| c.spec.features.uses_likelihoods()) {
        c.layout = run_layout.clone().or(c.layout.take());
    }
    let b = bar("train", todo.len());
    parallel(todo.len(), jobs, &|j| {
        let m = todo[j];
        b.set_message(m.label());
        let trainer = learn::Trainer::new(configs[&m].clone()).map_err(|e| BadInput(e.to_string()))?;
        let tracks: Vec<TrainTrack> = if configs[&m].spec.features.uses_likelihoods() {
            train_tracks_data.clone()
        } else {
            train_tracks_data.iter().map(|t| TrainTrack { likelihoods: None, ..t.clone() }).collect()
        };
        let grid = selection_grid(m, scale);
        let (chosen, scores) = match &grid {
            Some(g) => learn::select(&configs[&m], g, &tracks, &mut |_, _| {})
                .with_context(|| format!("model selection for {}", m.label()))?,
            None => (configs[&m].clone(), Vec::new()),
        };
        let trainer = if grid.is_some() {
            learn::Trainer::new(chosen.clone()).map_err(|e| BadInput(e.to_string()))?
        } else {
            trainer
        };
        let model = trainer.fit(&tracks).with_context(|| format!("training {}", m.label()))?;
        let dir = lay.model(m);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let record = SelectionRecord { grid, scores, chosen };
        write_bytes_atomic(&dir.join("selection.json"), serde_json::to_string_pretty(&record)?.as_bytes())?;
        write_bytes_atomic(&dir.join("model.safetensors"), &model.to_bytes().context("serialising the model")?)?;
        mark(&dir, &model_keys[&m], &serde_json::to_string(&configs[&m])?)?;
        b.inc(1);
        Ok(())
    })?;
    b.finish_and_clear();
    drop(train_tracks_data);
    stage_seconds.insert("3 train".to_string(), if todo.is_empty() { 0.0 } else { t0.elapsed().as_secs_f64() });

    // 4. Correct and evaluate the test tracks and the validation circuit.
    let t0 = Instant::now();
    let mut models = BTreeMap::new();
    for &m in &learned {
        models.insert(m, crate::correct::load_model(&lay.model(m).join("model.safetensors"))?);
    }
    let eval: Vec<usize> = (0..tracks.len()).filter(|&i| tracks[i].split != Split::Train).collect();
    let mut results = Results {
        format_version: RESULTS_FORMAT_VERSION,
        scale: scale.name().into(),
        seed: args.seed,
        train_tracks: train.len(),
        train_frames,
        ..Results::default()
    };
    let b = bar("evaluate", eval.len());
    let mut test_index = 0;
    for &i in &eval {
        let t = &tracks[i];
        let name = &t.spec.name;
        b.set_message(name.clone());
        let l = load_pair(&lay.track(t), &lay.slam(name), true)?;
        let raw = score(&l.reference, &l.run.trajectory, None)?;
        let mut rows = BTreeMap::new();
        rows.insert(Module::Slam, raw.clone());
        for (&m, model) in &models {
            let likelihoods = if model.spec.features.uses_likelihoods() { l.run.likelihoods.as_ref() } else { None };
            let out = learn::correct(model, name, l.run.trajectory.poses(), likelihoods)
                .map_err(|e| BadInput(e.to_string()))?;
            let corrected = Trajectory::new(l.run.trajectory.stamps().to_vec(), out.iter().map(|c| c.pose).collect());
            let path = lay.corrected(name, m);
            if let Some(p) = path.parent() {
                std::fs::create_dir_all(p).with_context(|| format!("creating {}", p.display()))?;
            }
            write_trajectory(&path, TrajectoryFormat::Tum, &corrected)?;
            rows.insert(m, score(&l.reference, &corrected, Some(&raw))?);
        }
        let paper_table = match t.split {
            Split::Validation => Some("VII".to_string()),
            _ => {
                test_index += 1;
                slamcorr_report::paper::test_table(test_index - 1).map(|p| p.table.to_string())
            }
        };
        let length_m = l.reference.path_lengths_m().last().copied().unwrap_or(0.0);
        results.track_info.insert(
            name.clone(),
            TrackInfo { split: t.split.name().into(), frames: l.reference.len(), length_m, paper_table },
        );
        results.tracks.insert(name.clone(), rows);
        b.inc(1);
    }
    b.finish_and_clear();
    stage_seconds.insert("4 correct + evaluate".to_string(), t0.elapsed().as_secs_f64());

    for m in configs.keys() {
        let path = lay.model(*m).join("selection.json");
        let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
        let record: SelectionRecord =
            serde_json::from_str(&text).with_context(|| format!("{}: not a selection record", path.display()))?;
        let c = &record.chosen;
        let selection = match &record.grid {
            Some(g) if !record.scores.is_empty() => {
                let chosen = chosen_score(&record);
                format!(
                    "CV over {} training-track folds, {} candidates × {} drift guards (n {:?}, k {:?}, m {:?}, λ {:?}; guards {}); chosen guard {}; CV NRMSE lin {:.1} %, rot {:.1} %, drift t/r ×{:.3}/×{:.3}",
                    g.folds,
                    record.scores.len() / g.guards.len().max(1),
                    g.guards.len().max(1),
                    g.n,
                    g.k,
                    g.ml_frames,
                    g.hidden,
                    g.guards.iter().map(guard_label).collect::<Vec<_>>().join(", "),
                    guard_label(&c.guard),
                    100.0 * chosen.nrmse_lin,
                    100.0 * chosen.nrmse_rot,
                    chosen.t_ratio,
                    chosen.r_ratio
                )
            }
            _ => "fixed (no search)".into(),
        };
        let kind = match c.kind {
            ModelKind::Ensemble => "ensemble",
            ModelKind::Bias => "bias",
            ModelKind::Ridge => "ridge",
        };
        results.parameters.push(Parameters {
            module: *m,
            kind: kind.into(),
            inputs: c.spec.inputs(),
            n: c.spec.n,
            k: if c.spec.features.uses_likelihoods() { c.spec.k } else { 0 },
            ml_frames: c.spec.distributions(),
            hidden: if c.kind == ModelKind::Ensemble { c.ensemble.hidden } else { 0 },
            members: if c.kind == ModelKind::Ensemble { c.ensemble.members } else { 0 },
            selection,
            gain: models[m].gain.clone(),
        });
    }
    results.notes.push(format!(
        "Protocol: {} training tracks, {} test tracks, {} validation track(s); models never see a test or validation frame.",
        train.len(),
        eval.iter().filter(|&&i| tracks[i].split == Split::Test).count(),
        eval.iter().filter(|&&i| tracks[i].split == Split::Validation).count()
    ));
    results.notes.push("Stages 1-3 are cached under a key of their inputs and configuration (stage.json); stage 4 and the report are redone on every run.".into());

    // 5. Real-data sections.
    let t0 = Instant::now();
    if scale == ExpScale::Tiny {
        results.sections.push(slamcorr_report::Section {
            title: "KITTI odometry".into(),
            skipped: Some("not run at the test suite's tiny scale".into()),
            ..Default::default()
        });
    } else {
        let s =
            crate::experiment_real::kitti_section(&args.data, &lay.root, args.force, args.seed, &mut results.figures)?;
        results.sections.push(s);
    }
    if scale == ExpScale::Tiny {
        results.sections.push(slamcorr_report::Section {
            title: "Freiburg".into(),
            skipped: Some("not run at the test suite's tiny scale".into()),
            ..Default::default()
        });
    } else {
        results.sections.push(crate::experiment_real::freiburg_section(&args.data, &lay.root, args.force, jobs)?);
    }
    results.stage_seconds.insert("5 real data".to_string(), t0.elapsed().as_secs_f64());

    // 6. Report.
    let t0 = Instant::now();
    stage_seconds.extend(std::mem::take(&mut results.stage_seconds));
    stage_seconds.insert("6 report".to_string(), 0.0);
    results.stage_seconds = stage_seconds;
    crate::report_cmd::write_all(&lay, &mut results)?;
    let report_s = t0.elapsed().as_secs_f64();
    results.stage_seconds.insert("6 report".to_string(), report_s);
    crate::report_cmd::write_results(&lay, &results)?;
    crate::report_cmd::write_markdown(&lay, &results)?;

    let summary: Vec<String> = results
        .tracks
        .iter()
        .filter_map(|(n, rows)| {
            rows.get(&Module::Dsml).map(|s| {
                format!(
                    "{n} lin {:.1} % rot {:.1} %",
                    s.lin.nrmse_pct.unwrap_or(f64::NAN),
                    s.rot.nrmse_pct.unwrap_or(f64::NAN)
                )
            })
        })
        .collect();
    println!(
        "experiment ({} scale) in {:.1} s -> {}; +dSML NRMSE: {}",
        scale.name(),
        started.elapsed().as_secs_f64(),
        lay.root.join("report.md").display(),
        summary.join(", ")
    );
    Ok(())
}
