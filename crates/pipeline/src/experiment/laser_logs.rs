//! The laser-log section (docs/design.md §7): the SLAM on the four Freiburg bags restricted to the
//! scans of each log's corrected CARMEN log, each frame with its reference pose
//! (`SlamInput::on_reference`), then leave-one-log-out: +dS, +ML, +dSML, bias and ridge trained
//! on the other three logs' runs (model selection by `learn::select` with one fold per training
//! log), the held-out run corrected and scored against its reference (the paper's frame table)
//! and on the log's relations whose both endpoints are frames of the run. A sim-to-real row
//! applies the simulated protocol's +dSML model to each log. Runs and models are cached like the
//! tracks'; missing data gives a skipped section naming what is missing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use slamcorr_geom::{Relation, Trajectory};
use slamcorr_io::{read_slam_run, read_trajectory, write_bytes_atomic, SlamRun, TrajectoryFormat};
use slamcorr_learn::{self as learn, Model, TrainTrack};
use slamcorr_metrics::Evaluation;
use slamcorr_report::{frame_error_figure, Module, RealLog, RealScores, Results, Section, TrackInfo};
use slamcorr_slam::SlamConfig;

use super::cache::{cached, key_of, mark, unmark};
use super::evaluate::{corrected, score};
use super::jobs::parallel;
use crate::model_files::{load_model, save_model};
use crate::progress::Quiet;
use crate::slam_run::{run_slam, SlamInput};
use crate::{Context, Error, Result};

/// Each log: its name (bag and relations), and its corrected CARMEN log's.
const LOGS: [(&str, &str); 4] =
    [("aces", "aces"), ("fr079", "freiburg-079"), ("intel", "intel"), ("mit-csail", "csail")];

/// The modules trained on the other logs, in table order.
const MODULES: [Module; 5] = [Module::Ds, Module::Ml, Module::Dsml, Module::Bias, Module::Ridge];

/// The `real` key of the sim-to-real row.
pub const SIM_KEY: &str = "dsml_sim";

/// The candidate grid of each ensemble module: small (2, 1, 2 candidates × the guard ladder) so
/// that 4 held-out logs × 3 inner folds stay within the quick experiment's budget; one fold per
/// training log (leave-one-log-out inside the three).
fn grid(m: Module) -> Option<learn::SelectConfig> {
    let g = |n: &[usize], k: &[usize], ml_frames: &[usize], hidden: &[usize]| {
        super::train::grid(n, k, ml_frames, hidden, 3)
    };
    match m {
        Module::Ds => Some(g(&[3, 5], &[24], &[1], &[8])),
        Module::Ml => Some(g(&[3], &[24], &[1], &[9])),
        Module::Dsml => Some(g(&[3], &[24], &[1, 2], &[8])),
        Module::Slam | Module::Deskew | Module::Bias | Module::Ridge => None,
    }
}

/// How a log's reference associated with its scans (kept beside the cached run).
#[derive(serde::Serialize, serde::Deserialize)]
struct Associated {
    log_scans: usize,
    associated: usize,
    backward_stamps: usize,
}

/// A log's run with its reference poses at its frames.
struct LogRun {
    name: &'static str,
    key: String,
    run: SlamRun,
    reference: Trajectory,
    relations: Vec<Relation>,
    relations_path: PathBuf,
    association: Associated,
}

fn json<T: serde::Serialize>(v: &T) -> Result<String> {
    serde_json::to_string(v).map_err(|e| Error::Failed(e.to_string()))
}

/// The section; the per-log numbers go to `results.real`, the figures to `results.figures`.
/// `sim_dsml` is the simulated protocol's +dSML model (the sim-to-real row).
pub fn section(
    data: &Path,
    out: &Path,
    force: bool,
    seed: u64,
    jobs: usize,
    sim_dsml: Option<&Model>,
    results: &mut Results,
) -> Result<Section> {
    let data = data.join("freiburg");
    let out = out.join("laser");
    let mut section = Section {
        title: "Laser logs: leave-one-log-out on the four Freiburg logs, corrected-log poses as ground truth".into(),
        ..Section::default()
    };
    let inputs = |n: &str, c: &str| {
        [
            data.join("bags").join(format!("{n}.orig.bag")),
            data.join("carmen").join(format!("{c}-corrected.log.gz")),
            data.join("relations").join(format!("{n}.relations")),
        ]
    };
    let missing: Vec<String> =
        LOGS.iter().flat_map(|(n, c)| inputs(n, c)).filter(|p| !p.is_file()).map(|p| p.display().to_string()).collect();
    if !missing.is_empty() {
        section.skipped = Some(format!("laser-log data missing: {} (and {} more)", missing[0], missing.len() - 1));
        return Ok(section);
    }
    let cfg = super::slam::config_text()?;
    let size = |p: &Path| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    let keys: Vec<String> = LOGS
        .iter()
        .map(|(n, c)| {
            let [bag, reference, _] = inputs(n, c);
            key_of(&format!("laser slam v1 {n} {} {} {cfg}", size(&bag), size(&reference)))
        })
        .collect();
    parallel(LOGS.len(), jobs, &|i| {
        let (name, carmen) = LOGS[i];
        let [bag, reference, _] = inputs(name, carmen);
        let dir = out.join(name).join("slam");
        if force || !cached(&dir, &keys[i]) {
            unmark(&dir)?;
            let (input, a) = SlamInput::from_log(&bag, &Default::default())?
                .on_reference(&reference, 0.01)
                .context(|| format!("associating {} with {}", reference.display(), bag.display()))?;
            run_slam(input, SlamConfig::default(), "built-in config", &super::slam::options(), &dir, &Quiet)
                .context(|| format!("SLAM on {}", bag.display()))?;
            let assoc =
                Associated { log_scans: a.log_scans, associated: a.scans.len(), backward_stamps: a.backward_stamps };
            crate::json::write_pretty(&out.join(name).join("association.json"), &assoc)?;
            mark(&dir, &keys[i], "slamcorr slam --log BAG --reference CORRECTED-LOG, default configuration")?;
        }
        Ok(())
    })?;
    let mut logs = Vec::new();
    for (i, (name, carmen)) in LOGS.into_iter().enumerate() {
        let [_, _, relations_path] = inputs(name, carmen);
        let dir = out.join(name).join("slam");
        let run = read_slam_run(&dir, true)?;
        let reference = read_trajectory(&dir.join(slamcorr_io::slam_run::REFERENCE), TrajectoryFormat::Tum, None)?;
        let assoc_path = out.join(name).join("association.json");
        let association: Associated = serde_json::from_str(&slamcorr_io::read_text(&assoc_path)?)
            .map_err(|e| Error::BadInput(format!("{}:{}: {e}", assoc_path.display(), e.line())))?;
        let relations = slamcorr_io::read_relations(&relations_path)?;
        logs.push(LogRun { name, key: keys[i].clone(), run, reference, relations, relations_path, association });
    }
    let models = train_models(&logs, &out, force, seed, jobs)?;
    let (mut gains, mut scans, mut best_gain, mut sim) = (Vec::new(), Vec::new(), 0.0f64, Vec::new());
    for (h, log) in logs.iter().enumerate() {
        let est = &log.run.trajectory;
        let raw = score(&log.reference, est, None)?;
        let mut rows = BTreeMap::new();
        let mut real = RealLog {
            log_scans: log.association.log_scans,
            associated: log.association.associated,
            backward_stamps: log.association.backward_stamps,
            frames: log.reference.len(),
            modules: BTreeMap::new(),
        };
        real.modules.insert(Module::Slam.key().into(), real_scores(log, est, &raw)?);
        let mut dsml = None;
        for m in MODULES {
            let (c, spread) = corrected(&models[&(h, m)], log.name, est, log.run.likelihoods.as_ref(), &log.reference)?;
            let e = score(&log.reference, &c, Some(&raw))?;
            if let Some(s) = spread {
                section.spread.entry(format!("real-{}", log.name)).or_default().insert(m, s);
            }
            real.modules.insert(m.key().into(), real_scores(log, &c, &e)?);
            rows.insert(m, e);
            if m == Module::Dsml {
                dsml = Some(c);
            }
        }
        if let Some(model) = sim_dsml {
            let (c, _) = corrected(model, log.name, est, log.run.likelihoods.as_ref(), &log.reference)
                .context(|| format!("{}: the simulated protocol's +dSML model", log.name))?;
            let e = score(&log.reference, &c, Some(&raw))?;
            real.modules.insert(SIM_KEY.into(), real_scores(log, &c, &e)?);
            let sim_name = format!("real-{}-sim-trained", log.name);
            section
                .track_info
                .insert(sim_name.clone(), info(log, "laser-log, +dSML trained on the simulated protocol"));
            section.tracks.insert(sim_name, BTreeMap::from([(Module::Dsml, e)]));
        }
        let name = format!("real-{}", log.name);
        if let Some(c) = &dsml {
            let e_raw = slamcorr_metrics::frame_errors(&log.reference, est)?;
            let e_fix = slamcorr_metrics::frame_errors(&log.reference, c)?;
            let png = frame_error_figure(
                &format!("{}: per-frame errors, SLAM vs SLAM+dSML (leave-one-log-out)", log.name),
                &[("SLAM", &e_raw), ("SLAM+dSML", &e_fix)],
            )?;
            let f = format!("figures/{name}-errors.png");
            write_bytes_atomic(&out.parent().unwrap_or(&out).join(&f), &png)?;
            results.figures.push(f);
            let root = out.parent().unwrap_or(&out);
            results.figures.push(super::report::write_heading_figure(root, &name, &e_raw, &[("SLAM+dSML", &e_fix)])?);
        }
        for (key, s) in &real.modules {
            let label = Module::from_key(key).map(|m| m.label()).unwrap_or("+dSML (simulated)");
            section.relations.insert(format!("{} {label}", log.name), s.relations.clone());
        }
        let d = &real.modules[Module::Dsml.key()];
        let (lin, rot) = (d.lin.nrmse_pct.unwrap_or(f64::NAN), d.rot.nrmse_pct.unwrap_or(f64::NAN));
        best_gain = best_gain.max(100.0 - lin.min(rot));
        gains.push(format!("{} {lin:.1} / {rot:.1} %", log.name));
        scans.push(format!("{} {} of {}", log.name, real.frames, real.log_scans));
        if let Some(d) = real.modules.get(SIM_KEY) {
            let (lin, rot) = (d.lin.nrmse_pct.unwrap_or(f64::NAN), d.rot.nrmse_pct.unwrap_or(f64::NAN));
            sim.push(format!("{} {lin:.1} / {rot:.1} %", log.name));
        }
        rows.insert(Module::Slam, raw);
        section.track_info.insert(name.clone(), info(log, "laser-log, held out"));
        section.tracks.insert(name, rows);
        results.real.insert(log.name.to_string(), real);
    }
    let (root, f) = (out.parent().unwrap_or(&out), "figures/real-spread.png");
    let title = "laser logs, leave-one-log-out";
    results.figures.extend(super::report::write_spread_figure(root, f, title, &section.spread, Module::Dsml)?);
    section.description = format!(
        "Real data: the project's SLAM (default configuration) on the four Freiburg bags, restricted to the scans of each log's corrected CARMEN log \
(associated by scan content), each frame's ground truth its corrected-log pose. Leave-one-log-out: +dS, +ML, +dSML, bias and ridge are trained on the \
other three logs only, with model selection by cross-validation leaving one of those three out at a time (the simulated protocol's selection, on a \
small grid: dS n {{3, 5}}, λ 8; ML k 24, m 1, λ 9; dSML n 3, k 24, m {{1, 2}}, λ 8; ξ 5; the guard ladder); the held-out log is never seen before \
it is scored. The relation rows score each trajectory on the log's relations (Kümmerle et al. 2009) whose both endpoints are frames of the run; \
their 'published' columns are the full-log figures, for scale only. The runs see only the corrected logs' scans ({}), so on the sparse \
logs the raw SLAM runs at a low scan rate and its relation errors are far above the full-rate runs of the Freiburg section. The '(simulated)' \
rows and the *-sim-trained tables apply the simulated protocol's +dSML model unchanged. Result: +dSML NRMSE lin / rot {}: {}.",
        scans.join(", "),
        gains.join(", "),
        if best_gain < 5.0 {
            format!("no log gains more than {best_gain:.1} % in either component, so the correction does little on these logs (a few hundred to a few thousand frames per log, three logs to learn from)")
        } else {
            format!("the best gain is {best_gain:.1} % in one component")
        }
    );
    if !sim.is_empty() {
        section.description +=
            &format!(" The simulated protocol's +dSML model on the logs: NRMSE lin / rot {}.", sim.join(", "));
    }
    Ok(section)
}

/// The track info of a log's table.
fn info(log: &LogRun, split: &str) -> TrackInfo {
    let length_m = log.reference.path_lengths_m().last().copied().unwrap_or(0.0);
    TrackInfo { split: split.into(), frames: log.reference.len(), length_m, paper_table: None }
}

/// The frame errors `e` of `traj` and its relation errors on the log's relations.
fn real_scores(log: &LogRun, traj: &Trajectory, e: &Evaluation) -> Result<RealScores> {
    let r = slamcorr_metrics::relations_error(traj, &log.relations, 0.01, 0.0)
        .context(|| format!("relations {}", log.relations_path.display()))?;
    let relations = super::freiburg::relation_scores(&r, super::freiburg::published(log.name));
    Ok(RealScores { lin: e.lin, rot: e.rot, relations })
}

/// Every (held-out log, module) model, trained (with selection) on the other logs' runs when its
/// key changed, into `laser/models/<held-out>/<module>/`.
fn train_models(
    logs: &[LogRun],
    out: &Path,
    force: bool,
    seed: u64,
    jobs: usize,
) -> Result<BTreeMap<(usize, Module), Model>> {
    let layout = logs[0].run.layout.clone();
    if let Some(l) = logs.iter().find(|l| l.run.layout != layout) {
        crate::bad_input!("{}: candidate layout (slam.toml) differs from {}'s run", l.name, logs[0].name);
    }
    let mut work = Vec::new();
    for h in 0..logs.len() {
        for m in MODULES {
            let Some(mut cfg) = super::train::module_config(m, seed) else { continue };
            if cfg.spec.features.uses_likelihoods() {
                cfg.layout = layout.clone().or(cfg.layout.take());
            }
            let train: Vec<&str> = (0..logs.len()).filter(|&i| i != h).map(|i| logs[i].key.as_str()).collect();
            let key = key_of(&format!("laser train v1 {} {} {}", train.join(" "), json(&cfg)?, json(&grid(m))?));
            let dir = out.join("models").join(logs[h].name).join(m.key());
            work.push((h, m, cfg, key, dir));
        }
    }
    let todo: Vec<usize> = (0..work.len()).filter(|&j| force || !cached(&work[j].4, &work[j].3)).collect();
    parallel(todo.len(), jobs, &|j| {
        let (h, m, cfg, key, dir) = &work[todo[j]];
        let ml = cfg.spec.features.uses_likelihoods();
        let tracks: Vec<TrainTrack> = (0..logs.len())
            .filter(|i| i != h)
            .map(|i| TrainTrack {
                name: logs[i].name.into(),
                reference: logs[i].reference.poses().to_vec(),
                estimate: logs[i].run.trajectory.poses().to_vec(),
                likelihoods: logs[i].run.likelihoods.clone().filter(|_| ml),
            })
            .collect();
        let what = || format!("laser logs: {} without {}", m.label(), logs[*h].name);
        let chosen = match grid(*m) {
            Some(g) => {
                learn::select(cfg, &g, &tracks, &mut |_, _| {}).context(|| format!("model selection for {}", what()))?.0
            }
            None => cfg.clone(),
        };
        let model = learn::Trainer::new(chosen.clone())?.fit(&tracks).context(|| format!("training {}", what()))?;
        unmark(dir)?;
        save_model(&dir.join("model.safetensors"), &model)?;
        mark(dir, key, &json(&chosen)?)?;
        Ok(())
    })?;
    let mut models = BTreeMap::new();
    for (h, m, _, _, dir) in &work {
        models.insert((*h, *m), load_model(&dir.join("model.safetensors"))?);
    }
    Ok(models)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_data_skips_the_section_naming_the_first_missing_file() {
        let data = std::env::temp_dir().join(format!("slamcorr-laser-nodata-{}", std::process::id()));
        let out = data.join("out");
        let mut results = Results::default();
        let s = section(&data, &out, false, 1, 1, None, &mut results).unwrap();
        let why = s.skipped.expect("skipped without data");
        let first = data.join("freiburg").join("bags").join("aces.orig.bag");
        assert!(why.contains(&first.display().to_string()) && why.contains("and 11 more"), "{why}");
        assert!(results.real.is_empty() && results.figures.is_empty() && s.tracks.is_empty());
        assert!(!out.exists(), "nothing written for a skipped section");
    }
}
