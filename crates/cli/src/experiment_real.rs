//! The real-data sections of `slamcorr experiment` (DESIGN §7): KITTI (the SiMpLE LiDAR odometry
//! estimates of sequences 00–10, `data/kitti/simple_online`; +dS and the baselines trained on
//! 00–07, tested on 08–10, frame-level tables plus the KITTI segment metric before / after). A
//! section whose data is missing is returned as skipped, with the path it looked for.
//!
//! KITTI settings: mirror augmentation, n = 7, λ = 8, ξ = 5, the default drift guard, as chosen by
//! leave-one-sequence-out cross-validation on 00–07 (BENCHMARKS.md, "learn"; the learn crate's
//! KITTI acceptance test uses the same).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result};
use slamcorr_geom::Trajectory;
use slamcorr_io::{read_trajectory, write_bytes_atomic, write_trajectory, TrajectoryFormat};
use slamcorr_learn::{self as learn, Features, ModelKind, TrainConfig, TrainTrack};
use slamcorr_report::{path_figure, Module, PathSeries, Section, TrackInfo};

use crate::common::BadInput;
use crate::experiment::{cached, key_of, mark, score};

const TRAIN: [&str; 8] = ["00", "01", "02", "03", "04", "05", "06", "07"];
const TEST: [&str; 3] = ["08", "09", "10"];

fn kitti_config(m: Module, seed: u64) -> Option<TrainConfig> {
    let mut cfg = TrainConfig::paper(Features::DS);
    cfg.mirror = true;
    cfg.spec.n = 7;
    cfg.ensemble.hidden = 8;
    cfg.seed = seed;
    cfg.kind = match m {
        Module::Ds => ModelKind::Ensemble,
        Module::Bias => ModelKind::Bias,
        Module::Ridge => ModelKind::Ridge,
        _ => return None,
    };
    Some(cfg)
}

fn load(data: &Path, kind: &str, seq: &str) -> Result<Trajectory> {
    Ok(read_trajectory(&data.join(kind).join(format!("{seq}.txt")), TrajectoryFormat::Kitti, None)?)
}

/// The KITTI section; `figures` receives the names of the figures written (relative to `out`).
pub(crate) fn kitti_section(
    data: &Path,
    out: &Path,
    force: bool,
    seed: u64,
    figures: &mut Vec<String>,
) -> Result<Section> {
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
    let stamp = |p: &Path| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    let files: String = TRAIN
        .iter()
        .map(|s| {
            format!(
                "{s}:{}:{} ",
                stamp(&data.join("poses").join(format!("{s}.txt"))),
                stamp(&data.join("simple_online").join(format!("{s}.txt")))
            )
        })
        .collect();
    let modules = [Module::Ds, Module::Bias, Module::Ridge];
    let mut tracks: Option<Vec<TrainTrack>> = None;
    let mut models = BTreeMap::new();
    for m in modules {
        let Some(cfg) = kitti_config(m, seed) else { continue };
        let dir = out.join("kitti").join("models").join(m.key());
        let key = key_of(&format!("kitti train v1 {files} {}", serde_json::to_string(&cfg)?));
        let path = dir.join("model.safetensors");
        if force || !cached(&dir, &key) {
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
            let model = learn::Trainer::new(cfg.clone())
                .map_err(|e| BadInput(e.to_string()))?
                .fit(tracks.as_deref().unwrap_or(&[]))
                .with_context(|| format!("KITTI: training {}", m.label()))?;
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            write_bytes_atomic(&path, &model.to_bytes().context("serialising the model")?)?;
            mark(&dir, &key, &serde_json::to_string(&cfg)?)?;
        }
        models.insert(m, crate::correct::load_model(&path)?);
    }
    for seq in TEST {
        let gt = load(&data, "poses", seq)?;
        let est = load(&data, "simple_online", seq)?;
        if gt.len() != est.len() {
            crate::bail_input!(
                "{}: {} poses for {} ground-truth poses",
                data.join("simple_online").join(format!("{seq}.txt")).display(),
                est.len(),
                gt.len()
            );
        }
        let raw = score(&gt, &est, None)?;
        let mut rows = BTreeMap::new();
        rows.insert(Module::Slam, raw.clone());
        let mut ds_path = None;
        for (&m, model) in &models {
            let c = learn::correct(model, seq, est.poses(), None).map_err(|e| BadInput(e.to_string()))?;
            let corrected = Trajectory::new(est.stamps().to_vec(), c.iter().map(|c| c.pose).collect());
            rows.insert(m, score(&gt, &corrected, Some(&raw))?);
            if m == Module::Ds {
                let p = out.join("kitti").join("corrected").join(format!("{seq}-ds.txt"));
                if let Some(d) = p.parent() {
                    std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
                }
                write_trajectory(&p, TrajectoryFormat::Kitti, &corrected)?;
                ds_path = Some(corrected);
            }
        }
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
        }
        let length_m = gt.path_lengths_m().last().copied().unwrap_or(0.0);
        section.track_info.insert(
            name.clone(),
            TrackInfo { split: "kitti-test".into(), frames: gt.len(), length_m, paper_table: None },
        );
        section.tracks.insert(name, rows);
    }
    Ok(section)
}

/// The published absolute translational relation errors (m, mean ± std; Kümmerle et al. 2009, as
/// quoted in `data/README.md`): scan matching, RBPF (GMapping, 50 particles), graph mapping.
const FREIBURG: [(&str, [&str; 3]); 4] = [
    ("aces", ["0.173 ± 0.614", "0.060 ± 0.049", "0.044 ± 0.044"]),
    ("fr079", ["0.258 ± 0.427", "0.061 ± 0.044", "0.056 ± 0.042"]),
    ("intel", ["0.220 ± 0.296", "0.070 ± 0.083", "0.031 ± 0.026"]),
    ("mit-csail", ["0.106 ± 0.325", "0.049 ± 0.049", "0.004 ± 0.009"]),
];

/// The Freiburg section: the project's SLAM (default configuration) on the four bags, scored on
/// their ground-truth relations beside the published figures. Runs cached like the tracks'.
pub(crate) fn freiburg_section(data: &Path, out: &Path, force: bool, jobs: usize) -> Result<Section> {
    let data = data.join("freiburg");
    let mut section = Section {
        title: "Freiburg: the SLAM on the four benchmark logs, scored on their relations".into(),
        description: "The project's SLAM (default configuration, odometry from the bags) on the Freiburg logs; relation errors \
(Kümmerle et al. 2009) of the raw SLAM beside the published scan-matching, GMapping and graph-mapping figures. No correction \
model is applied (no ground-truth trajectory to train on)."
            .into(),
        ..Section::default()
    };
    let missing: Vec<String> = FREIBURG
        .iter()
        .flat_map(|(n, _)| {
            [data.join("bags").join(format!("{n}.orig.bag")), data.join("relations").join(format!("{n}.relations"))]
        })
        .filter(|p| !p.is_file())
        .map(|p| p.display().to_string())
        .collect();
    if !missing.is_empty() {
        section.skipped = Some(format!("Freiburg data missing: {} (and {} more)", missing[0], missing.len() - 1));
        return Ok(section);
    }
    let cfg = toml::to_string(&slamcorr_slam::SlamConfig::default())?;
    crate::experiment::parallel(FREIBURG.len(), jobs, &|i| {
        let name = FREIBURG[i].0;
        let bag = data.join("bags").join(format!("{name}.orig.bag"));
        let dir = out.join("freiburg").join(name);
        let key = key_of(&format!(
            "freiburg slam v1 {} {} {cfg}",
            name,
            std::fs::metadata(&bag).map(|m| m.len()).unwrap_or(0)
        ));
        if force || !cached(&dir, &key) {
            let a = crate::slam_cmd::SlamArgs::quiet_default(Some(bag.clone()), None, dir.clone());
            crate::slam_cmd::run(&a).with_context(|| format!("SLAM on {}", bag.display()))?;
            mark(&dir, &key, "slamcorr slam --log, default configuration")?;
        }
        Ok(())
    })?;
    for (name, published) in FREIBURG {
        let traj =
            read_trajectory(&out.join("freiburg").join(name).join("trajectory.tum"), TrajectoryFormat::Tum, None)?;
        let rel_path = data.join("relations").join(format!("{name}.relations"));
        let relations = slamcorr_io::read_relations(&rel_path)?;
        let r = slamcorr_metrics::relations_error(&traj, &relations, 0.01)
            .with_context(|| format!("relations {}", rel_path.display()))?;
        section.relations.insert(
            name.to_string(),
            slamcorr_report::RelationScores {
                relations: r.count,
                unmatched: r.unmatched,
                trans_abs_mean_m: r.trans_abs_m.mean,
                trans_abs_std_m: r.trans_abs_m.std,
                rot_abs_mean_deg: r.rot_abs_rad.mean.to_degrees(),
                rot_abs_std_deg: r.rot_abs_rad.std.to_degrees(),
                published: published.map(String::from),
            },
        );
    }
    Ok(section)
}
