//! The Python package's pytest suite (`crates/python/tests/`), run from `cargo test`: builds the
//! `slamcorr` wheel with maturin, installs it into a venv under the target directory and runs
//! pytest with this crate's `slamcorr` program, whose outputs the Python results are compared
//! with. Every step that cannot run fails the test (never a skip).
//!
//! The venv (`target/tmp/python/venv`, maturin, numpy and pytest of
//! `crates/python/tests/requirements.txt`) is made once and kept; the wheel is built in its own
//! target directory (`target/tmp/python/cargo`: the build directory of this `cargo test` is
//! locked while it runs), incrementally after the first time, in the workspace's `pytest` profile
//! (optimised only where the tests spend their time: `Cargo.toml`); `pip install ./crates/python`
//! builds `release`.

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
    let data = repo.join("../shared/data");
    assert!(data.is_dir(), "real data missing: {} must exist (the repo's ../shared/data)", data.display());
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
    let wheels = dir.join("wheels");
    let _ = std::fs::remove_dir_all(&wheels);
    run(
        "building the wheel",
        Command::new(venv.join("bin/maturin"))
            .args(["build", "--profile", "pytest", "--locked", "--quiet", "-m"])
            .arg(repo.join("crates/python/Cargo.toml"))
            .arg("-i")
            .arg(&python)
            .arg("--out")
            .arg(&wheels)
            .env("CARGO_TARGET_DIR", dir.join("cargo"))
            // The nested cargo makes its own jobserver: none is inherited from an outer make or cargo.
            .env_remove("CARGO_MAKEFLAGS")
            .env_remove("MAKEFLAGS")
            .env_remove("MFLAGS")
            .stdin(std::process::Stdio::null()),
    );
    let wheel = std::fs::read_dir(&wheels)
        .expect("the wheel directory")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .expect("maturin wrote no wheel");
    run(
        "installing the wheel",
        Command::new(&python).args(["-m", "pip", "install", "--quiet", "--force-reinstall", "--no-deps"]).arg(&wheel),
    );
    let out = run(
        "pytest",
        Command::new(&python)
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
            .arg(repo.join("crates/python/tests"))
            .env("SLAMCORR_BIN", env!("CARGO_BIN_EXE_slamcorr"))
            .env("PYTHONDONTWRITEBYTECODE", "1")
            .current_dir(&dir),
    );
    // pytest exits 5 when it collects nothing; a suite that shrank is a failure too.
    assert!(out.contains(" passed") && !out.contains("skipped"), "pytest:\n{out}");
    println!("{out}");
}
