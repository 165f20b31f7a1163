//! Stage 3: the correction models on the training tracks only (docs/design.md §6), into
//! `models/<module>/{model.safetensors,selection.json}`, cached per module.
//!
//! +dS, +ML and +dSML choose n, k, m (distributions: the current frame's, or also the previous
//! one's), λ (ξ = 5) and the drift guard (the KITTI default τ 5/3 frames, 10/10, 30/30 or off:
//! the best CV score among those whose corrected held-out tracks drift no more than the raw
//! ones, `learn::select`) by cross-validation grouped by track over the training tracks
//! ([`selection_grid`], around the paper's Table VI sizes); the baselines are fixed. The grid,
//! every candidate's score and the trained configuration go to `selection.json` and into the
//! report's Table VI. The ML models take the candidate layout of the training runs (their
//! `slam.toml`) and their distributions in the vehicle's axes (`learn::MlAxes`, the default).

use std::collections::BTreeMap;

use slamcorr_learn::{self as learn, Features, Model, ModelKind, TrainConfig, TrainTrack};
use slamcorr_report::{Module, Parameters};
use slamcorr_sim::{ProtocolTrack, Split};

use super::cache::{cached, key_of, mark, unmark};
use super::jobs::parallel;
use super::paths::Paths;
use super::scale::Scale;
use crate::model_files::{load_model, save_model};
use crate::pairs::{paired_run, track_truth};
use crate::progress::Progress;
use crate::{bad_input, Context, Error, Result};

/// The modules the study trains: every row of the tables but the SLAM's own runs.
pub fn learned() -> Vec<Module> {
    Module::ALL.into_iter().filter(|m| m.is_learned()).collect()
}

/// The training configuration of each learned row of the tables.
pub(super) fn module_config(m: Module, seed: u64) -> Option<TrainConfig> {
    let mut cfg = match m {
        Module::Slam | Module::Deskew => return None,
        Module::Ds => TrainConfig::paper(Features::DS),
        Module::Ml => TrainConfig::paper(Features::ML),
        Module::Dsml => TrainConfig::paper(Features::DSML),
        Module::Bias => TrainConfig { kind: ModelKind::Bias, ..TrainConfig::paper(Features::DS) },
        Module::Ridge => TrainConfig { kind: ModelKind::Ridge, ..TrainConfig::paper(Features::DSML) },
    };
    cfg.seed = seed;
    Some(cfg)
}

/// The model-selection grid of each ensemble row: n, k, λ around the paper's Table VI sizes,
/// ξ = 5, cross-validated over the training tracks grouped by track (`learn::select`: 4 folds,
/// score = mean held-out (NRMSE lin + NRMSE rot) / 2). The tiny scale uses two candidates so
/// that the path is exercised in seconds.
fn selection_grid(m: Module, scale: Scale) -> Option<learn::SelectConfig> {
    let g = |n: &[usize], k: &[usize], ml_frames: &[usize], hidden: &[usize]| grid(n, k, ml_frames, hidden, 4);
    if scale == Scale::Tiny {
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
        Module::Slam | Module::Deskew | Module::Bias | Module::Ridge => None,
    }
}

/// A grid of n, k, m, λ (ξ = 5, the guard ladder) cross-validated over `folds` folds.
pub(super) fn grid(
    n: &[usize],
    k: &[usize],
    ml_frames: &[usize],
    hidden: &[usize],
    folds: usize,
) -> learn::SelectConfig {
    learn::SelectConfig {
        n: n.to_vec(),
        k: k.to_vec(),
        ml_frames: ml_frames.to_vec(),
        hidden: hidden.to_vec(),
        members: vec![5],
        folds,
        guards: learn::guard_ladder(),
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

fn json<T: serde::Serialize>(v: &T) -> Result<String> {
    serde_json::to_string(v).map_err(|e| Error::Failed(e.to_string()))
}

/// The trained models of the study.
pub struct Trained {
    pub models: BTreeMap<Module, Model>,
    /// The configuration each module was set up with (before selection).
    pub configs: BTreeMap<Module, TrainConfig>,
    pub train_tracks: usize,
    pub train_frames: usize,
    /// Whether any model was (re)trained.
    pub worked: bool,
}

/// Trains (with model selection) the modules whose key changed, then loads every model.
#[allow(clippy::too_many_arguments)]
pub fn stage(
    tracks: &[ProtocolTrack],
    slam_keys: &[String],
    paths: &Paths,
    scale: Scale,
    seed: u64,
    force: bool,
    jobs: usize,
    progress: &dyn Progress,
) -> Result<Trained> {
    let train: Vec<usize> = (0..tracks.len()).filter(|&i| tracks[i].split == Split::Train).collect();
    let train_key = key_of(&train.iter().map(|&i| slam_keys[i].as_str()).collect::<Vec<_>>().join(" "));
    let learned = learned();
    let mut configs: BTreeMap<Module, TrainConfig> =
        learned.iter().filter_map(|&m| module_config(m, seed).map(|c| (m, c))).collect();
    let mut model_keys = BTreeMap::new();
    for (m, c) in &configs {
        let text = format!("train v3 {train_key} {} {}", json(c)?, json(&selection_grid(*m, scale))?);
        model_keys.insert(*m, key_of(&text));
    }
    let todo: Vec<Module> =
        learned.iter().copied().filter(|m| force || !cached(&paths.model(*m), &model_keys[m])).collect();
    let mut train_frames = 0;
    let mut data = Vec::new();
    // The candidate layout the SLAM really used (its slam.toml): vehicle-axes ML features turn
    // the candidates by their offsets, so they must be the run's.
    let mut run_layout: Option<learn::CandidateLayout> = None;
    for &i in &train {
        let t = &tracks[i];
        let p = paired_run(&track_truth(&paths.track(t))?, &paths.slam(&t.spec.name), true)?;
        match (&run_layout, &p.run.layout) {
            (None, Some(x)) => run_layout = Some(x.clone()),
            (Some(a), Some(b)) if a != b => bad_input!(
                "{}: candidate layout (slam.toml) differs from the first training run's",
                paths.slam(&t.spec.name).display()
            ),
            _ => {}
        }
        train_frames += p.run.trajectory.len();
        if !todo.is_empty() {
            data.push(TrainTrack {
                name: t.spec.name.clone(),
                reference: p.reference.poses().to_vec(),
                estimate: p.run.trajectory.poses().to_vec(),
                likelihoods: p.run.likelihoods,
            });
        }
    }
    for c in configs.values_mut().filter(|c| c.spec.features.uses_likelihoods()) {
        c.layout = run_layout.clone().or(c.layout.take());
    }
    progress.start("train", todo.len());
    parallel(todo.len(), jobs, &|j| {
        let m = todo[j];
        progress.item(m.label());
        let cfg = &configs[&m];
        let tracks: Vec<TrainTrack> = if cfg.spec.features.uses_likelihoods() {
            data.clone()
        } else {
            data.iter().map(|t| TrainTrack { likelihoods: None, ..t.clone() }).collect()
        };
        let grid = selection_grid(m, scale);
        let (chosen, scores) = match &grid {
            Some(g) => learn::select(cfg, g, &tracks, &mut |_, _| {})
                .context(|| format!("model selection for {}", m.label()))?,
            None => (cfg.clone(), Vec::new()),
        };
        let model = learn::Trainer::new(chosen.clone())?.fit(&tracks).context(|| format!("training {}", m.label()))?;
        let dir = paths.model(m);
        unmark(&dir)?;
        let record = SelectionRecord { grid, scores, chosen };
        let text = serde_json::to_string_pretty(&record).map_err(|e| Error::Failed(e.to_string()))?;
        slamcorr_io::write_bytes_atomic(&dir.join("selection.json"), text.as_bytes())?;
        save_model(&dir.join("model.safetensors"), &model)?;
        mark(&dir, &model_keys[&m], &json(cfg)?)?;
        progress.advance(1);
        Ok(())
    })?;
    progress.finish();
    let mut models = BTreeMap::new();
    for &m in &learned {
        models.insert(m, load_model(&paths.model(m).join("model.safetensors"))?);
    }
    Ok(Trained { models, configs, train_tracks: train.len(), train_frames, worked: !todo.is_empty() })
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

/// The score of the configuration selection chose (the best admissible one).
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

/// The Table VI analogue: what each module is and how it was chosen, from its `selection.json`.
pub fn parameters(paths: &Paths, trained: &Trained) -> Result<Vec<Parameters>> {
    let mut out = Vec::new();
    for m in trained.configs.keys() {
        let path = paths.model(*m).join("selection.json");
        let text = slamcorr_io::read_text(&path)?;
        let record: SelectionRecord = serde_json::from_str(&text)
            .map_err(|e| Error::BadInput(format!("{}:{}: not a selection record: {e}", path.display(), e.line())))?;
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
        let ensemble = c.kind == ModelKind::Ensemble;
        out.push(Parameters {
            module: *m,
            kind: kind.into(),
            inputs: c.spec.inputs(),
            n: c.spec.n,
            k: if c.spec.features.uses_likelihoods() { c.spec.k } else { 0 },
            ml_frames: c.spec.distributions(),
            hidden: if ensemble { c.ensemble.hidden } else { 0 },
            members: if ensemble { c.ensemble.members } else { 0 },
            selection,
            gain: trained.models[m].gain.clone(),
        });
    }
    Ok(out)
}
