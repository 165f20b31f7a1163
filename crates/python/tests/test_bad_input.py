"""Bad input from Python raises ValueError with a clear message (never a crash), and a bad file
raises it with the message the slamcorr program prints."""

import numpy as np
import pytest

import slamcorr
from conftest import KITTI, MIT_BAG, cli_error


def test_arrays_of_the_wrong_kind_are_refused():
    with pytest.raises(ValueError, match="dtype float32, expected float64"):
        slamcorr.Trajectory(np.zeros((4, 3), np.float32))
    with pytest.raises(ValueError, match=r"shape \[4, 2\], expected \(N, 3\)"):
        slamcorr.Trajectory(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="not C-contiguous"):
        slamcorr.Trajectory(np.zeros((4, 6))[:, ::2])
    with pytest.raises(ValueError, match="expected a numpy array of float64, got list"):
        slamcorr.Trajectory([[0.0, 0.0, 0.0]])
    poses = np.zeros((4, 3))
    poses[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"poses\[2, 1\] is NaN"):
        slamcorr.Trajectory(poses)
    with pytest.raises(ValueError, match=r"stamps: shape \[3\], expected \(4\)"):
        slamcorr.Trajectory(np.zeros((4, 3)), np.arange(3.0))


def test_slam_refuses_bad_scans_and_configurations():
    slam = slamcorr.Slam()
    geometry = dict(angle_min=-1.5, angle_increment=0.01)
    with pytest.raises(ValueError, match="dtype float64, expected float32"):
        slam.process(np.ones(300), 0.0, **geometry)
    with pytest.raises(ValueError, match="stamp is NaN"):
        slam.process(np.ones(300, np.float32), float("nan"), **geometry)
    with pytest.raises(ValueError, match="odometry: theta is inf"):
        slam.process(np.ones(300, np.float32), 0.0, (0.0, 0.0, float("inf")), **geometry)
    with pytest.raises(ValueError, match="not C-contiguous"):
        slam.process(np.ones(600, np.float32)[::2], 0.0, **geometry)
    with pytest.raises(ValueError, match="threads must be 1 to 256"):
        slamcorr.Slam(threads=0)
    with pytest.raises(ValueError, match="config"):
        slamcorr.Slam({"grid": {"no_such_field": 1}})
    with pytest.raises(ValueError, match=r"^config:1: "):
        slamcorr.Slam("grid = 3")
    # A scan the SLAM refuses (no beams) is a ValueError too, and the SLAM goes on afterwards.
    with pytest.raises(ValueError, match="no beams"):
        slam.process(np.zeros(0, np.float32), 0.0, **geometry)
    pose, lik = slam.process(np.full(300, 5.0, np.float32), 0.1, **geometry)
    assert lik.dtype == np.float32 and abs(float(lik.sum()) - 1) < 1e-3


def test_a_bad_config_file_gives_the_cli_message(work):
    bad = work / "bad-slam.toml"
    bad.write_text("[grid]\ncell_m = -1\n")
    with pytest.raises(ValueError) as e:
        slamcorr.Slam(bad)
    assert str(e.value) == cli_error("slam", "--log", MIT_BAG, "--config", bad, "--out", work / "never")
    bad.write_text("[grid\n")
    with pytest.raises(ValueError) as e:
        slamcorr.Slam(str(bad))
    assert str(e.value) == cli_error("slam", "--log", MIT_BAG, "--config", bad, "--out", work / "never")


def test_bad_files_give_the_cli_messages(work, ds_model):
    missing = work / "no-such.txt"
    with pytest.raises(ValueError) as e:
        slamcorr.evaluate(missing, KITTI / "simple_online" / "08.txt", format="kitti")
    assert str(e.value) == cli_error("eval", "--format", "kitti", "--gt", missing, "--est",
                                     KITTI / "simple_online" / "08.txt")
    garbage = work / "garbage.model"
    garbage.write_bytes(b"\x10\x00\x00\x00\x00\x00\x00\x00{not json}")
    with pytest.raises(ValueError) as e:
        slamcorr.Model.load(garbage)
    assert str(e.value) == cli_error("correct", "--model", garbage, "--format", "kitti", "--est",
                                     KITTI / "simple_online" / "08.txt", "--out", work / "never.txt")
    truncated = work / "truncated.bag"
    truncated.write_bytes(MIT_BAG.read_bytes()[:5000])
    with pytest.raises(ValueError) as e:
        slamcorr.read_log(truncated)
    assert str(e.value) == cli_error("slam", "--log", truncated, "--out", work / "never")
    with pytest.raises(ValueError, match="carmen_odometry"):
        slamcorr.read_log(MIT_BAG, carmen_odometry="wheels")


def test_correct_and_evaluate_refuse_bad_arguments(ds_model):
    model = slamcorr.Model.load(ds_model)
    est = slamcorr.Trajectory.read(KITTI / "simple_online" / "08.txt")
    with pytest.raises(ValueError, match="likelihoods: shape"):
        slamcorr.correct(model, est, np.zeros((3, 845), np.float32))
    short = slamcorr.Trajectory(np.zeros((2, 3)))
    with pytest.raises(ValueError):
        slamcorr.correct(model, short)
    with pytest.raises(ValueError, match="delta must be a whole number of frames"):
        slamcorr.evaluate(est, est, delta=1.5)
    with pytest.raises(ValueError, match="align"):
        slamcorr.evaluate(est, est, align="sim3")
    with pytest.raises(ValueError, match="t_max_diff"):
        slamcorr.evaluate(est, est, t_max_diff=float("nan"))
    with pytest.raises(ValueError, match="spread: shape"):
        slamcorr.evaluate(est, est, est, spread=np.zeros((5, 3)))
