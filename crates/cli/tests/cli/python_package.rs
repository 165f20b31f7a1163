//! The Python package's pytest suite (`crates/python/tests/`), run from `cargo test`: assembles
//! the `slamcorr` package from its Python sources (`crates/python/python/slamcorr`) and the
//! extension module that this `cargo test` built (`slamcorr-python` is a dev-dependency of this
//! crate for that alone), puts it on a venv's path and runs pytest with this crate's `slamcorr`
//! program, whose outputs the Python results are compared with. Every step that cannot run fails
//! the test (never a skip).
//!
//! The package is laid out as maturin's wheel lays it out (`pyproject.toml`'s `python-source` and
//! `module-name`, checked here); `pip install ./crates/python` builds the same module in `release`
//! (BENCHMARKS.md). The venv (`target/tmp/python/venv`, numpy and pytest of
//! `crates/python/tests/requirements.txt`) is made once and kept.

use std::path::{Path, PathBuf};
use std::process::Command;

fn run(what: &str, cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{what}: cannot start {cmd:?}: {e}"));
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{what} failed ({}):\n{text}", out.status);
    text
}

#[test]
fn the_python_package_gives_the_cli_numbers() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    crate::pinned_figures::shared_data();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("python");
    let venv = dir.join("venv");
    let python = venv.join("bin/python");
    let requirements = repo.join("crates/python/tests/requirements.txt");
    let stamp = venv.join("requirements.txt");
    if std::fs::read(&stamp).ok() != std::fs::read(&requirements).ok() {
        let base = std::env::var("SLAMCORR_PYTHON").unwrap_or_else(|_| "python3".into());
        run("making the venv", Command::new(&base).args(["-m", "venv", "--clear"]).arg(&venv));
        run(
            "installing the test requirements",
            Command::new(&python).args(["-m", "pip", "install", "--quiet", "-r"]).arg(&requirements),
        );
        std::fs::copy(&requirements, &stamp).expect("recording the installed requirements");
    }
    let package = assemble_package(&repo, &dir.join("site"));
    let out = run(
        "pytest",
        Command::new(&python)
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
            .arg(repo.join("crates/python/tests"))
            .env("PYTHONPATH", &package)
            .env("SLAMCORR_BIN", env!("CARGO_BIN_EXE_slamcorr"))
            .env("PYTHONDONTWRITEBYTECODE", "1")
            .current_dir(&dir),
    );
    // pytest exits 5 when it collects nothing; a suite that shrank is a failure too.
    assert!(out.contains(" passed") && !out.contains("skipped"), "pytest:\n{out}");
    println!("{out}");
}

/// Lays out `site/slamcorr/` as the wheel does: the Python sources and the extension module
/// `_slamcorr.abi3.so` (the cdylib `lib_slamcorr.so` beside this test's executable in
/// `target/<profile>/deps`), after checking that `pyproject.toml` still names that layout.
/// Returns `site`, the directory to put on `PYTHONPATH`.
fn assemble_package(repo: &Path, site: &Path) -> PathBuf {
    let pyproject = repo.join("crates/python/pyproject.toml");
    let text = std::fs::read_to_string(&pyproject).expect("reading crates/python/pyproject.toml");
    for line in ["python-source = \"python\"", "module-name = \"slamcorr._slamcorr\""] {
        assert!(
            text.lines().any(|l| l.trim() == line),
            "{}: no line `{line}`, the layout assembled here",
            pyproject.display()
        );
    }
    let exe = std::env::current_exe().expect("this test's executable");
    let module = exe.with_file_name("lib_slamcorr.so");
    assert!(
        module.is_file(),
        "{} missing: cargo test builds it (slamcorr-python is a dev-dependency)",
        module.display()
    );
    let _ = std::fs::remove_dir_all(site);
    let target = site.join("slamcorr");
    std::fs::create_dir_all(&target).expect("making the package directory");
    let sources = repo.join("crates/python/python/slamcorr");
    for entry in std::fs::read_dir(&sources).expect("the package's Python sources") {
        let path = entry.expect("a Python source").path();
        if path.is_file() {
            std::fs::copy(&path, target.join(path.file_name().unwrap())).expect("copying a Python source");
        }
    }
    std::fs::copy(&module, target.join("_slamcorr.abi3.so")).expect("copying the extension module");
    site.to_path_buf()
}
