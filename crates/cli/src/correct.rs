//! `slamcorr correct`: applies a trained model to a raw SLAM output (paper eq. 3, docs/design.md §3) and
//! writes the corrected trajectory in the input's format, one pose per input pose (the first
//! frames, before the model's inputs exist, are passed through uncorrected). `--spread FILE` also
//! writes the ensemble spread of each corrected frame's correction (`slamcorr_io::spread`: the
//! uncorrected first frames have no line).

use crate::bail_input;
use crate::input::{load, resolve_format, resolved, BadInput};
use anyhow::Result;
use clap::Args;
use slamcorr_geom::Trajectory;
use slamcorr_io::{write_spread, write_trajectory, FrameSpread, TrajectoryFormat};
use slamcorr_learn::{self as learn, Features};
use std::path::PathBuf;

#[derive(Args)]
pub struct CorrectArgs {
    /// Model file written by `slamcorr train`.
    #[arg(long, value_name = "MODEL")]
    model: PathBuf,
    /// Format of the estimate (default: from its extension); also the output's format.
    #[arg(long, value_name = "F")]
    format: Option<TrajectoryFormat>,
    /// Raw SLAM estimate (dS models).
    #[arg(long, value_name = "FILE", conflicts_with = "run", required_unless_present = "run")]
    est: Option<PathBuf>,
    /// `slamcorr slam` output directory (any model; ML models need its likelihoods).
    #[arg(long, value_name = "DIR")]
    run: Option<PathBuf>,
    /// Corrected trajectory to write.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Also write the ensemble spread of each corrected frame's correction: `stamp_s spread_x_m
    /// spread_y_m spread_theta_rad` a line (the uncorrected first frames have none).
    #[arg(long, value_name = "FILE")]
    spread: Option<PathBuf>,
}

pub fn run(args: &CorrectArgs) -> Result<()> {
    let run_files = args.run.as_deref().map(slamcorr_io::slam_run::run_files).unwrap_or_default();
    let mut inputs = vec![Some(args.model.as_path()), args.est.as_deref(), args.run.as_deref()];
    inputs.extend(run_files.iter().map(|p| Some(p.as_path())));
    crate::input::refuse_overwrite(&[Some(&args.out), args.spread.as_deref()], &inputs)?;
    if let Some(spread) = args.spread.as_deref().filter(|s| resolved(s).is_some() && resolved(s) == resolved(&args.out))
    {
        bail_input!("{}: --spread and --out name the same file; nothing written, give two", spread.display());
    }
    let model = slamcorr_pipeline::model_files::load_model(&args.model)?;
    let (name, est, format, likelihoods, layout) = match (&args.est, &args.run) {
        (Some(est), None) => {
            let f = resolve_format(est, None, args.format, "--format")?;
            (est.clone(), load(est, f, None)?.trajectory, f, None, None)
        }
        (None, Some(dir)) => {
            let r = slamcorr_io::read_slam_run(dir, model.spec.features.uses_likelihoods())?;
            (
                dir.join(slamcorr_io::slam_run::TRAJECTORY),
                r.trajectory,
                args.format.unwrap_or(TrajectoryFormat::Tum),
                r.likelihoods,
                r.layout,
            )
        }
        _ => bail_input!("give --est FILE or --run DIR"),
    };
    // The data offers dS always, and ML when it carries likelihoods: refuse what the model
    // cannot use with a message naming both.
    let offered = if model.spec.features.uses_likelihoods() && likelihoods.is_some() {
        model.spec.features
    } else {
        Features::DS
    };
    model
        .check_compatible(offered, layout.as_ref())
        .map_err(|e| BadInput(format!("{}: {e} (input {})", args.model.display(), name.display())))?;
    let out = learn::correct(&model, &name.display().to_string(), est.poses(), likelihoods.as_ref())
        .map_err(|e| BadInput(e.to_string()))?;
    if let Some(t) = out.iter().position(|c| !c.pose.is_finite()) {
        bail_input!(
            "{}: the correction of frame {t} is not finite (model {}); nothing written",
            name.display(),
            args.model.display()
        );
    }
    let corrected = Trajectory::new(est.stamps().to_vec(), out.iter().map(|c| c.pose).collect());
    write_trajectory(&args.out, format, &corrected)?;
    if let Some(path) = &args.spread {
        let spreads: Vec<FrameSpread> = est
            .stamps()
            .iter()
            .zip(&out)
            .filter(|(_, c)| c.corrected)
            .map(|(&stamp_s, c)| FrameSpread {
                stamp_s,
                x_m: c.uncertainty.x,
                y_m: c.uncertainty.y,
                theta_rad: c.uncertainty.theta,
            })
            .collect();
        write_spread(path, &spreads)?;
    }
    let n = out.iter().filter(|c| c.corrected).count();
    let spread_rad = out.iter().filter(|c| c.corrected).map(|c| c.uncertainty.theta).sum::<f64>() / n.max(1) as f64;
    println!(
        "corrected {n} of {} frames of {} with the {} model (mean ensemble spread of the heading correction {:.2e} rad) -> {}",
        out.len(),
        name.display(),
        model.spec.features,
        spread_rad,
        args.out.display()
    );
    if let Some(path) = &args.spread {
        println!("spread of the {n} corrected frames -> {}", path.display());
    }
    Ok(())
}
