//! The Freiburg section (docs/design.md §7): the SLAM (default configuration, odometry from the bags) on
//! the four benchmark logs, scored on their ground-truth relations (Kümmerle et al. 2009) beside
//! the published scan-matching, GMapping and graph-mapping figures. Runs cached like the tracks'.

use std::path::Path;

use slamcorr_io::{read_trajectory, TrajectoryFormat};
use slamcorr_report::{RelationScores, Section};
use slamcorr_slam::SlamConfig;

use super::cache::{cached, key_of, mark, unmark};
use super::jobs::parallel;
use crate::progress::Quiet;
use crate::slam_run::{run_slam, SlamInput};
use crate::{Context, Result};

/// The published absolute translational relation errors (m, mean ± std; Kümmerle et al. 2009, as
/// quoted in `data/README.md`): scan matching, RBPF (GMapping, 50 particles), graph mapping.
const FREIBURG: [(&str, [&str; 3]); 4] = [
    ("aces", ["0.173 ± 0.614", "0.060 ± 0.049", "0.044 ± 0.044"]),
    ("fr079", ["0.258 ± 0.427", "0.061 ± 0.044", "0.056 ± 0.042"]),
    ("intel", ["0.220 ± 0.296", "0.070 ± 0.083", "0.031 ± 0.026"]),
    ("mit-csail", ["0.106 ± 0.325", "0.049 ± 0.049", "0.004 ± 0.009"]),
];

/// The report's row of relation errors `r`, beside the `published` ones.
pub fn relation_scores(r: &slamcorr_metrics::RelationsResult, published: [&str; 3]) -> RelationScores {
    RelationScores {
        relations: r.count,
        unmatched: r.unmatched,
        trans_abs_mean_m: r.trans_abs_m.mean,
        trans_abs_std_m: r.trans_abs_m.std,
        rot_abs_mean_deg: r.rot_abs_rad.mean.to_degrees(),
        rot_abs_std_deg: r.rot_abs_rad.std.to_degrees(),
        published: published.map(String::from),
    }
}

/// The published relation errors of a log (scan matching, GMapping, graph mapping), or dashes.
pub fn published(log: &str) -> [&'static str; 3] {
    FREIBURG.iter().find(|(n, _)| *n == log).map_or(["–"; 3], |(_, p)| *p)
}

/// The Freiburg section; missing data gives a skipped section naming what is missing.
pub fn section(data: &Path, out: &Path, force: bool, jobs: usize) -> Result<Section> {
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
    let cfg = super::slam::config_text()?;
    parallel(FREIBURG.len(), jobs, &|i| {
        let name = FREIBURG[i].0;
        let bag = data.join("bags").join(format!("{name}.orig.bag"));
        let dir = out.join("freiburg").join(name);
        let size = std::fs::metadata(&bag).map(|m| m.len()).unwrap_or(0);
        let key = key_of(&format!("freiburg slam v1 {name} {size} {cfg}"));
        if force || !cached(&dir, &key) {
            unmark(&dir)?;
            let input = SlamInput::from_log(&bag, &Default::default())?;
            run_slam(input, SlamConfig::default(), "built-in config", &super::slam::options(), &dir, &Quiet)
                .context(|| format!("SLAM on {}", bag.display()))?;
            mark(&dir, &key, "slamcorr slam --log, default configuration")?;
        }
        Ok(())
    })?;
    for (name, published) in FREIBURG {
        let traj =
            read_trajectory(&out.join("freiburg").join(name).join("trajectory.tum"), TrajectoryFormat::Tum, None)?;
        let rel_path = data.join("relations").join(format!("{name}.relations"));
        let relations = slamcorr_io::read_relations(&rel_path)?;
        let r = slamcorr_metrics::relations_error(&traj, &relations, 0.01, 0.0)
            .context(|| format!("relations {}", rel_path.display()))?;
        section.relations.insert(name.to_string(), relation_scores(&r, published));
    }
    Ok(section)
}
