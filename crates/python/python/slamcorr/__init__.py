"""slamcorr: 2D SLAM with its likelihood distributions, learned a-posteriori correction and the
paper's metrics, numpy in and out (the Rust library crates behind a PyO3 extension).

    log = slamcorr.read_log("mit-csail.clf")
    trajectory, likelihoods = slamcorr.Slam().run(log)
    corrected, spread = slamcorr.correct(slamcorr.Model.load("dsml.model"), trajectory, likelihoods)
    report = slamcorr.evaluate(gt, trajectory, corrected)      # the dict of `slamcorr eval --json`

Bad input (a wrong dtype or shape, NaN, a non-contiguous array, a bad file) raises ValueError
with the message the `slamcorr` program prints; a file that cannot be written raises OSError.
"""

from ._slamcorr import (
    Corrector,
    Log,
    Model,
    Slam,
    Trajectory,
    __version__,
    correct,
    evaluate,
    read_log,
    simd_level,
)

__all__ = [
    "Corrector",
    "Log",
    "Model",
    "Slam",
    "Trajectory",
    "__version__",
    "correct",
    "evaluate",
    "read_log",
    "simd_level",
]
