//! `slamcorr simulate`: one simulated track, or the paper's whole protocol, written as track
//! directories (docs/design.md §5, §8) with a picture of each world and route.
//!
//! ```text
//! slamcorr simulate --world city --sensor hdl64-cut --length-m 500 --seed 7 --out DIR
//! slamcorr simulate --protocol paper --scale quick|paper --out DIR [--split S] [--jobs N] [--dry-run]
//! ```
//! A protocol run writes `DIR/{train,test,validation}/NAME/` and `DIR/protocol.csv` (one line
//! per track: split, name, world, sensor, seed, frames, length, duration).

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use indicatif::{ProgressBar, ProgressStyle};
use slamcorr_sim::{paper_protocol, Scale, SensorPreset, Simulation, Split, TrackSpec, WorldKind};

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// World to generate: city, residential, road, circuit.
    #[arg(long)]
    pub world: Option<String>,
    /// Sensor preset: hdl64-cut, ibeo-lux-x5.
    #[arg(long, default_value = "hdl64-cut")]
    pub sensor: String,
    /// Length of the drive, metres.
    #[arg(long, default_value_t = 500.0, allow_negative_numbers = true)]
    pub length_m: f64,
    /// Seed of the world, the drive and the sensor noise.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Simulate a whole protocol instead of one track: `paper`.
    #[arg(long, conflicts_with = "world")]
    pub protocol: Option<String>,
    /// Protocol scale: `quick` (a tenth of every track) or `paper`.
    #[arg(long, default_value = "quick")]
    pub scale: String,
    /// Output directory (a track directory, or the protocol's root).
    #[arg(long)]
    pub out: PathBuf,
    /// Tracks simulated at once (protocol only), 1 to 256; the output does not depend on it.
    #[arg(long, default_value_t = 1, value_parser = crate::input::count(1, crate::input::MAX_THREADS))]
    pub jobs: usize,
    /// Protocol only: simulate just this split (train, test, validation).
    #[arg(long)]
    pub split: Option<String>,
    /// Plan the tracks and print their frames and lengths without ray casting or writing.
    #[arg(long)]
    pub dry_run: bool,
}

pub fn run(args: &SimulateArgs) -> Result<()> {
    let sensor: SensorPreset = args.sensor.parse()?;
    match (&args.protocol, &args.world) {
        (Some(p), _) if p != "paper" => {
            Err(slamcorr_sim::Error::Unknown { field: "protocol", value: p.clone(), expected: "paper" })?
        }
        (Some(_), _) => run_protocol(args),
        (None, Some(w)) => {
            let world: WorldKind = w.parse()?;
            let spec = TrackSpec::new("track", world, sensor, args.length_m, args.seed, None)?;
            let name = format!("{}-{}-{}", world, sensor, args.seed);
            let spec = TrackSpec { name, ..spec };
            if args.dry_run {
                let sim = Simulation::new(&spec)?;
                println!(
                    "{}: {} frames, {:.0} m, {:.1} s",
                    spec.name,
                    sim.frames(),
                    sim.meta.length_m,
                    sim.meta.duration_s
                );
                return Ok(());
            }
            let bar = progress_bar(0);
            let meta = simulate_one(&spec, None, &args.out, &bar)?;
            bar.finish_and_clear();
            println!(
                "simulated {} ({} {}): {} frames × {} beams, {:.0} m in {:.1} s -> {}",
                meta.name,
                meta.world,
                meta.sensor,
                meta.frames,
                meta.beams,
                meta.length_m,
                meta.duration_s,
                args.out.display()
            );
            Ok(())
        }
        (None, None) => bail!("simulate needs --world NAME (city, residential, road, circuit) or --protocol paper"),
    }
}

fn progress_bar(total: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{msg:28} [{bar:40}] {pos}/{len} scans {per_sec} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// Simulates one track into `dir`, the bar counting its scans (a protocol run counts tracks).
fn simulate_one(
    spec: &TrackSpec,
    split: Option<Split>,
    dir: &Path,
    bar: &ProgressBar,
) -> Result<slamcorr_sim::TrackMeta> {
    if split.is_none() {
        bar.set_length(Simulation::new(spec)?.frames() as u64);
    }
    bar.set_message(spec.name.clone());
    Ok(slamcorr_pipeline::simulation::simulate_track(spec, split, dir, &mut || bar.inc(1))?)
}

fn run_protocol(args: &SimulateArgs) -> Result<()> {
    let scale: Scale = args.scale.parse()?;
    if args.jobs == 0 {
        Err(slamcorr_sim::Error::Invalid { field: "jobs", value: 0.0, why: "must be at least 1".into() })?
    }
    let mut tracks = paper_protocol(scale, args.seed)?;
    if let Some(only) = &args.split {
        let split =
            [Split::Train, Split::Test, Split::Validation].into_iter().find(|s| s.name() == only).ok_or_else(|| {
                slamcorr_sim::Error::Unknown {
                    field: "split",
                    value: only.clone(),
                    expected: "train, test, validation",
                }
            })?;
        tracks.retain(|t| t.split == split);
    }
    // Plan every track first (cheap): frame counts for the progress bar and the summary.
    let sims: Vec<(usize, f64, f64)> = tracks
        .iter()
        .map(|t| Simulation::new(&t.spec).map(|s| (s.frames(), s.meta.length_m, s.meta.duration_s)))
        .collect::<std::result::Result<_, _>>()?;
    let summary = |split: Split| {
        let (n, f, l) = tracks
            .iter()
            .zip(&sims)
            .filter(|(t, _)| t.split == split)
            .fold((0, 0, 0.0), |a, (_, s)| (a.0 + 1, a.1 + s.0, a.2 + s.1));
        format!("{}: {n} tracks, {f} frames, {:.2} km", split.name(), l / 1000.0)
    };
    let lines: Vec<String> = [Split::Train, Split::Test, Split::Validation]
        .into_iter()
        .filter(|&s| tracks.iter().any(|t| t.split == s))
        .map(summary)
        .collect();
    if args.dry_run {
        for (t, s) in tracks.iter().zip(&sims) {
            println!(
                "{:10} {:26} {:12} {:6} frames (target {:6}) {:7.0} m {:7.1} s",
                t.split.name(),
                t.spec.name,
                t.spec.sensor,
                s.0,
                t.target_frames,
                s.1,
                s.2
            );
        }
        for l in &lines {
            println!("{l}");
        }
        return Ok(());
    }
    let total: usize = sims.iter().map(|s| s.0).sum();
    let bar = progress_bar(total as u64);
    slamcorr_pipeline::simulation::simulate_protocol(&tracks, &args.out, args.jobs, &|| bar.inc(1))?;
    bar.finish_and_clear();
    println!("simulated the paper protocol ({}) into {}", args.scale, args.out.display());
    for l in &lines {
        println!("  {l}");
    }
    Ok(())
}
