//! `slamcorr bench sim`: scans per second of the simulator, one thread (docs/design.md §9).
//!
//! Plans a track (world, route, drive: not timed), then times the scanning of `--frames`
//! consecutive scans, `--repeats` times, and prints the median rate, in wall-clock time and in
//! the thread's own CPU time (`/proc/thread-self/schedstat`, Linux), which other processes
//! sharing the cores do not inflate.

use anyhow::Result;
use slamcorr_sim::{SensorPreset, Simulation, TrackSpec, WorldKind};

#[derive(clap::Args, Debug)]
pub struct BenchSimArgs {
    #[arg(long, default_value = "city")]
    pub world: String,
    #[arg(long, default_value = "hdl64-cut")]
    pub sensor: String,
    #[arg(long, default_value_t = 300)]
    pub frames: usize,
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
}

pub fn run(args: &BenchSimArgs) -> Result<()> {
    let world: WorldKind = args.world.parse()?;
    let sensor: SensorPreset = args.sensor.parse()?;
    let length_m = if world == WorldKind::Circuit { 9000.0 } else { 1500.0 };
    let spec = TrackSpec::new("bench", world, sensor, length_m, args.seed, None)?;
    let mut rates = Vec::new();
    let mut cpu_rates = Vec::new();
    let mut beams = 0;
    for _ in 0..args.repeats.max(1) {
        let mut sim = Simulation::new(&spec)?;
        let n = args.frames.min(sim.frames());
        let t = std::time::Instant::now();
        let cpu0 = thread_cpu_s();
        let mut checksum = 0f64;
        for k in 0..n {
            let s = sim.scan(k);
            beams = s.ranges_m.len();
            checksum += s.ranges_m.iter().filter(|r| r.is_finite()).map(|&r| r as f64).sum::<f64>();
        }
        let dt = t.elapsed().as_secs_f64();
        std::hint::black_box(checksum);
        rates.push(n as f64 / dt);
        if let (Some(a), Some(b)) = (cpu0, thread_cpu_s()) {
            cpu_rates.push(n as f64 / (b - a));
        }
    }
    rates.sort_by(f64::total_cmp);
    cpu_rates.sort_by(f64::total_cmp);
    let median = rates[rates.len() / 2];
    println!(
        "bench sim: {world} {sensor}, {beams} beams, {} scans x {} runs, one thread: median {median:.0} scans/s ({:.2} ms/scan; min {:.0}, max {:.0})",
        args.frames, rates.len(), 1000.0 / median, rates[0], rates[rates.len() - 1]
    );
    if let Some(c) = cpu_rates.get(cpu_rates.len() / 2) {
        println!("  per CPU second of this thread: median {c:.0} scans/s ({:.2} ms of CPU per scan)", 1000.0 / c);
    }
    Ok(())
}

/// CPU time this thread has run, seconds (first field of `/proc/thread-self/schedstat`, ns).
fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse::<f64>().ok().map(|ns| ns * 1e-9)
}
