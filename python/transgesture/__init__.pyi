"""Type stubs for transgesture (the compiled module transgesture._transgesture)."""
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str
PathLike = Union[str, "os.PathLike[str]"]

class Error(RuntimeError):
    """Any failure inside the library (bad file, bad model, NaN samples, ...), with its message."""

class Bvh:
    """A BVH motion: skeleton, frame time and values. End sites are joints named "<parent>_Nub"."""
    @property
    def joint_names(self) -> List[str]:
        """Every joint and end site, in file order (the order of positions() columns)."""
    @property
    def parents(self) -> List[int]:
        """Index of each joint's parent in joint_names, -1 for the root."""
    @property
    def offsets(self) -> npt.NDArray[np.float64]:
        """OFFSET of each joint, [joints, 3], file units (cm for GENEA)."""
    @property
    def channels(self) -> List[List[str]]:
        """Channel names of each joint ("Xposition", ..., "Zrotation"), in channel order."""
    @property
    def end_sites(self) -> List[bool]: ...
    @property
    def channel_names(self) -> List[str]:
        """"joint.Channel" for every column of values, e.g. "b_head.Zrotation"."""
    @property
    def num_frames(self) -> int: ...
    @property
    def num_channels(self) -> int: ...
    frame_time: float
    """Seconds per frame (positive)."""
    @property
    def fps(self) -> float: ...
    @property
    def values(self) -> npt.NDArray[np.float64]:
        """[frames, channels] channel values (degrees / file units): a writable view into this
        object. Assigning an array of shape (n, num_channels) replaces every frame (copied)."""
    @values.setter
    def values(self, v: npt.ArrayLike) -> None: ...
    def copy(self) -> "Bvh": ...

class Result:
    """Output of Generator.generate: the BVH frames the CLI's `generate` makes, at the model's
    rate (info["fps"]); to_bvh writes them at the capture rate, as the CLI does."""
    @property
    def frames(self) -> npt.NDArray[np.float64]:
        """[frames, channels] BVH channel values, a view into this object (no copy)."""
    @property
    def raw(self) -> npt.NDArray[np.float32]:
        """[frames, output_dim] network output (normalised, unsmoothed): the CLI's --raw-out."""
    @property
    def fps(self) -> float: ...
    @property
    def num_frames(self) -> int: ...
    @property
    def bvh(self) -> Bvh:
        """A copy of the motion as a Bvh (on the model's skeleton)."""
    def to_bvh(self, path: PathLike, fps: Optional[float] = None) -> None:
        """Writes the motion as a BVH file (atomically), exactly as the CLI does: at `fps`
        (0 < fps <= 1000), by default the frame rate of the capture the model was trained on
        (info["capture_fps"]), resampled from the model's rate (every k-th frame for an integer
        ratio down, else slerp)."""
    def __len__(self) -> int: ...

class Stream:
    """A live session from Generator.create_stream(). Not for concurrent use from several threads
    (calls are serialised by a lock); each thread should have its own streams."""
    def accept_waveform(self, samples: npt.NDArray[np.float32], rate: int) -> None:
        """Feeds 1-D float32 samples in [-1, 1] at `rate` Hz (any positive rate; the first call
        fixes it). C-contiguous arrays are read in place. Releases the GIL."""
    def input_finished(self) -> None:
        """No more audio: the next decode() flushes the tail."""
    def decode(self) -> None:
        """Runs the network until no feature frame is waiting. Releases the GIL."""
    def reset(self) -> None:
        """Back to a fresh stream (same generator)."""
    @overload
    def get_frames(self, max_frames: Optional[int] = None, raw: bool = False) -> npt.NDArray[np.float64]: ...
    @overload
    def get_frames(self, max_frames: Optional[int], raw: bool) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float32]]: ...
    def get_frames(self, max_frames: Optional[int] = None, raw: bool = False) -> Any:
        """Takes the frames ready (at most max_frames): float64 [n, channels], n may be 0.
        With raw=True returns (frames, raw) where raw is float32 [n, output_dim]."""
    @property
    def done(self) -> bool:
        """True once input_finished() was called and every frame has been produced and taken."""
    @property
    def num_frames_ready(self) -> int: ...
    @property
    def next_frame(self) -> int: ...
    @property
    def pending_steps(self) -> int: ...

class Generator:
    """A loaded model: immutable, safe to share between Python threads (calls release the GIL)."""
    @staticmethod
    def load(path: PathLike, precision: str = "fp32", smoothing: bool = True,
             lookahead: Optional[int] = None) -> "Generator":
        """Loads a .safetensors model.

        precision: "fp32" | "fp16" | "int16" | "int8" (weight storage).
        smoothing: Savitzky-Golay smoothing of the exp maps (False: none, no look-ahead).
        lookahead: the latency dial, as `generate --lookahead K` and the server's lookahead=K:
            frames of smoothing look-ahead, 0 to 6 (200 ms at 30 fps) inside the model's
            window 13; below 6 a one-sided Savitzky-Golay fit (0: causal). None: 6, the
            centred filter. Applies to every generate() and stream of this Generator.
            lookahead > 0 with smoothing=False, or above 6, is a ValueError.
        Raises Error for a missing or corrupt file or an unknown precision."""
    def generate(self, audio: Union[PathLike, npt.NDArray[np.float32]], rate: Optional[int] = None) -> Result:
        """Offline generation from a WAV (or any libsndfile format) path, or from a 1-D float32
        array of samples at `rate` Hz (required then; not allowed with a path). Identical to
        the CLI's `generate` and to a stream fed the same samples. Releases the GIL."""
    def create_stream(self) -> Stream: ...
    def step(self, streams: Sequence[Stream]) -> int:
        """Advances every stream with a feature frame waiting by one frame, as one batch
        (finished streams get their tail flushed). Returns the number of streams stepped.
        Streams must come from this generator and appear once. Releases the GIL."""
    @property
    def info(self) -> Dict[str, Any]:
        """joints (predicted joint names, output order), channels ("joint.Channel" in frame
        order), fps (the model's frame rate), capture_fps (the training capture's, to_bvh's
        default), sample_rate, latency_seconds, output_dim, num_channels, precision,
        smoothing, smoothing_window, smoothing_order, lookahead (frames),
        feature_lookahead_samples."""
    @property
    def skeleton(self) -> Bvh:
        """The model's skeleton as a Bvh with no frames."""

def read_bvh(path: PathLike) -> Bvh:
    """Parses a BVH file (releases the GIL). Errors name the file and line."""
def parse_bvh(text: str) -> Bvh: ...
def write_bvh(path: PathLike, bvh: Bvh) -> None:
    """Writes a BVH file atomically (round-trips with read_bvh)."""
def format_bvh(bvh: Bvh) -> str: ...
def positions(bvh: Bvh) -> npt.NDArray[np.float64]:
    """Forward kinematics: world positions [frames, 3*len(joint_names)] of every joint and end site."""
def expmaps(bvh: Bvh, joints: str = "upper-body") -> npt.NDArray[np.float64]:
    """Exponential maps (radians) of a joint set's local rotations, [frames, 3*joints], made
    continuous over time: what `transgesture features motion` writes (that CLI stores float32).
    joints: "upper-body", "upper-body-fingers", "full-body", "all", or a file of names."""
def joint_set(bvh: Bvh, joints: str = "upper-body") -> List[str]:
    """The joint names of a joint set on this skeleton, in expmaps() column order."""
def from_expmaps(expmaps: npt.ArrayLike, like: Bvh, joints: str = "upper-body", pose: str = "rest",
                 frame_time: Optional[float] = None) -> Bvh:
    """Inverse of expmaps(): a Bvh on like's skeleton whose joint-set rotations come from
    `expmaps` [frames, 3*joints] (Euler angles in each joint's channel order); every other
    channel from like's first frame (pose="rest") or its mean frame (pose="mean")."""
def mfcc(samples: npt.NDArray[np.float32], rate: int) -> npt.NDArray[np.float32]:
    """MFCC features [frames, 13] with the library's default settings (16 kHz, 30 fps exact
    framing, causal floor), any input rate (resampled)."""
def evaluate(pred: PathLike, gt: PathLike, joints: str = "upper-body", bin_width: float = 0.05,
             fps: float = 30.0, positions_on_joint_set: bool = False) -> Dict[str, Any]:
    """What `transgesture evaluate --json` writes: {"overall", "clips", "unmatched_pred",
    "unmatched_gt", "warnings"} for two BVH files or two folders matched by stem."""
def evaluate_bvh(pred: Sequence[Bvh], gt: Sequence[Bvh], names: Sequence[str] = (),
                 joints: str = "upper-body", bin_width: float = 0.05, fps: float = 30.0,
                 positions_on_joint_set: bool = False) -> Dict[str, Any]:
    """evaluate() on Bvh objects in memory: pairs pred[i], gt[i] (named names[i] or "i")."""
def expmap_stats(expmaps: npt.ArrayLike) -> Dict[str, float]:
    """{"mean", "std"} of exp maps [frames, dims] (radians; std per dim over time, averaged)."""
def average_jerk(positions: npt.ArrayLike, fps: float) -> float:
    """Mean |third difference| x fps^3 over frames and joints of positions [frames, 3*joints]."""
def average_acceleration(positions: npt.ArrayLike, fps: float) -> float:
    """Mean |second difference| x fps^2 over frames and joints of positions [frames, 3*joints]."""
def joint_speeds(positions: npt.ArrayLike, fps: float) -> npt.NDArray[np.float64]:
    """|p[t+1] - p[t]| x fps for every frame step and joint (frame-major), 1-D."""
def hellinger_distance(a: npt.ArrayLike, b: npt.ArrayLike, bin_width: float = 0.05) -> float:
    """Hellinger distance of the histograms of two samples (bins of bin_width from 0), in [0, 1]."""
