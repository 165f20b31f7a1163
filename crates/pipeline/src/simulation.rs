//! A simulated track into a track directory (docs/design.md §5, §8): what `slamcorr simulate` does for
//! each track and the study's simulation stage calls. Writes `world.png` (the world and the
//! route) beside the track files.

use std::collections::BTreeMap;
use std::path::Path;

use slamcorr_geom::Trajectory;
use slamcorr_sim::{render_png, Simulation, Split, TrackMeta, TrackSpec};

use crate::{Context, Result};

/// Simulates `spec` (tagged with its protocol `split`, if any) into `dir`; `on_scan` is called
/// after every scan. Returns the track's metadata.
pub fn simulate_track(
    spec: &TrackSpec,
    split: Option<Split>,
    dir: &Path,
    on_scan: &mut dyn FnMut(),
) -> Result<TrackMeta> {
    // Scan by scan into the track directory: a long drive never holds its scans in memory.
    let mut sim = Simulation::new(spec)?;
    let frames = sim.frames();
    let mut writer = slamcorr_io::TrackWriter::create(dir, frames)?;
    for k in 0..frames {
        writer.push(&sim.scan(k))?;
        on_scan();
    }
    let groundtruth = sim.groundtruth();
    let m = &sim.meta;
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
    let mut odom = Trajectory::with_capacity(sim.odometry().len());
    for o in sim.odometry() {
        odom.push(o.stamp_s, o.odom_from_robot);
    }
    let meta = slamcorr_io::TrackMeta {
        sensor: m.sensor.to_string(),
        rate_hz: m.rate_hz,
        source: format!("simulate {}", m.world),
        seed: Some(m.seed),
        extra,
    };
    let png = render_png(&sim.world, &groundtruth, 1600)?;
    writer.finish(&meta, Some(&groundtruth), Some(&odom), &[(slamcorr_io::track::WORLD_PNG, &png)])?;
    Ok(sim.meta)
}

/// Every track of a protocol into `out/<split>/<name>` on `jobs` threads (`on_scan` after every
/// scan of any track), then `out/protocol.csv`: one line per track (split, name, world, sensor,
/// seed, frames, length, duration). Each track directory appears whole (`slamcorr_io::OutputDir`);
/// `protocol.csv`, written last, says that the protocol is complete: an earlier one is removed
/// first, so a killed run leaves none.
pub fn simulate_protocol(
    tracks: &[slamcorr_sim::ProtocolTrack],
    out: &Path,
    jobs: usize,
    on_scan: &(dyn Fn() + Sync),
) -> Result<()> {
    let csv_path = out.join("protocol.csv");
    slamcorr_io::remove_stale_temporaries(out, 2)?;
    if csv_path.exists() {
        std::fs::remove_file(&csv_path)
            .map_err(|e| crate::Error::Failed(format!("removing {}: {e}", csv_path.display())))?;
    }
    let metas: Vec<std::sync::Mutex<Option<TrackMeta>>> = tracks.iter().map(|_| Default::default()).collect();
    crate::experiment::jobs::parallel(tracks.len(), jobs, &|i| {
        let t = &tracks[i];
        let dir = out.join(t.split.name()).join(&t.spec.name);
        let meta = simulate_track(&t.spec, Some(t.split), &dir, &mut || on_scan())
            .context(|| format!("track {}", t.spec.name))?;
        *metas[i].lock().map_err(|_| crate::Error::Failed("a simulation thread panicked".into()))? = Some(meta);
        Ok(())
    })?;
    let mut csv = String::from("split,name,world,sensor,seed,frames,length_m,duration_s\n");
    for (t, m) in tracks.iter().zip(metas) {
        let m = m
            .into_inner()
            .ok()
            .flatten()
            .ok_or_else(|| crate::Error::Failed(format!("{}: not simulated", t.spec.name)))?;
        csv.push_str(&format!(
            "{},{},{},{},{},{},{:.3},{:.3}\n",
            t.split.name(),
            t.spec.name,
            t.spec.world,
            t.spec.sensor,
            t.spec.seed,
            m.frames,
            m.length_m,
            m.duration_s
        ));
    }
    slamcorr_io::write_bytes_atomic(&csv_path, csv.as_bytes())?;
    Ok(())
}
