"""effort_client.Client: effort.v1.MotionService behind typed methods over NumPy arrays."""
from __future__ import annotations

import numbers
import os
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Union

import grpc
import numpy as np

from ._proto.effort.v1 import motion_pb2 as pb
from ._proto.effort.v1 import motion_pb2_grpc as pb_grpc
from .results import (Asked, Edit, Effort, EffortError, Efforts, Generation, ModelInfo, RegionEffort,
                    Skeleton, Transfer)

#: A region's target: a scale of its typical effort (0 = held still), or absolute metrics
#: {"peak": m_per_frame, "collective": m}, where a metric left out keeps the overall scale.
Target = Union[float, Mapping[str, Optional[float]]]
Progress = Callable[[int, int], Any]
#: Joints (frames x joints x 3, metres), or a Generation (its joints and fps).
MotionLike = Any


class Client:
    """A connection to `effort serve`. Every call raises EffortError when the server refuses it.

    Args:
        target: host:port of the gRPC front end.
        token: the server's bearer token (its --token-file), sent as `authorization: Bearer ...`.
        tls_ca: a PEM file (path) or PEM bytes of the CA that signed the server's certificate;
            set, the channel uses TLS.
        timeout: the deadline of each call, in seconds.
    """

    def __init__(self, target: str = "127.0.0.1:50051", token: Optional[str] = None,
                 tls_ca: Union[str, "os.PathLike[str]", bytes, None] = None, timeout: float = 600):
        # Responses carry whole motions; the server bounds what it accepts and sends.
        options = [("grpc.max_receive_message_length", 64 << 20)]
        if tls_ca is None:
            self._channel = grpc.insecure_channel(target, options=options)
        else:
            if not isinstance(tls_ca, bytes):
                with open(tls_ca, "rb") as f:
                    tls_ca = f.read()
            creds = grpc.ssl_channel_credentials(root_certificates=tls_ca)
            self._channel = grpc.secure_channel(target, creds, options=options)
        self._stub = pb_grpc.MotionServiceStub(self._channel)
        self._metadata = [("authorization", "Bearer " + token.strip())] if token else []
        self._target = target
        self.timeout = timeout

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        self._channel.close()

    def ready(self, timeout: float = 30) -> None:
        """Waits until the channel is connected; EffortError UNAVAILABLE after `timeout` s."""
        try:
            grpc.channel_ready_future(self._channel).result(timeout=timeout)
        except grpc.FutureTimeoutError:
            raise EffortError(grpc.StatusCode.UNAVAILABLE,
                              "%s: not reachable within %g s" % (self._target, timeout)) from None

    def info(self) -> ModelInfo:
        """The served model: regions, typical and largest effort, limits and vocabulary."""
        m = self._unary("GetModelInfo", pb.GetModelInfoRequest())
        return ModelInfo(
            name=m.name, conditioning=m.conditioning, regions=list(m.regions),
            baseline=_efforts(m.baseline), max_effort=_efforts(m.max_effort),
            extrapolation_margin=m.extrapolation_margin, min_frames=m.min_frames,
            max_frames=m.max_frames, frame_multiple=m.frame_multiple, max_steps=m.max_steps,
            default_steps=m.default_steps, default_guidance=m.default_guidance,
            max_batch=m.max_batch, vocabulary=list(m.vocabulary), sampler=m.sampler or "ddim",
            min_guidance=m.min_guidance, max_guidance=m.max_guidance,
            skeleton=Skeleton(list(m.skeleton.joints), list(m.skeleton.parents),
                              list(m.skeleton.joint_regions)))

    def generate(self, prompt: str, frames: Optional[int] = 120, steps: Optional[int] = None,
                 seed: int = 0, regions: Optional[Mapping[str, Target]] = None,
                 effort_term: Optional[float] = None, guidance: Optional[float] = None,
                 scale: Optional[float] = None, effort_guidance: Optional[float] = None,
                 allow_extrapolation: bool = False,
                 progress: Optional[Progress] = None) -> Generation:
        """A motion of `prompt`. Frames are rounded up to the run's frame multiple; None (or 0)
        for frames, steps, effort_term, guidance or effort_guidance takes the run's default and
        `scale` (the overall scale of every region not named) defaults to 1. `regions` maps a
        region to a scale of its typical effort (0 = still) or to {"peak": p, "collective": c}.
        With `progress`, it is called as progress(step, steps) after every DDIM step."""
        req = _request(prompt, frames, seed, steps, regions, effort_term, guidance, scale,
                       effort_guidance, allow_extrapolation)
        if progress is None:
            return _generation(self._unary("Generate", req))
        return _generation(self._stream("GenerateStream", req, progress))

    def edit(self, motion: MotionLike, prompt: str, strength: Optional[float] = 0.5,
             keep_unnamed: bool = False, regions: Optional[Mapping[str, Target]] = None,
             fps: Optional[float] = None, steps: Optional[int] = None, seed: int = 0,
             effort_term: Optional[float] = None, guidance: Optional[float] = None,
             scale: Optional[float] = None, effort_guidance: Optional[float] = None,
             allow_extrapolation: bool = False, progress: Optional[Progress] = None) -> Edit:
        """`motion` (at `fps`, 20 by default, resampled to 20) edited region by region. `prompt`
        names its content; a region's scale is of the input's own effort (2 = twice what the
        region does in it) and a region not named asks the input's own. `strength` runs from 0
        (the VAE's reconstruction) to 1 (sampled afresh); `keep_unnamed` holds the regions not
        named at the input's. With `progress`, it is called after every denoised step."""
        req = pb.EditRequest(motion=_motion(motion, fps), keep_unnamed=keep_unnamed,
                             request=_request(prompt, 0, seed, steps, regions, effort_term,
                                              guidance, scale, effort_guidance, allow_extrapolation))
        if strength is not None:
            req.strength = strength
        r = self._unary("Edit", req) if progress is None else self._stream("EditStream", req, progress)
        return Edit(**_generation_fields(r.result), input=_joints(r.input),
                    input_effort=_efforts(r.input_effort), untouched_distance_m=r.untouched_distance_m,
                    reconstruction_distance_m=r.reconstruction_distance_m, foot_skate=r.foot_skate,
                    reconstruction_foot_skate=r.reconstruction_foot_skate)

    def transfer(self, source: MotionLike, prompt: str, relative: bool = False,
                 source_prompt: Optional[str] = None, frames: Optional[int] = 0,
                 fps: Optional[float] = None, steps: Optional[int] = None, seed: int = 0,
                 effort_term: Optional[float] = None, guidance: Optional[float] = None,
                 scale: Optional[float] = None, effort_guidance: Optional[float] = None,
                 allow_extrapolation: bool = False) -> Transfer:
        """`prompt`'s content with `source`'s effort in every region: absolute, or with `relative`
        each region's effort over what the plain motion of `source_prompt` (the source's own
        caption, required then) has, times the plain motion of `prompt`'s. Frames 0 = the
        source's length."""
        req = pb.TransferRequest(source=_motion(source, fps), relative=relative,
                                 source_prompt=source_prompt or "",
                                 request=_request(prompt, frames, seed, steps, None, effort_term,
                                                  guidance, scale, effort_guidance, allow_extrapolation))
        r = self._unary("Transfer", req)
        return Transfer(**_generation_fields(r.result), source=_efforts(r.source),
                        source_typical=_efforts(r.source_typical),
                        target_typical=_efforts(r.target_typical))

    def effort(self, joints: MotionLike, fps: Optional[float] = None) -> Efforts:
        """Peak and collective effort per region of a motion (at `fps`, 20 by default)."""
        r = self._unary("ComputeEffort", pb.ComputeEffortRequest(motion=_motion(joints, fps)))
        return _efforts(r.regions)

    def _unary(self, rpc: str, request: Any) -> Any:
        try:
            return getattr(self._stub, rpc)(request, metadata=self._metadata, timeout=self.timeout)
        except grpc.RpcError as e:
            raise _error(e) from None

    def _stream(self, rpc: str, request: Any, progress: Progress) -> Any:
        call = getattr(self._stub, rpc)(request, metadata=self._metadata, timeout=self.timeout)
        result = None
        try:
            # Read to the end of the stream, so that the call finishes OK and is not cancelled.
            for event in call:
                kind = event.WhichOneof("event")
                if kind == "step":
                    progress(event.step, event.steps)
                elif kind == "result":
                    result = event.result
        except grpc.RpcError as e:
            raise _error(e) from None
        except BaseException:
            call.cancel()  # a failing callback stops the server's work at its next step
            raise
        if result is None:
            raise EffortError(grpc.StatusCode.UNKNOWN, "%s ended without a result" % rpc)
        return result


def _error(e: grpc.RpcError) -> EffortError:
    code = e.code() if callable(getattr(e, "code", None)) else grpc.StatusCode.UNKNOWN
    details = e.details() if callable(getattr(e, "details", None)) else str(e)
    return EffortError(code, details or "")


def _request(prompt: str, frames: Optional[int], seed: int, steps: Optional[int],
             regions: Optional[Mapping[str, Target]], effort_term: Optional[float],
             guidance: Optional[float], scale: Optional[float], effort_guidance: Optional[float],
             allow_extrapolation: bool) -> Any:
    req = pb.GenerateRequest(prompt=prompt, frames=frames or 0, seed=seed, steps=steps or 0,
                             allow_extrapolation=allow_extrapolation)
    # Optional fields: left unset, the server takes the run's value.
    for name, value in (("effort_term", effort_term), ("guidance", guidance), ("scale", scale),
                        ("effort_guidance", effort_guidance)):
        if value is not None:
            setattr(req, name, value)
    for region, value in (regions or {}).items():
        target = req.regions[region]
        if isinstance(value, Mapping):
            extra = sorted(set(value) - {"peak", "collective"})
            if extra:
                raise ValueError("regions[%r]: unknown keys %s (allowed: peak, collective)" % (region, extra))
            target.absolute.SetInParent()
            for metric in ("peak", "collective"):
                if value.get(metric) is not None:
                    setattr(target.absolute, metric, float(value[metric]))
        elif isinstance(value, numbers.Real) and not isinstance(value, bool):
            target.scale = float(value)
        else:
            raise TypeError("regions[%r]: a scale (number) or {'peak': ..., 'collective': ...}, "
                            "not %r" % (region, value))
    return req


def _motion(motion: MotionLike, fps: Optional[float]) -> Any:
    if hasattr(motion, "joints") and hasattr(motion, "fps"):
        motion, fps = motion.joints, fps or motion.fps
    arr = np.ascontiguousarray(motion, dtype=np.float32)
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise ValueError("a motion is frames x joints x 3 positions, not shape %s" % (arr.shape,))
    m = pb.Motion(frames=arr.shape[0], joints=arr.shape[1], fps=fps or 20.0)
    m.positions.extend(arr.ravel().tolist())
    return m


def _joints(m: Any) -> np.ndarray:
    return np.array(m.positions, dtype=np.float32).reshape(m.frames, m.joints, 3)


def _efforts(regions: Iterable[Any]) -> Efforts:
    return {r.region: RegionEffort(r.peak if r.HasField("peak") else None,
                                   r.collective if r.HasField("collective") else None,
                                   _asked(r.peak_asked), _asked(r.collective_asked))
            for r in regions}


def _asked(value: int) -> Asked:
    # proto3 enums are open: a newer server may send a value this client does not know.
    try:
        return Asked(value)
    except ValueError:
        return Asked.UNSPECIFIED


def _generation_fields(r: Any) -> Dict[str, Any]:
    return dict(joints=_joints(r.motion), fps=r.motion.fps,
                effort=Effort(_efforts(r.requested), _efforts(r.measured)),
                unknown_words=list(r.unknown_words), seconds=r.seconds, batch_size=r.batch_size)


def _generation(r: Any) -> Generation:
    return Generation(**_generation_fields(r))


__all__: List[str] = ["Client", "Target", "Progress"]
