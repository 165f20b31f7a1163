"""Type stubs of the slamcorr extension module (crates/python/src)."""

import os
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
Pose = Union[Tuple[float, float, float], npt.NDArray[np.float64]]

class Trajectory:
    """Stamps (s) and SE(2) poses (x m, y m, theta rad), one row a frame."""

    def __init__(self, poses: npt.NDArray[np.float64], stamps: Optional[npt.NDArray[np.float64]] = None) -> None:
        """From an (N, 3) float64 array of poses and optionally N float64 stamps (without them
        the frames pair by index in `evaluate`)."""
    @staticmethod
    def read(path: PathLike, format: Optional[str] = None, times: Optional[PathLike] = None) -> "Trajectory":
        """Reads a TUM, KITTI or CSV file (`format`, else from the extension; `.txt` is KITTI);
        `times` stamps a KITTI file."""
    def write(self, path: PathLike, format: Optional[str] = None) -> None:
        """Writes the file (complete or absent), in `format` or the extension's."""
    @property
    def poses(self) -> npt.NDArray[np.float64]:
        """(N, 3) float64: x, y, theta."""
    @property
    def stamps(self) -> npt.NDArray[np.float64]:
        """(N,) float64 seconds (frame numbers when the trajectory has none)."""
    @property
    def stamped(self) -> bool:
        """Whether the stamps are the trajectory's own (evaluation pairs by stamp, else by index)."""
    def __len__(self) -> int: ...

class Log:
    """A laser log in memory: one frame per scan, odometry paired as `slamcorr slam` pairs it."""

    @property
    def path(self) -> str: ...
    @property
    def format(self) -> str:
        """`carmen`, `rosbag`, `rosbag2-mcap`, `rosbag2-sqlite3` or `kitti-raw`."""
    @property
    def scans(self) -> npt.NDArray[np.float32]:
        """(frames, beams) float32 ranges in metres (NaN or inf: no return); ValueError when the
        scans have different beam counts."""
    @property
    def stamps(self) -> npt.NDArray[np.float64]: ...
    @property
    def odometry(self) -> npt.NDArray[np.float64]:
        """(frames, 3) float64 odometry poses; NaN rows where `has_odometry` is False."""
    @property
    def has_odometry(self) -> npt.NDArray[np.bool_]: ...
    def geometry(self, i: int) -> Dict[str, Any]:
        """The beam geometry of scan i: the keyword arguments of `Slam.process`."""
    def __len__(self) -> int: ...

def read_log(
    path: PathLike,
    *,
    scan_topic: Optional[str] = None,
    odom_topic: Optional[str] = None,
    ground_truth_topic: Optional[str] = None,
    cloud_topic: Optional[str] = None,
    carmen_odometry: str = "auto",
) -> Log:
    """Reads a ROS 1 bag, a ROS 2 bag (MCAP or SQLite), a CARMEN log (plain or gzip) or a KITTI raw drive; the
    options are `slamcorr slam`'s (`cloud_topic`: a ROS 2 PointCloud2 topic cut into scans; `carmen_odometry`:
    `auto`, `odom` or `embedded`)."""

class Slam:
    """The PML-style grid SLAM (docs/design.md §4)."""

    def __init__(self, config: Union[None, PathLike, str, Dict[str, Any]] = None, *, threads: int = 1) -> None:
        """`config`: None (built in), a path, TOML text (a str with `=` or a newline) or a dict
        with the tables of `slamcorr slam --config`."""
    def process(
        self,
        scan: npt.NDArray[np.float32],
        stamp: float,
        odometry: Optional[Pose] = None,
        *,
        angle_min: float,
        angle_increment: float,
        range_min: float = 0.0,
        range_max: float = ...,
        robot_from_sensor: Optional[Pose] = None,
        time_offsets: Optional[npt.NDArray[np.float32]] = None,
    ) -> Tuple[Tuple[float, float, float], npt.NDArray[np.float32]]:
        """One scan: its pose (x, y, theta) and its likelihoods over the candidates."""
    def run(self, log: Log) -> Tuple[Trajectory, npt.NDArray[np.float32]]:
        """A fresh SLAM of this configuration over the log: the numbers of `slamcorr slam`'s
        `trajectory.tum` and `likelihoods.npy` (frames, candidates)."""
    @property
    def candidates(self) -> int: ...

class Model:
    """A correction model written by `slamcorr train`."""

    @staticmethod
    def load(path: PathLike) -> "Model": ...
    @property
    def features(self) -> str:
        """`ds`, `ml` or `dsml`."""
    @property
    def candidates(self) -> int:
        """Likelihoods per frame an ML model takes (0 for dS)."""

class Corrector:
    """Online correction, one frame at a time (the same poses as `correct`, bit for bit)."""

    def __init__(self, model: Model) -> None: ...
    def push(
        self, pose: Pose, likelihoods: Optional[npt.NDArray[np.float32]] = None
    ) -> Tuple[Tuple[float, float, float], Tuple[float, float, float]]:
        """The corrected pose and the ensemble spread of its correction (x, y, theta)."""
    @property
    def frames(self) -> int: ...

def correct(
    model: Model, trajectory: Trajectory, likelihoods: Optional[npt.NDArray[np.float32]] = None
) -> Tuple[Trajectory, npt.NDArray[np.float64]]:
    """`slamcorr correct`: the corrected trajectory and the (n, 4) spread rows `stamp, x, y, theta`
    of the corrected frames (`correct --spread`)."""

def evaluate(
    gt: Union[None, Trajectory, PathLike],
    est: Union[Trajectory, PathLike],
    corrected: Union[None, Trajectory, PathLike] = None,
    *,
    format: Optional[str] = None,
    gt_format: Optional[str] = None,
    est_format: Optional[str] = None,
    times: Optional[PathLike] = None,
    t_max_diff: float = 0.01,
    align: str = "none",
    delta: float = 1.0,
    delta_unit: str = "f",
    all_pairs: bool = False,
    delta_tol: float = 0.1,
    pairs_from_reference: bool = False,
    relations: Optional[PathLike] = None,
    relations_max_gap: float = 0.0,
    spread: Union[None, PathLike, npt.NDArray[np.float64]] = None,
) -> Dict[str, Any]:
    """The dict of `slamcorr eval --json`: the same keys and numbers."""

def simd_level() -> str:
    """The copy of the numeric kernels the correction runs: `avx512`, `avx2` or `portable`."""
