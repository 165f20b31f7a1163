//! The simulator's scans per second (`slamcorr bench sim`), one thread (docs/design.md §9).
//!
//! Plans a track (world, route, drive: not timed), then times the scanning of `--frames`
//! consecutive scans, `--repeats` times, and prints the median rate, in wall-clock time and in
//! the thread's own CPU time (`/proc/thread-self/schedstat`, Linux), which other processes
//! sharing the cores do not inflate.

use slamcorr_sim::{SensorPreset, Simulation, TrackSpec, WorldKind};

use super::clock::thread_cpu_s;
use crate::Result;

/// What [`run`] measured: beams per scan, scans per wall-clock second of each repeat (sorted) and
/// per CPU second of the thread.
pub struct SimRates {
    pub beams: usize,
    pub wall: Vec<f64>,
    pub cpu: Vec<f64>,
}

/// Times the scanning of `frames` consecutive scans of a planned track, `repeats` times.
pub fn run(world: WorldKind, sensor: SensorPreset, frames: usize, repeats: usize, seed: u64) -> Result<SimRates> {
    let length_m = if world == WorldKind::Circuit { 9000.0 } else { 1500.0 };
    let spec = TrackSpec::new("bench", world, sensor, length_m, seed, None)?;
    let mut rates = Vec::new();
    let mut cpu_rates = Vec::new();
    let mut beams = 0;
    for _ in 0..repeats.max(1) {
        let mut sim = Simulation::new(&spec)?;
        let n = frames.min(sim.frames());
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
    Ok(SimRates { beams, wall: rates, cpu: cpu_rates })
}
