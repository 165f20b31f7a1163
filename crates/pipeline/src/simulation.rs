//! A simulated track into a track directory (DESIGN §5, §8): what `slamcorr simulate` does for
//! each track and the study's simulation stage calls. Writes `world.png` (the world and the
//! route) beside the track files.

use std::collections::BTreeMap;
use std::path::Path;

use slamcorr_geom::Trajectory;
use slamcorr_sim::{render_png, Simulation, Split, TrackMeta, TrackSpec};

use crate::Result;

/// Simulates `spec` (tagged with its protocol `split`, if any) into `dir`; `on_scan` is called
/// after every scan. Returns the track's metadata.
pub fn simulate_track(
    spec: &TrackSpec,
    split: Option<Split>,
    dir: &Path,
    on_scan: &mut dyn FnMut(),
) -> Result<TrackMeta> {
    let sim = Simulation::new(spec)?;
    let (track, world) = sim.run(&mut |_| on_scan());
    let m = &track.meta;
    let mut extra = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        extra.insert(k.to_string(), v);
    };
    put("name", m.name.clone());
    put("world", m.world.to_string());
    if let Some(s) = split {
        put("split", s.name().to_string());
    }
    put("length_m", format!("{:.3}", m.length_m));
    put("duration_s", format!("{:.3}", m.duration_s));
    put("cruise_mps", format!("{:.3}", m.cruise_mps));
    put("stops", m.stops.to_string());
    put("movers", m.movers.to_string());
    put("segments", m.segments.to_string());
    put("groundtruth_frame", "rear axle, at each scan's stamp (start of its sweep)".to_string());
    let mut odom = Trajectory::with_capacity(track.odometry.len());
    for o in &track.odometry {
        odom.push(o.stamp_s, o.odom_from_robot);
    }
    let io_track = slamcorr_io::Track {
        meta: slamcorr_io::TrackMeta {
            sensor: m.sensor.to_string(),
            rate_hz: m.rate_hz,
            source: format!("simulate {}", m.world),
            seed: Some(m.seed),
            extra,
        },
        scans: track.scans,
        ground_truth: Some(track.groundtruth),
        odometry: Some(odom),
    };
    let png = render_png(&world, io_track.ground_truth.as_ref().unwrap_or(&Trajectory::default()), 1600)?;
    slamcorr_io::write_bytes_atomic(&dir.join("world.png"), &png)?;
    slamcorr_io::write_track(dir, &io_track)?;
    Ok(track.meta)
}
