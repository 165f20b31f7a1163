//! Atomic output (docs/design.md §8). A file is written to a temporary sibling `.NAME.PID.tmp`
//! and renamed into place ([`write_atomic`]). A directory (a SLAM run, a track) is written into a
//! temporary sibling `.NAME.tmp-PID`, closed by `manifest.toml` (every file and its size in
//! bytes) and renamed into place ([`OutputDir`]); a previous complete directory is moved aside to
//! `.NAME.old-PID` just before and deleted just after, so a kill at any moment leaves the new
//! output, the previous one, or (between two renames) the previous one aside, which the next
//! write puts back. Readers check the manifest ([`check_manifest`]). The temporaries of a killed
//! run (their pid no longer alive) are removed by the next write of the same output, or by
//! [`remove_stale_temporaries`]; an error removes its own.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The file that closes a directory output: every file of the directory and its size.
pub const MANIFEST: &str = "manifest.toml";

/// The temporary sibling a write goes to before the rename.
pub(crate) fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Temporary {
    /// `.NAME.PID.tmp`: a file being written.
    File,
    /// `.NAME.tmp-PID`: a directory being written.
    Staging,
    /// `.NAME.old-PID`: the previous directory, moved aside for the moment of the replacement.
    Aside,
}

/// `(NAME, kind, PID)` of one of our temporary names.
fn parse_temporary(entry: &str) -> Option<(&str, Temporary, u32)> {
    let rest = entry.strip_prefix('.')?;
    let (head, last) = rest.rsplit_once('.')?;
    let (base, kind, pid) = if last == "tmp" {
        let (base, pid) = head.rsplit_once('.')?;
        (base, Temporary::File, pid)
    } else if let Some(pid) = last.strip_prefix("tmp-") {
        (head, Temporary::Staging, pid)
    } else if let Some(pid) = last.strip_prefix("old-") {
        (head, Temporary::Aside, pid)
    } else {
        return None;
    };
    let pid_ok = !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit());
    (!base.is_empty() && pid_ok).then_some((base, kind, pid.parse().ok()?))
}

/// Whether process `pid` may still be writing (our own pid always is).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        false
    }
}

/// Removes the temporaries of dead processes in `dir` (of the output `only`, when given): files
/// and staging directories are deleted; a directory moved aside is put back when its output is
/// missing (the kill came between the two renames), else deleted. Returns how many went.
fn sweep(dir: &Path, only: Option<&str>) -> std::io::Result<usize> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    let mut removed = 0;
    for entry in entries {
        let entry = entry?;
        let file_name = entry.file_name();
        let Some((base, kind, pid)) = file_name.to_str().and_then(parse_temporary) else { continue };
        if only.is_some_and(|o| o != base) || alive(pid) {
            continue;
        }
        let path = entry.path();
        match kind {
            Temporary::File => fs::remove_file(&path)?,
            Temporary::Aside if fs::symlink_metadata(dir.join(base)).is_err() => fs::rename(&path, dir.join(base))?,
            Temporary::Staging | Temporary::Aside => fs::remove_dir_all(&path)?,
        }
        removed += 1;
    }
    Ok(removed)
}

/// Removes the temporaries left by killed runs (see the module documentation) in `dir` and its
/// subdirectories down to `depth` levels; returns how many were removed.
pub fn remove_stale_temporaries(dir: &Path, depth: usize) -> Result<usize> {
    let err = |cause| Error::Write { path: dir.to_path_buf(), cause };
    let mut removed = sweep(dir, None).map_err(err)?;
    if depth > 0 {
        let Ok(entries) = fs::read_dir(dir) else { return Ok(removed) };
        for entry in entries {
            let entry = entry.map_err(err)?;
            if entry.file_type().map_err(err)?.is_dir() {
                removed += remove_stale_temporaries(&entry.path(), depth - 1)?;
            }
        }
    }
    Ok(removed)
}

/// Writes `path` through `fill`, atomically: the content appears whole or not at all.
/// Parent directories are created; temporaries of `path` left by killed runs are removed.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    write_atomic_with(path, fill, true)
}

/// [`write_atomic`], sweeping the directory for stale temporaries first when `sweep_first`
/// (not for the many files of a fresh scratch directory).
pub(crate) fn write_atomic_with<F>(path: &Path, fill: F, sweep_first: bool) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let err = |cause| Error::Write { path: path.to_path_buf(), cause };
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(parent).map_err(err)?;
    if sweep_first {
        let name = path.file_name().and_then(|n| n.to_str());
        if let Some(name) = name {
            sweep(parent, Some(name)).map_err(err)?;
        }
    }
    let tmp = temp_path(path);
    let result = (|| {
        let file = fs::File::create(&tmp)?;
        let mut writer = BufWriter::new(file);
        fill(&mut writer)?;
        let file = writer.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(source) = result {
        let _ = fs::remove_file(&tmp);
        return Err(err(source));
    }
    Ok(())
}

/// Writes bytes atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

#[derive(Serialize, Deserialize)]
struct ManifestToml {
    format: String,
    version: u32,
    /// Path relative to the directory (`/`-separated) → size in bytes.
    files: BTreeMap<String, u64>,
}

const MANIFEST_FORMAT: &str = "slamcorr-manifest";

/// Writes `dir/manifest.toml` (atomically) listing `files` (paths relative to `dir`) with their
/// sizes: written last, it says that the directory is complete.
pub fn write_manifest(dir: &Path, files: &[String]) -> Result<()> {
    let mut sizes = BTreeMap::new();
    for f in files {
        let path = dir.join(f);
        let meta = fs::metadata(&path).map_err(|cause| Error::Write { path: path.clone(), cause })?;
        sizes.insert(f.clone(), meta.len());
    }
    let doc = ManifestToml { format: MANIFEST_FORMAT.into(), version: 1, files: sizes };
    let body = toml::to_string(&doc)
        .map_err(|e| Error::Write { path: dir.join(MANIFEST), cause: std::io::Error::other(e.to_string()) })?;
    let text = format!("# Written last: every file of this directory and its size in bytes.\n{body}");
    write_bytes_atomic(&dir.join(MANIFEST), text.as_bytes())
}

fn read_manifest(path: &Path) -> Result<ManifestToml> {
    let text = crate::text::read_text(path)?;
    let doc: ManifestToml = toml::from_str(&text).map_err(|e| crate::text::toml_error(path, &text, &e))?;
    if doc.format != MANIFEST_FORMAT || doc.version != 1 {
        return Err(Error::file(
            path,
            format!("format {:?} version {}: expected {MANIFEST_FORMAT:?} version 1", doc.format, doc.version),
        ));
    }
    Ok(doc)
}

/// Checks a directory output against its `manifest.toml`: every listed file must be there with
/// its size. Ok(true) when it is complete, Ok(false) when it has no manifest (a directory made by
/// hand or by another tool: its files are then only checked against each other); an error naming
/// the missing or wrong file when it is incomplete. A directory named like one being written
/// (`.NAME.tmp-PID`) is always incomplete.
pub fn check_manifest(dir: &Path) -> Result<bool> {
    let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    if let Some((base, Temporary::Staging | Temporary::Aside, pid)) = parse_temporary(name) {
        return Err(Error::file(
            dir,
            format!("incomplete: the temporary directory of an unfinished write of {base} (process {pid})"),
        ));
    }
    let path = dir.join(MANIFEST);
    if !path.is_file() {
        return Ok(false);
    }
    let doc = read_manifest(&path)?;
    for (f, &size) in &doc.files {
        // A listed name is a file under `dir` (an experiment's lists `figures/x.png`): `../x` or
        // `/x` must not make the check look elsewhere.
        let inside = !f.is_empty() && Path::new(f).components().all(|c| matches!(c, std::path::Component::Normal(_)));
        if !inside {
            return Err(Error::file(&path, format!("lists {f:?}: not a relative path inside {}", dir.display())));
        }
        let file = dir.join(f);
        match fs::metadata(&file) {
            Err(_) => {
                return Err(Error::file(
                    &file,
                    format!("missing: {} is incomplete ({MANIFEST} lists this file, {size} bytes)", dir.display()),
                ))
            }
            Ok(m) if m.len() != size => {
                return Err(Error::file(
                    &file,
                    format!(
                        "{} bytes, {MANIFEST} lists {size}: {} is incomplete or was changed after it was written",
                        m.len(),
                        dir.display()
                    ),
                ))
            }
            Ok(_) => {}
        }
    }
    Ok(true)
}

/// A directory output being written: files go to [`OutputDir::path`] (a temporary sibling of the
/// target), [`OutputDir::commit`] closes it with the manifest and renames it into place. Dropped
/// without a commit (an error), it removes the temporary directory.
pub struct OutputDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl OutputDir {
    /// Starts writing the directory `target` (a link to a directory: the directory it points
    /// to). `known` are the names a directory of this kind holds: an existing `target` is
    /// replaced at the commit only when it holds nothing else (besides what its manifest lists
    /// and our temporaries), so that a mistyped `--out` never deletes someone's files.
    pub fn begin(target: &Path, known: &[&str]) -> Result<OutputDir> {
        let is_link = fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink());
        // `.`, `..`, `run/..`: the directory they name.
        let unnamed = target.file_name().is_none() && target.exists();
        let target = if is_link || unnamed {
            target.canonicalize().map_err(|cause| Error::Write { path: target.to_path_buf(), cause })?
        } else {
            target.to_path_buf()
        };
        let err = |cause| Error::Write { path: target.clone(), cause };
        let Some(name) = target.file_name().and_then(|n| n.to_str()) else {
            return Err(Error::file(&target, "not a directory name an output can take"));
        };
        let parent = target.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        fs::create_dir_all(parent).map_err(err)?;
        sweep(parent, Some(name)).map_err(err)?;
        refuse_foreign(&target, known)?;
        let staging = parent.join(format!(".{name}.tmp-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(err)?;
        }
        fs::create_dir(&staging).map_err(err)?;
        Ok(OutputDir { target, staging, committed: false })
    }

    /// Where the files go until the commit.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The directory the output becomes.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Writes the manifest of the files in the directory and renames it into place, replacing a
    /// previous output (moved aside, then deleted).
    pub fn commit(mut self) -> Result<()> {
        let err = |cause| Error::Write { path: self.target.clone(), cause };
        let mut files = Vec::new();
        for entry in fs::read_dir(&self.staging).map_err(err)? {
            let entry = entry.map_err(err)?;
            if entry.file_type().map_err(err)?.is_file() {
                files.push(entry.file_name().to_string_lossy().into_owned());
            }
        }
        files.sort();
        write_manifest(&self.staging, &files)?;
        if fs::symlink_metadata(&self.target).is_ok() {
            let name = self.target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let aside = self.target.with_file_name(format!(".{name}.old-{}", std::process::id()));
            fs::rename(&self.target, &aside).map_err(err)?;
            if let Err(cause) = fs::rename(&self.staging, &self.target) {
                let _ = fs::rename(&aside, &self.target);
                return Err(err(cause));
            }
            self.committed = true;
            fs::remove_dir_all(&aside).map_err(err)?;
        } else {
            fs::rename(&self.staging, &self.target).map_err(err)?;
            self.committed = true;
        }
        Ok(())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

/// Refuses to replace an existing `target` that is not a directory, or that holds a file that
/// is neither one of `known`, nor listed in its manifest, nor one of our temporaries.
fn refuse_foreign(target: &Path, known: &[&str]) -> Result<()> {
    let entries = match fs::read_dir(target) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(_) if target.exists() && !target.is_dir() => {
            return Err(Error::file(target, "exists and is not a directory; nothing written"))
        }
        Err(cause) => return Err(Error::Write { path: target.to_path_buf(), cause }),
    };
    let listed = read_manifest(&target.join(MANIFEST)).map(|m| m.files).unwrap_or_default();
    for entry in entries {
        let entry = entry.map_err(|cause| Error::Write { path: target.to_path_buf(), cause })?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let ours = name == MANIFEST
            || known.contains(&name.as_str())
            || listed.contains_key(&name)
            || parse_temporary(&name).is_some();
        if !ours {
            return Err(Error::file(
                &entry.path(),
                format!(
                    "{} exists and holds this, which is not part of the output written there; nothing written: \
                     choose another output or remove the directory",
                    target.display()
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("slamcorr-atomic-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        v.sort();
        v
    }

    #[test]
    fn failed_fill_leaves_no_file_and_no_temp() {
        let dir = scratch("fill");
        let target = dir.join("out.txt");
        let res = write_atomic(&target, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(matches!(res, Err(Error::Write { .. })));
        assert!(!target.exists());
        assert_eq!(fs::read_dir(&dir).map(|d| d.count()).unwrap_or(0), 0);
        write_bytes_atomic(&target, b"whole").unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"whole");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn temporary_names_parse_and_others_do_not() {
        assert_eq!(parse_temporary(".out.txt.123.tmp"), Some(("out.txt", Temporary::File, 123)));
        assert_eq!(parse_temporary(".run.tmp-77"), Some(("run", Temporary::Staging, 77)));
        assert_eq!(parse_temporary(".run.v2.old-8"), Some(("run.v2", Temporary::Aside, 8)));
        for other in ["out.txt", ".tiles", ".x.tmp", ".x.tmp-", ".x.tmp-1a", "..5.tmp", "x.1.tmp"] {
            assert_eq!(parse_temporary(other), None, "{other}");
        }
    }

    /// A pid that is not running: above the kernel's pid_max (at most 2^22).
    const DEAD: u32 = 4_999_999;

    #[test]
    fn stale_temporaries_of_dead_processes_go_and_an_aside_directory_comes_back() {
        let dir = scratch("stale");
        let live = 1; // init: always running
        fs::write(dir.join(format!(".out.txt.{DEAD}.tmp")), "x").unwrap();
        fs::write(dir.join(format!(".out.txt.{live}.tmp")), "x").unwrap();
        fs::write(dir.join(format!(".other.txt.{DEAD}.tmp")), "x").unwrap();
        fs::create_dir(dir.join(format!(".run.tmp-{DEAD}"))).unwrap();
        fs::create_dir(dir.join(format!(".run.old-{DEAD}"))).unwrap();
        fs::write(dir.join(format!(".run.old-{DEAD}/kept")), "previous").unwrap();
        write_bytes_atomic(&dir.join("out.txt"), b"new").unwrap();
        assert!(!dir.join(format!(".out.txt.{DEAD}.tmp")).exists(), "the dead run's temporary of out.txt goes");
        assert!(dir.join(format!(".out.txt.{live}.tmp")).exists(), "a live process's temporary stays");
        assert!(dir.join(format!(".other.txt.{DEAD}.tmp")).exists(), "another output's is not this write's business");
        // The kill came between the two renames: the previous output is put back.
        assert_eq!(remove_stale_temporaries(&dir, 1).unwrap(), 3);
        assert_eq!(fs::read_to_string(dir.join("run/kept")).unwrap(), "previous");
        assert_eq!(names(&dir), vec![format!(".out.txt.{live}.tmp"), "out.txt".to_string(), "run".to_string()]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_output_directory_appears_whole_replaces_the_previous_and_is_checked() {
        let dir = scratch("outdir");
        let target = dir.join("run");
        let out = OutputDir::begin(&target, &["a.txt", "b.txt"]).unwrap();
        write_bytes_atomic(&out.path().join("a.txt"), b"first").unwrap();
        assert!(!target.exists(), "nothing under the final name before the commit");
        out.commit().unwrap();
        assert_eq!(names(&target), vec!["a.txt", MANIFEST]);
        assert!(check_manifest(&target).unwrap());
        // A second write replaces it only at the commit; an error leaves the first and no temporary.
        let out = OutputDir::begin(&target, &["a.txt", "b.txt"]).unwrap();
        write_bytes_atomic(&out.path().join("b.txt"), b"second").unwrap();
        assert_eq!(names(&target), vec!["a.txt", MANIFEST]);
        drop(out);
        assert_eq!(names(&dir), vec!["run"]);
        let out = OutputDir::begin(&target, &["a.txt", "b.txt"]).unwrap();
        write_bytes_atomic(&out.path().join("b.txt"), b"second").unwrap();
        out.commit().unwrap();
        assert_eq!(names(&target), vec!["b.txt", MANIFEST]);
        assert_eq!(names(&dir), vec!["run"]);
        // A changed or missing file is named.
        fs::write(target.join("b.txt"), "2nd").unwrap();
        let e = check_manifest(&target).unwrap_err().to_string();
        assert!(e.contains("b.txt: 3 bytes, manifest.toml lists 6") && e.contains("incomplete"), "{e}");
        fs::remove_file(target.join("b.txt")).unwrap();
        let e = check_manifest(&target).unwrap_err().to_string();
        assert!(e.contains("b.txt: missing") && e.contains("incomplete"), "{e}");
        // A directory with someone else's file is never replaced.
        fs::write(target.join("thesis.tex"), "mine").unwrap();
        let e = OutputDir::begin(&target, &["a.txt", "b.txt"]).err().unwrap().to_string();
        assert!(e.contains("thesis.tex") && e.contains("nothing written"), "{e}");
        assert_eq!(fs::read_to_string(target.join("thesis.tex")).unwrap(), "mine");
        let staging = dir.join(".run.tmp-12");
        fs::create_dir(&staging).unwrap();
        let e = check_manifest(&staging).unwrap_err().to_string();
        assert!(e.contains("incomplete") && e.contains("unfinished write of run"), "{e}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
