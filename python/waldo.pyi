"""waldo: program a dexterous robot hand by demonstration, on numpy arrays.

Every function calls the library function the matching `waldo` command calls
(docs/python.md). Units: mm and rad; keypoints in metres. A failure raises
`WaldoError` with the command's one-line message; a malformed array raises
`ValueError`.
"""

import os
from typing import Any, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, os.PathLike[str]]
_F64 = npt.NDArray[np.float64]

__version__: str
SENSOR_NAMES: list[str]
"""The 22 sensors of a glove record, in column order."""

class WaldoError(Exception):
    """A failure of waldo, with the one-line message the command line prints (without `error: `)."""

class HandProfile:
    """A hand profile: one person's calibrated parameters (waldo-hand/1 JSON)."""

    def __init__(self) -> None:
        """The default profile (the starting point of calibration)."""
    @staticmethod
    def load(path: _Path) -> HandProfile:
        """Read a profile file."""
    @staticmethod
    def from_json(text: str) -> HandProfile:
        """A profile from its JSON text."""
    def save(self, path: _Path) -> None:
        """Write the profile file atomically (the bytes `waldo calibrate --out` writes)."""
    def to_json(self) -> str:
        """The complete, normalised profile as JSON text (`waldo hand show --json`)."""
    def param(self, name: str) -> float:
        """One parameter by its report name, e.g. `index.gain.mpj`, `thumb.L1`."""
    def __eq__(self, other: object) -> bool: ...

class Recording(TypedDict):
    sensors: _F64
    """(N, 22) raw sensor values."""
    t: Optional[_F64]
    """(N,) times (s), or None when a row has none."""
    pair: list[Optional[str]]
    separation_mm: list[Optional[float]]
    line: npt.NDArray[np.uint64]
    """Each row's line in the file."""

class TrajectoryArrays(TypedDict):
    t: _F64
    """(N,) times (s)."""
    position: _F64
    """(N, 3) object centre in the hand's base frame (mm)."""
    quaternion: _F64
    """(N, 4) object orientation, w, x, y, z."""
    contacts: npt.NDArray[np.bool_]
    """(N, 5) whether each digit (thumb first) touches the object."""

class TrackResult(TrajectoryArrays):
    acquisitions: int
    releases: int
    slides: int
    us_per_step: float

def tips(sensors: _F64, profile: Optional[HandProfile] = None) -> _F64:
    """Fingertip points (mm, base frame), thumb first: (N, 5, 3) for (N, 22) sensors,
    (5, 3) for one record (`waldo tips`)."""

def joints(sensors: _F64, profile: Optional[HandProfile] = None) -> _F64:
    """Joint angles (rad): (N, 21) for (N, 22) sensors. Columns: thumb tr, abd, mctwist,
    mpj, ij; then abd, mpj, pij, dij of the index, middle, ring and pinky."""

def forward_kinematics(joints: _F64, profile: Optional[HandProfile] = None) -> _F64:
    """Fingertip points (mm) of (N, 21) joint angles: (N, 5, 3);
    `forward_kinematics(joints(s)) == tips(s)`."""

def read_recording(path: _Path) -> Recording:
    """A glove CSV as arrays; its keys are keywords of `calibrate` and `track`."""

def calibrate(
    sensors: _F64,
    pair: Sequence[Optional[str]],
    separation_mm: Optional[Sequence[Optional[float]]] = None,
    t: Optional[_F64] = None,
    line: Optional[Sequence[int]] = None,
    initial: Optional[HandProfile] = None,
    well: Optional[HandProfile] = None,
    method: str = "full",
    pairs: Optional[Sequence[str]] = None,
    fix: Sequence[str] = (),
    free: Sequence[str] = (),
    max_iterations: int = 200,
    rods_scale: bool = False,
    coupling: bool = False,
) -> Tuple[HandProfile, dict[str, Any]]:
    """Fit a profile to calibration rows (`waldo calibrate`): the fitted profile and the
    report of `waldo calibrate --json` (without `out`); `coupling` also fits the glove's
    abduction–flexion coupling (`--coupling`)."""

def read_trajectory(path: _Path) -> TrajectoryArrays:
    """A trajectory CSV as arrays."""

def track(
    sensors: _F64,
    scene: _Path,
    profile: Optional[HandProfile] = None,
    t: Optional[_F64] = None,
    line: Optional[Sequence[int]] = None,
    pair: Optional[Sequence[Optional[str]]] = None,
    separation_mm: Optional[Sequence[Optional[float]]] = None,
    filter: str = "zero-lag",
    filter_ms: Optional[float] = None,
    roll_passes: Optional[int] = None,
    initial_offsets: str = "compensate",
    start_ms: Optional[float] = None,
) -> TrackResult:
    """Track a recording against a scene (`waldo track`): the object trajectory."""

def plan(
    trajectory: Mapping[str, npt.NDArray[Any]],
    scene: _Path,
    sensors: _F64,
    profile: Optional[HandProfile] = None,
    robot: str = "dexter",
    priority: Tuple[float, float, float] = (1.0, 1.0, 1.0),
    squeeze_mm: float = 2.0,
) -> Tuple[str, dict[str, Any]]:
    """A robot program (`waldo plan`): its file's text and the figures of `waldo plan --json`.
    The grasp is the hand's at the first record of `sensors`."""

def execute(program: str, robot: str = "dexter") -> Tuple[str, dict[str, Any]]:
    """Run a program's text in simulation (`waldo execute`): the execution file's text and
    the figures of `waldo execute --json` (without `out`)."""

class Retargeter:
    """Human keypoints onto a URDF robot hand with a dex-retargeting config; keeps its
    state (warm start, low-pass filter) from call to call."""

    def __init__(self, config: _Path, urdf_dir: Optional[_Path] = None) -> None: ...
    @property
    def joints(self) -> list[str]:
        """The movable joints, the columns of `retarget`."""
    @property
    def robot(self) -> str: ...
    def retarget(self, keypoints: _F64, t: Optional[Sequence[float]] = None, filter: bool = True) -> _F64:
        """(N, joints) values (rad, or m) for (N, 21, 3) MediaPipe keypoints (metres,
        wrist frame); (joints,) for one (21, 3) frame."""

def retarget(
    keypoints: _F64,
    config: _Path,
    urdf_dir: Optional[_Path] = None,
    t: Optional[Sequence[float]] = None,
    filter: bool = True,
) -> _F64:
    """A whole sequence through a fresh `Retargeter` (`waldo retarget`)."""

def simulate(out: _Path, seed: int = 1, wearer: str = "realistic", without: Sequence[str] = ()) -> dict[str, Any]:
    """A simulated data set of the simulated glove wearer in `out` (`waldo simulate`);
    returns `waldo simulate --json`'s document."""

def batch(manifest: _Path, out: _Path, jobs: Optional[int] = None) -> list[dict[str, Any]]:
    """Every manifest row through calibrate → track → plan on every core (`waldo batch`):
    one dict per row, in order; `ok` False and `error` for an item that failed."""

def run_item(
    name: str,
    calibration: _Path,
    demo: _Path,
    scene: _Path,
    out: _Path,
    rods: Optional[_Path] = None,
    robot: str = "dexter",
) -> dict[str, Any]:
    """One batch item where it is called (the unit for Ray or Dask): its dict as `batch` gives it."""
