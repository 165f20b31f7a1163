//! Pictures of what a sensor sees: `cargo run --release -p slamcorr-sim --example look --
//! WORLD SENSOR FRAME OUT_PREFIX` writes OUT_PREFIX-world.png and OUT_PREFIX-scan.png.
use slamcorr_sim::{render_png, render_scan_png, SensorPreset, Simulation, TrackSpec, WorldKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 5 {
        return Err("usage: look WORLD SENSOR FRAME OUT_PREFIX".into());
    }
    let world: WorldKind = a[1].parse()?;
    let sensor: SensorPreset = a[2].parse()?;
    let frame: usize = a[3].parse()?;
    let spec = TrackSpec::new("look", world, sensor, 600.0, 7, None)?;
    let mut sim = Simulation::new(&spec)?;
    let scan = (0..=frame.min(sim.frames() - 1)).map(|k| sim.scan(k)).last().ok_or("no frames")?;
    std::fs::write(format!("{}-world.png", a[4]), render_png(&sim.world, &sim.groundtruth(), 1200)?)?;
    std::fs::write(format!("{}-scan.png", a[4]), render_scan_png(&scan, 45.0, 900)?)?;
    Ok(())
}
