//! Names read from an input file that become part of an output path (a track name in
//! `results.json` turned into `figures/<name>-paths.png`, `slam/<name>/`): the one check that
//! confines them to the directory they are joined to.

use std::path::Path;

use crate::error::{Error, Result};

/// Longest name accepted, bytes (file systems allow 255; the caller appends a suffix).
pub const MAX_NAME_LEN: usize = 128;

/// `name` when it is a single safe file-name component: 1 to [`MAX_NAME_LEN`] characters of
/// `[A-Za-z0-9._-]`, not `.` or `..`. Anything else (`../x`, `/abs`, `a/b`, `a\b`, an empty or
/// over-long name, other characters) is an error naming `file` and `key`, where the name was
/// read, so that joining it to a directory can never leave that directory.
pub fn file_name<'a>(file: &Path, key: &str, name: &'a str) -> Result<&'a str> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-');
    let problem = if name.is_empty() {
        Some("is empty")
    } else if name.len() > MAX_NAME_LEN {
        Some("is longer than 128 bytes")
    } else if name == "." || name == ".." {
        Some("is a directory reference")
    } else if !name.chars().all(allowed) {
        Some("has characters other than A-Z a-z 0-9 . _ -")
    } else {
        None
    };
    match problem {
        None => Ok(name),
        Some(p) => Err(Error::file(
            file,
            format!("{key} {name:?} {p}: it names an output file, so it must be one plain file name"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_names_pass() {
        for n in ["city-00", "kitti_08", "a.b", "..a", "A9"] {
            assert_eq!(file_name(Path::new("r.json"), "k", n).unwrap(), n);
        }
    }

    #[test]
    fn names_that_leave_the_directory_are_refused() {
        let long = "x".repeat(129);
        for n in ["", ".", "..", "../x", "../../x", "/abs", "a/b", "a\\b", "a b", "é", "a\0b", &long] {
            let e = file_name(Path::new("dir/results.json"), "track_info key", n).unwrap_err();
            let text = e.to_string();
            assert!(text.starts_with("dir/results.json: track_info key"), "{text}");
            assert!(e.is_bad_input());
        }
        assert!(file_name(Path::new("r"), "k", &"x".repeat(128)).is_ok());
    }
}
