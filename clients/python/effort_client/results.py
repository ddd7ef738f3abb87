"""The results of effort_client's calls, as plain dataclasses over NumPy arrays."""
from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Dict, List, Optional

import grpc
import numpy as np


class EffortError(Exception):
    """A call the server (or the channel) refused: `code` is its grpc.StatusCode and `message` the
    server's own text, which names the field and its range for INVALID_ARGUMENT."""

    def __init__(self, code: grpc.StatusCode, message: str):
        super().__init__("%s: %s" % (code.name, message))
        self.code = code
        self.message = message


class Asked(enum.IntEnum):
    """How a requested metric was asked for (effort.v1.Asked); UNSPECIFIED for a measured value."""

    UNSPECIFIED = 0
    OVERALL = 1   # not named: the request's overall scale of the typical effort
    SCALE = 2     # named by the region's scale
    ABSOLUTE = 3  # named by an absolute value
    STILL = 4     # named 0
    HELD = 5      # not named, under the effort term: held at the reference motion's value


@dataclass(frozen=True)
class RegionEffort:
    """One region's effort: peak (m/frame at 20 fps) and collective (m over the motion). A metric
    the server left unset is None."""

    peak: Optional[float]
    collective: Optional[float]
    peak_asked: Asked = Asked.UNSPECIFIED
    collective_asked: Asked = Asked.UNSPECIFIED


Efforts = Dict[str, RegionEffort]


@dataclass(frozen=True)
class Effort:
    """What a generation was asked (in absolute units, for its length) and what it has."""

    requested: Efforts
    measured: Efforts


@dataclass(frozen=True)
class Skeleton:
    """Joint names, each joint's parent (-1 for the root) and its index into ModelInfo.regions."""

    joints: List[str]
    parents: List[int]
    joint_regions: List[int]


@dataclass(frozen=True)
class ModelInfo:
    """The served run: its regions, typical and largest effort, limits and vocabulary."""

    name: str
    conditioning: str
    regions: List[str]
    baseline: Efforts          # typical effort of the training motions, for 120 frames
    max_effort: Efforts        # largest training effort (empty for older runs)
    extrapolation_margin: float
    min_frames: int
    max_frames: int
    frame_multiple: int
    max_steps: int
    default_steps: int
    default_guidance: float
    max_batch: int
    skeleton: Skeleton
    vocabulary: List[str]      # empty for an encoder that reads any text (CLIP's)
    sampler: str = "ddim"      # "consistency": a distilled few-step student (steps 1..max_steps)
    min_guidance: float = 0.0
    max_guidance: float = 100.0


@dataclass(frozen=True, eq=False)  # arrays have no single truth value
class Generation:
    """A generated motion: `joints` is frames x joints x 3 float32 (metres, Y up, SMPL-22 order).
    `unknown_words` are the prompt's words the run's text encoder does not know: the motion
    cannot follow them."""

    joints: np.ndarray
    fps: float
    effort: Effort
    unknown_words: List[str]
    seconds: float     # compute time, queueing excluded
    batch_size: int    # requests sampled together with this one


@dataclass(frozen=True, eq=False)
class Edit(Generation):
    """An edit, with its input as the model reads it (the run's skeleton, at the origin facing +Z,
    20 fps, on the edit's frames) and how far the regions left alone moved."""

    input: np.ndarray
    input_effort: Efforts
    untouched_distance_m: float
    reconstruction_distance_m: float  # the VAE's own floor for untouched_distance_m
    foot_skate: float
    reconstruction_foot_skate: float


@dataclass(frozen=True, eq=False)
class Transfer(Generation):
    """A transfer, with the source's measured effort and, when relative, both plain motions'."""

    source: Efforts
    source_typical: Efforts  # empty unless relative
    target_typical: Efforts
