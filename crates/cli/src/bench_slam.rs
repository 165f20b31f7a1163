//! `slamcorr bench slam`: scans per second of the SLAM (docs/design.md §9), one thread, 845 candidates ×
//! 1080 beams and × 4000 beams, on the fixed built-in scene (`slamcorr_slam::scene::Scene::hall`).
//! The timing is [`slamcorr_pipeline::bench::slam`]'s; `--json` writes the figures.

use std::path::PathBuf;

use anyhow::Context;

#[derive(clap::Args, Debug)]
pub struct BenchSlamArgs {
    /// Write the figures as JSON here (atomically).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Runs per figure (the median is reported), 1 to 1000.
    #[arg(long, default_value_t = 5, value_parser = crate::input::count(1, 1000))]
    pub runs: usize,
}

pub fn run(args: &BenchSlamArgs) -> anyhow::Result<()> {
    let figures = slamcorr_pipeline::bench::slam::run(args.runs)?;
    let mut json = serde_json::Map::new();
    for (key, value) in &figures {
        if !key.contains("_per_cpu_s") {
            let cpu = figures.iter().find(|(k, _)| *k == key.replace("_per_s", "_per_cpu_s")).map_or(f64::NAN, |f| f.1);
            println!("{key}: {value:.0} (per CPU second: {cpu:.0})");
        }
        json.insert(key.clone(), serde_json::json!(value));
    }
    json.insert("candidates".into(), serde_json::json!(845));
    json.insert("threads".into(), serde_json::json!(1));
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&serde_json::Value::Object(json))? + "\n";
        slamcorr_io::write_bytes_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
