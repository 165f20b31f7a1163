"""The Python package gives the CLI's numbers on the real data: `slamcorr eval --json` on KITTI
08, `slamcorr slam` on the mit-csail bag, `slamcorr correct` (with `--spread`) on KITTI 08."""

import numpy as np

import slamcorr
from conftest import KITTI, MIT_BAG, cli, data, eval_json

GT08 = KITTI / "poses" / "08.txt"
EST08 = KITTI / "simple_online" / "08.txt"


def test_evaluate_equals_eval_json_on_kitti_08(work):
    expected = eval_json(work, "eval08", "--format", "kitti", "--gt", data(GT08), "--est", data(EST08))
    got = slamcorr.evaluate(str(GT08), str(EST08), format="kitti")
    assert got == expected
    # Not vacuous: the frame-level and KITTI numbers are there.
    assert got["frames"] == 4070 and got["kitti"]["t_err_pct"] > 0
    # Trajectories given as objects score the same as their files.
    gt, est = slamcorr.Trajectory.read(GT08), slamcorr.Trajectory.read(EST08)
    assert slamcorr.evaluate(gt, est) == expected


def test_evaluate_with_options_equals_eval_json(work):
    args = ["--align", "se2", "--delta", "10", "--delta-unit", "m", "--all-pairs", "--t-max-diff", "0.02"]
    expected = eval_json(work, "eval08m", "--format", "kitti", "--gt", GT08, "--est", EST08, *args)
    got = slamcorr.evaluate(
        GT08, EST08, format="kitti", align="se2", delta=10, delta_unit="m", all_pairs=True, t_max_diff=0.02
    )
    assert got == expected
    assert got != slamcorr.evaluate(GT08, EST08, format="kitti")


def test_slam_run_equals_slamcorr_slam_on_mit_csail(work, mit_run):
    log = slamcorr.read_log(MIT_BAG)
    trajectory, likelihoods = slamcorr.Slam().run(log)
    assert not (mit_run / "frame_stamps.txt").exists(), "mit-csail's stamps increase: trajectory.tum in log order"
    # The same bytes once written, and the same numbers as numpy reads them.
    trajectory.write(work / "py-trajectory.tum")
    assert (work / "py-trajectory.tum").read_bytes() == (mit_run / "trajectory.tum").read_bytes()
    tum = np.loadtxt(mit_run / "trajectory.tum")
    assert np.array_equal(trajectory.stamps, tum[:, 0])
    assert np.array_equal(trajectory.poses[:, :2], tum[:, 1:3])
    expected = np.load(mit_run / "likelihoods.npy")
    assert likelihoods.dtype == np.float32 and likelihoods.shape == expected.shape == (len(log), 845)
    assert np.array_equal(likelihoods, expected)
    assert len(log) > 1000 and np.ptp(trajectory.poses[:, 0]) > 10


def test_process_scan_by_scan_equals_run(mit_run):
    log = slamcorr.read_log(MIT_BAG)
    trajectory, likelihoods = slamcorr.Slam().run(log)
    slam = slamcorr.Slam()
    scans, stamps, odometry, has = log.scans, log.stamps, log.odometry, log.has_odometry
    assert scans.dtype == np.float32 and scans.shape[0] == len(log)
    for i in range(len(log)):
        pose, lik = slam.process(scans[i], stamps[i], odometry[i] if has[i] else None, **log.geometry(i))
        assert pose == tuple(trajectory.poses[i]), i
        assert np.array_equal(lik, likelihoods[i]), i


def test_correct_equals_slamcorr_correct_with_spread(work, ds_model):
    out, spread = work / "08-corrected.txt", work / "08-spread.txt"
    cli("correct", "--model", ds_model, "--format", "kitti", "--est", EST08, "--out", out, "--spread", spread)
    corrected, rows = slamcorr.correct(slamcorr.Model.load(ds_model), slamcorr.Trajectory.read(EST08))
    corrected.write(work / "08-py.txt", "kitti")
    assert (work / "08-py.txt").read_bytes() == out.read_bytes()
    expected = np.loadtxt(spread)
    assert rows.shape == expected.shape and rows.shape[0] > 4000
    assert np.array_equal(rows, expected)
    # And scored with its spread, as `slamcorr eval --corrected --spread --json`.
    want = eval_json(work, "eval08c", "--format", "kitti", "--gt", GT08, "--est", EST08,
                     "--corrected", out, "--spread", spread)
    # (The CLI reads the corrected poses back from the KITTI file, whose rotation matrix rounds
    # the heading: the file, not the in-memory trajectory, gives its digits.)
    got = slamcorr.evaluate(GT08, EST08, out, format="kitti", spread=rows)
    assert got == want
    assert "corrected" in got and "spread" in got
    assert slamcorr.evaluate(GT08, EST08, out, format="kitti", spread=spread) == want
    in_memory = slamcorr.evaluate(GT08, EST08, corrected, format="kitti", spread=rows)
    assert abs(in_memory["corrected"]["lin"]["nrmse_pct"] - want["corrected"]["lin"]["nrmse_pct"]) < 1e-6
