//! The KITTI section (docs/design.md §7): the SiMpLE LiDAR odometry's published estimates of sequences
//! 00–10 (`data/kitti/simple_online`); +dS and the baselines trained on 00–07, tested on 08–10,
//! frame-level tables plus the KITTI segment metric before / after. Missing data gives a
//! skipped section with the path it looked for.
//!
//! Settings: mirror augmentation, n = 7, λ = 8, ξ = 5, the default drift guard, as chosen by
//! leave-one-sequence-out cross-validation on 00–07 (the learn crate's KITTI acceptance test
//! uses the same).

use std::collections::BTreeMap;
use std::path::Path;

use slamcorr_geom::Trajectory;
use slamcorr_io::{read_trajectory, write_bytes_atomic, write_trajectory, TrajectoryFormat};
use slamcorr_learn::{self as learn, ModelKind, TrainConfig, TrainTrack};
use slamcorr_report::{path_figure, Module, PathSeries, Section, TrackInfo};

use super::cache::{cached, key_of, mark, unmark};
use super::evaluate::{corrected, score};
use crate::model_files::{load_model, save_model};
use crate::{bad_input, Context, Error, Result};

const TRAIN: [&str; 8] = ["00", "01", "02", "03", "04", "05", "06", "07"];
const TEST: [&str; 3] = ["08", "09", "10"];

fn kitti_config(m: Module, seed: u64) -> Option<TrainConfig> {
    let kind = match m {
        Module::Ds => ModelKind::Ensemble,
        Module::Bias => ModelKind::Bias,
        Module::Ridge => ModelKind::Ridge,
        _ => return None,
    };
    // The +dS default: mirror augmentation, n = 7, λ = 8, ξ = 5, the default drift guard.
    Some(TrainConfig { kind, seed, ..TrainConfig::default() })
}

fn load(data: &Path, kind: &str, seq: &str) -> Result<Trajectory> {
    Ok(read_trajectory(&data.join(kind).join(format!("{seq}.txt")), TrajectoryFormat::Kitti, None)?)
}

/// The KITTI section; `figures` receives the names of the figures written (relative to `out`).
pub fn section(data: &Path, out: &Path, force: bool, seed: u64, figures: &mut Vec<String>) -> Result<Section> {
    let data = data.join("kitti");
    let mut section = Section {
        title: "KITTI odometry: SiMpLE estimates, +dS trained on 00–07, tested on 08–10".into(),
        description: "Real data: the SiMpLE LiDAR odometry's published estimates (one pose per ground-truth frame), projected to the plane. \
+dS (mirror augmentation, n = 7, λ = 8, ξ = 5, chosen by leave-one-sequence-out CV on 00–07) and the baselines on the same dS inputs are trained on 00–07 only. \
No likelihoods exist for these estimates, so there are no +ML / +dSML rows. The KITTI t_err / r_err columns are the benchmark's segment metric."
            .into(),
        ..Section::default()
    };
    let d = &data;
    let missing: Vec<String> = ["poses", "simple_online"]
        .iter()
        .flat_map(|k| TRAIN.iter().chain(&TEST).map(move |s| d.join(k).join(format!("{s}.txt"))))
        .filter(|p| !p.is_file())
        .map(|p| p.display().to_string())
        .collect();
    if !missing.is_empty() {
        section.skipped = Some(format!("KITTI data missing: {} (and {} more)", missing[0], missing.len() - 1));
        return Ok(section);
    }
    let size = |p: &Path| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    let files: String = TRAIN
        .iter()
        .map(|s| {
            let gt = size(&data.join("poses").join(format!("{s}.txt")));
            let est = size(&data.join("simple_online").join(format!("{s}.txt")));
            format!("{s}:{gt}:{est} ")
        })
        .collect();
    let mut tracks: Option<Vec<TrainTrack>> = None;
    let mut models = BTreeMap::new();
    for m in [Module::Ds, Module::Bias, Module::Ridge] {
        let Some(cfg) = kitti_config(m, seed) else { continue };
        let dir = out.join("kitti").join("models").join(m.key());
        let cfg_json = serde_json::to_string(&cfg).map_err(|e| Error::Failed(e.to_string()))?;
        let key = key_of(&format!("kitti train v1 {files} {cfg_json}"));
        let path = dir.join("model.safetensors");
        if force || !cached(&dir, &key) {
            unmark(&dir)?;
            if tracks.is_none() {
                let mut v = Vec::new();
                for s in TRAIN {
                    v.push(TrainTrack {
                        name: s.into(),
                        reference: load(&data, "poses", s)?.poses().to_vec(),
                        estimate: load(&data, "simple_online", s)?.poses().to_vec(),
                        likelihoods: None,
                    });
                }
                tracks = Some(v);
            }
            let model = learn::Trainer::new(cfg.clone())?
                .fit(tracks.as_deref().unwrap_or(&[]))
                .context(|| format!("KITTI: training {}", m.label()))?;
            save_model(&path, &model)?;
            mark(&dir, &key, &cfg_json)?;
        }
        models.insert(m, load_model(&path)?);
    }
    for seq in TEST {
        let gt = load(&data, "poses", seq)?;
        let est = load(&data, "simple_online", seq)?;
        if gt.len() != est.len() {
            bad_input!(
                "{}: {} poses for {} ground-truth poses",
                data.join("simple_online").join(format!("{seq}.txt")).display(),
                est.len(),
                gt.len()
            );
        }
        let raw = score(&gt, &est, None)?;
        let mut rows = BTreeMap::new();
        let mut ds_path = None;
        for (&m, model) in &models {
            let (c, spread) = corrected(model, seq, &est, None, &gt)?;
            rows.insert(m, score(&gt, &c, Some(&raw))?);
            if let Some(s) = spread {
                section.spread.entry(format!("kitti-{seq}")).or_default().insert(m, s);
            }
            if m == Module::Ds {
                let p = out.join("kitti").join("corrected").join(format!("{seq}-ds.txt"));
                write_trajectory(&p, TrajectoryFormat::Kitti, &c)?;
                ds_path = Some(c);
            }
        }
        rows.insert(Module::Slam, raw);
        let name = format!("kitti-{seq}");
        if let Some(c) = ds_path {
            let pts = |t: &Trajectory| t.poses().iter().map(|p| (p.x, p.y)).collect::<Vec<_>>();
            let series = vec![
                PathSeries { name: "ground truth".into(), points: pts(&gt) },
                PathSeries { name: "SiMpLE".into(), points: pts(&est) },
                PathSeries { name: "SiMpLE+dS".into(), points: pts(&c) },
            ];
            let f = format!("figures/{name}-paths.png");
            write_bytes_atomic(&out.join(&f), &path_figure(&format!("KITTI {seq}: paths (x, y in m)"), &series)?)?;
            figures.push(f);
            let (e_raw, e_ds) = (slamcorr_metrics::frame_errors(&gt, &est)?, slamcorr_metrics::frame_errors(&gt, &c)?);
            figures.push(super::report::write_heading_figure(out, &name, &e_raw, &[("SiMpLE+dS", &e_ds)])?);
        }
        let length_m = gt.path_lengths_m().last().copied().unwrap_or(0.0);
        section.track_info.insert(
            name.clone(),
            TrackInfo { split: "kitti-test".into(), frames: gt.len(), length_m, paper_table: None },
        );
        section.tracks.insert(name, rows);
    }
    let f = "figures/kitti-spread.png";
    figures.extend(super::report::write_spread_figure(out, f, "KITTI 08–10", &section.spread, Module::Ds)?);
    Ok(section)
}
