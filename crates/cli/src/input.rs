//! The user's input as every subcommand meets it: input errors and their exit code, the format of
//! a trajectory file, loading trajectories.

use anyhow::Result;
use slamcorr_geom::Trajectory;
use slamcorr_io::{read_trajectory, TrajectoryFormat};
use std::path::{Path, PathBuf};

/// A problem with the user's input found by the CLI itself (not by a reader): exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Shorthand: `bail_input!("{}: ...", path.display())` returns a [`BadInput`].
#[macro_export]
macro_rules! bail_input {
    ($($arg:tt)*) => { return Err($crate::input::BadInput(format!($($arg)*)).into()) };
}

/// 2 for bad input anywhere in the chain, 1 otherwise.
pub fn exit_code(err: &anyhow::Error) -> u8 {
    for cause in err.chain() {
        if let Some(io) = cause.downcast_ref::<slamcorr_io::Error>() {
            return if io.is_bad_input() { 2 } else { 1 };
        }
        if let Some(p) = cause.downcast_ref::<slamcorr_pipeline::Error>() {
            return if p.is_bad_input() { 2 } else { 1 };
        }
        // A metric's error is always about the user's inputs (each names its metric).
        if cause.is::<BadInput>() || cause.is::<slamcorr_sim::Error>() || cause.is::<slamcorr_metrics::Error>() {
            return 2;
        }
    }
    1
}

/// The format of `path`: the explicit one, else the shared `--format`, else from the extension.
pub fn resolve_format(
    path: &Path,
    explicit: Option<TrajectoryFormat>,
    shared: Option<TrajectoryFormat>,
    flag: &str,
) -> Result<TrajectoryFormat> {
    if let Some(f) = explicit.or(shared) {
        return Ok(f);
    }
    match TrajectoryFormat::from_extension(path) {
        Some(f) => Ok(f),
        None => bail_input!(
            "{}: cannot tell the trajectory format from the extension; give {flag} (tum, kitti or csv)",
            path.display()
        ),
    }
}

/// A trajectory file with its resolved format.
pub struct Loaded {
    pub path: PathBuf,
    pub format: TrajectoryFormat,
    pub trajectory: Trajectory,
}

pub fn load(path: &Path, format: TrajectoryFormat, times: Option<&Path>) -> Result<Loaded> {
    let times = times.filter(|_| format == TrajectoryFormat::Kitti);
    let trajectory = read_trajectory(path, format, times)?;
    Ok(Loaded { path: path.to_path_buf(), format, trajectory })
}

/// `p` with `.`, `..` and links resolved: an existing path itself, a path that does not exist
/// yet through its parent; `None` when neither resolves (its parent is missing too).
pub(crate) fn resolved(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = p.canonicalize() {
        return Some(c);
    }
    let name = p.file_name()?;
    let parent = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    Some(parent.canonicalize().ok()?.join(name))
}

/// Refuses a command whose output (file or directory) is one of its inputs, however spelled
/// (`P`, `./P`, a link): writing it would destroy the input. Checked before anything is read or
/// written; `-` (standard output) is never an input.
pub fn refuse_overwrite(outputs: &[Option<&Path>], inputs: &[Option<&Path>]) -> Result<()> {
    for out in outputs.iter().flatten().filter(|o| o.as_os_str() != "-") {
        let Some(o) = resolved(out) else { continue };
        for input in inputs.iter().flatten() {
            if resolved(input).as_ref() == Some(&o) {
                bail_input!(
                    "{}: the output is also an input ({}); nothing written, choose another output",
                    out.display(),
                    input.display()
                );
            }
        }
    }
    Ok(())
}

/// Most threads (or jobs) a command starts: more than this is a typo, not a machine (each thread
/// is an OS thread with its own stack; the results never depend on the count).
pub const MAX_THREADS: u64 = 256;

/// Parser of a count argument in `min..=max`: anything else is a usage error (exit 2) naming the
/// flag and the range, before any work starts.
pub fn count(min: u64, max: u64) -> clap::builder::RangedU64ValueParser<usize> {
    clap::builder::RangedU64ValueParser::<usize>::new().range(min..=max)
}
