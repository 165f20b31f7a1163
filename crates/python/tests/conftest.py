"""Fixtures of the slamcorr Python tests: the `slamcorr` program (SLAMCORR_BIN) and the real data
in ../shared/data, both required (a missing one fails every test, never skips), and the CLI's
outputs that the Python results are compared with, computed once per session."""

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
DATA = REPO.parent / "shared" / "data"
KITTI = DATA / "kitti"
MIT_BAG = DATA / "freiburg" / "bags" / "mit-csail.orig.bag"


def binary() -> str:
    path = os.environ.get("SLAMCORR_BIN")
    if not path or not Path(path).is_file():
        pytest.fail(f"SLAMCORR_BIN must name the slamcorr program (got {path!r}); run through cargo test")
    return path


def data(path: Path) -> Path:
    if not path.exists():
        pytest.fail(f"real data missing: {path} (the repo's ../shared/data)")
    return path


def cli(*args, expect: int = 0) -> subprocess.CompletedProcess:
    """Runs `slamcorr args`, asserting its exit code."""
    out = subprocess.run([binary(), *map(str, args)], capture_output=True, text=True)
    assert out.returncode == expect, f"slamcorr {' '.join(map(str, args))}: exit {out.returncode}\n{out.stderr}"
    return out


def cli_error(*args) -> str:
    """The message of a command that fails on bad input (exit 2), without `error: `."""
    err = cli(*args, expect=2).stderr.strip()
    assert err.startswith("error: "), err
    return err[len("error: "):]


@pytest.fixture(scope="session")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("slamcorr")


@pytest.fixture(scope="session")
def ds_model(work) -> Path:
    """A +dS model trained by the CLI on KITTI 05–07 (a few seconds)."""
    out = work / "ds.model"
    args = ["train", "--features", "ds", "--format", "kitti", "--out", out]
    for seq in ["05", "06", "07"]:
        args += ["--gt", data(KITTI / "poses" / f"{seq}.txt"), "--est", data(KITTI / "simple_online" / f"{seq}.txt")]
    cli(*args)
    return out


@pytest.fixture(scope="session")
def mit_run(work) -> Path:
    """`slamcorr slam` on the mit-csail bag."""
    out = work / "mit-run"
    cli("slam", "--log", data(MIT_BAG), "--out", out, "--quiet")
    return out


def eval_json(work: Path, name: str, *args) -> dict:
    out = work / f"{name}.json"
    cli("eval", *args, "--json", out)
    return json.loads(out.read_text())
