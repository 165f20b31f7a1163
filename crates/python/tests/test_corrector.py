"""The online Corrector from Python: the poses and spreads of `correct`, bit for bit; a bad frame
raises ValueError and leaves it as it was."""

import numpy as np
import pytest

import slamcorr
from conftest import KITTI


def test_corrector_round_trip_equals_correct(ds_model):
    model = slamcorr.Model.load(ds_model)
    assert model.features == "ds" and model.candidates == 0
    est = slamcorr.Trajectory.read(KITTI / "simple_online" / "08.txt")
    corrected, spread = slamcorr.correct(model, est)
    corrector = slamcorr.Corrector(model)
    poses, spreads = [], []
    for row in est.poses:
        pose, s = corrector.push(tuple(row))
        poses.append(pose)
        spreads.append(s)
    assert corrector.frames == len(est)
    assert np.array_equal(np.array(poses), corrected.poses)
    first = len(est) - len(spread)
    assert np.array_equal(np.array(spreads)[first:], spread[:, 1:])
    assert not np.array_equal(corrected.poses, est.poses)


def test_corrector_refuses_a_bad_frame_and_keeps_its_state(ds_model):
    model = slamcorr.Model.load(ds_model)
    a, b = slamcorr.Corrector(model), slamcorr.Corrector(model)
    poses = slamcorr.Trajectory.read(KITTI / "simple_online" / "08.txt").poses[:30]
    for i, row in enumerate(poses):
        if i == 15:
            for bad in [(np.nan, 0.0, 0.0), (0.0, np.inf, 0.0), np.zeros(3, np.float32), np.zeros(4), "pose"]:
                with pytest.raises(ValueError):
                    a.push(bad)
            assert a.frames == 15
        # An array row and a tuple give the same pose.
        assert a.push(np.ascontiguousarray(row)) == b.push(tuple(row))
