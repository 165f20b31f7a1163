//! `slamcorr bench sim`: scans per second of the simulator, one thread (docs/design.md §9). The timing is
//! [`slamcorr_pipeline::bench::sim`]'s; this prints the medians.

use anyhow::Result;
use slamcorr_sim::{SensorPreset, WorldKind};

#[derive(clap::Args, Debug)]
pub struct BenchSimArgs {
    #[arg(long, default_value = "city")]
    pub world: String,
    #[arg(long, default_value = "hdl64-cut")]
    pub sensor: String,
    /// Scans timed per run, 1 to 100000 (at most the planned track's).
    #[arg(long, default_value_t = 300, value_parser = crate::input::count(1, 100_000))]
    pub frames: usize,
    /// Runs (the median is reported), 1 to 1000.
    #[arg(long, default_value_t = 5, value_parser = crate::input::count(1, 1000))]
    pub repeats: usize,
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
}

pub fn run(args: &BenchSimArgs) -> Result<()> {
    let world: WorldKind = args.world.parse()?;
    let sensor: SensorPreset = args.sensor.parse()?;
    let r = slamcorr_pipeline::bench::sim::run(world, sensor, args.frames, args.repeats, args.seed)?;
    let (rates, beams) = (&r.wall, r.beams);
    let median = rates[rates.len() / 2];
    println!(
        "bench sim: {world} {sensor}, {beams} beams, {} scans x {} runs, one thread: median {median:.0} scans/s ({:.2} ms/scan; min {:.0}, max {:.0})",
        args.frames, rates.len(), 1000.0 / median, rates[0], rates[rates.len() - 1]
    );
    if let Some(c) = r.cpu.get(r.cpu.len() / 2) {
        println!("  per CPU second of this thread: median {c:.0} scans/s ({:.2} ms of CPU per scan)", 1000.0 / c);
    }
    Ok(())
}
