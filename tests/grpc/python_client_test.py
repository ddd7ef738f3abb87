#!/usr/bin/env python3
"""A client in a second language against a real `effort serve` on 127.0.0.1: Debian's
python3-grpcio with stubs generated from proto/effort/v1/motion.proto at build time.
Trains a tiny run, serves it, and checks health, reflection, every RPC, a bad request, the
bearer token, Edit, EditStream and Transfer, and a graceful stop on SIGTERM. Prints 'N passed, N failed' and exits non-zero on
any failure."""
import argparse, os, re, shutil, signal, subprocess, sys, tempfile, time

ap = argparse.ArgumentParser()
ap.add_argument("--effort", required=True)
ap.add_argument("--stubs", required=True)
ap.add_argument("--samples", required=True)
ap.add_argument("--experiment", required=True)
a = ap.parse_args()
sys.path.insert(0, a.stubs)
import grpc  # noqa: E402
from effort.v1 import motion_pb2, motion_pb2_grpc  # noqa: E402

from served_run import Checks, serve, train_tiny_run  # noqa: E402

check = Checks()
tmp = tempfile.mkdtemp(prefix="effort_pyclient_")
server = None
try:
    server, port = serve(a.effort, train_tiny_run(a.effort, a.samples, a.experiment, tmp), tmp, "py-token")
    channel = grpc.insecure_channel(f"127.0.0.1:{port}")
    grpc.channel_ready_future(channel).result(timeout=30)
    auth = [("authorization", "Bearer py-token")]
    stub = motion_pb2_grpc.MotionServiceStub(channel)

    # Health (grpc.health.v1) and reflection, spoken in raw protobuf: Debian ships neither stub.
    health = channel.unary_unary("/grpc.health.v1.Health/Check", request_serializer=lambda b: b, response_deserializer=lambda b: b)
    check("health is SERVING (no token needed)", health(b"", timeout=10) == b"\x08\x01")
    check("health of the service is SERVING", health(b"\x0a\x17effort.v1.MotionService", timeout=10) == b"\x08\x01")
    reflect = channel.stream_stream("/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                                    request_serializer=lambda b: b, response_deserializer=lambda b: b)
    listed = b"".join(reflect(iter([b"\x3a\x00"]), timeout=10))
    check("reflection lists effort.v1.MotionService", b"effort.v1.MotionService" in listed, repr(listed[:200]))

    info = stub.GetModelInfo(motion_pb2.GetModelInfoRequest(), metadata=auth, timeout=30)
    check("GetModelInfo names the regions", list(info.regions)[:2] == ["root", "left_lower"] and len(info.baseline) == 7, str(info))

    req = motion_pb2.GenerateRequest(prompt="a person waves both hands", frames=30, seed=3, steps=4)
    req.regions["right_upper"].scale = 0
    req.regions["left_upper"].absolute.peak = 0.05
    resp = stub.Generate(req, metadata=auth, timeout=120)
    check("Generate returns 32 frames of 22 joints", resp.motion.frames == 32 and resp.motion.joints == 22
          and len(resp.motion.positions) == 32 * 22 * 3)
    req_lu = [r for r in resp.requested if r.region == "left_upper"][0]
    check("the requested left_upper peak is reported", abs(req_lu.peak - 0.05) < 1e-6, str(req_lu))
    check("measured effort for every region", len(resp.measured) == 7 and all(r.collective >= 0 for r in resp.measured))

    vocab = list(info.vocabulary)
    check("GetModelInfo lists the run's vocabulary", "person" in vocab and "<unk>" not in vocab, str(vocab))
    check("no unknown words are reported for known ones", [w for w in resp.unknown_words if w in vocab] == [], str(resp.unknown_words))
    odd = stub.Generate(motion_pb2.GenerateRequest(prompt="a person zorbles quuxly", frames=8, seed=1, steps=2), metadata=auth, timeout=120)
    check("unknown words are named in the response", list(odd.unknown_words) == ["zorbles", "quuxly"], str(odd.unknown_words))

    events = list(stub.GenerateStream(req, metadata=auth, timeout=120))
    steps = [e.step for e in events if e.WhichOneof("event") == "step"]
    check("GenerateStream: steps 1..4 then the motion", steps == [1, 2, 3, 4] and events[-1].WhichOneof("event") == "result")
    check("streamed motion equals the unary one", list(events[-1].result.motion.positions) == list(resp.motion.positions))

    eff = stub.ComputeEffort(motion_pb2.ComputeEffortRequest(motion=resp.motion), metadata=auth, timeout=30)
    check("ComputeEffort agrees with Generate's measurement",
          all(abs(x.peak - y.peak) < 1e-6 and abs(x.collective - y.collective) < 1e-5 for x, y in zip(eff.regions, resp.measured)))

    # Editing the generated motion: its left arm at 1.5x its own effort, the rest held.
    ed = motion_pb2.EditRequest(motion=resp.motion, strength=0.5, keep_unnamed=True)
    ed.request.prompt, ed.request.seed, ed.request.steps = "a person waves both hands", 2, 4
    ed.request.regions["left_upper"].scale = 1.5
    edited = stub.Edit(ed, metadata=auth, timeout=120)
    check("Edit keeps the motion's length (31 feature frames cut to 28)", edited.result.motion.frames == 28
          and edited.input.frames == 28, f"{edited.result.motion.frames} {edited.input.frames}")
    asked = [r for r in edited.result.requested if r.region == "left_upper"][0]
    own = [r for r in edited.input_effort if r.region == "left_upper"][0]
    check("Edit asks 1.5x the input's own left_upper peak", abs(asked.peak - 1.5 * own.peak) < 1e-5 + 1e-4 * own.peak
          and asked.peak_asked == motion_pb2.ASKED_SCALE, f"{asked} {own}")
    check("Edit reports the untouched regions' distance", edited.untouched_distance_m >= 0
          and edited.reconstruction_distance_m >= 0)
    check("Edit reports the edit's and the reconstruction's foot skating", edited.foot_skate >= 0
          and edited.reconstruction_foot_skate > 0, f"{edited.foot_skate} {edited.reconstruction_foot_skate}")
    events = list(stub.EditStream(ed, metadata=auth, timeout=120))
    steps = [(e.step, e.steps) for e in events if e.WhichOneof("event") == "step"]
    check("EditStream: the 2 denoised steps of 4 at strength 0.5, then the edit", steps == [(1, 2), (2, 2)]
          and events[-1].WhichOneof("event") == "result", str(steps))
    check("streamed edit equals the unary one",
          list(events[-1].result.result.motion.positions) == list(edited.result.motion.positions))
    try:
        bad = motion_pb2.EditRequest()
        bad.CopyFrom(ed)
        bad.request.frames = 28
        stub.Edit(bad, metadata=auth, timeout=30)
        check("an edit with frames is refused", False)
    except grpc.RpcError as e:
        check("an edit with frames is INVALID_ARGUMENT naming request.frames",
              e.code() == grpc.StatusCode.INVALID_ARGUMENT and "request.frames" in e.details(), e.details())

    # Transfer: the generated motion's effort onto another prompt, absolute and relative.
    tr = motion_pb2.TransferRequest(source=resp.motion)
    tr.request.prompt, tr.request.seed, tr.request.steps = "a person walks forward", 4, 4
    moved = stub.Transfer(tr, metadata=auth, timeout=120)
    src = {r.region: r for r in moved.source}
    # 31 feature frames measured, 28 generated: the collective effort per frame is carried.
    check("Transfer asks the source's peak and per-frame collective effort in every region",
          len(moved.result.requested) == 7 and all(
              abs(r.peak - src[r.region].peak) < 1e-5 + 1e-4 * src[r.region].peak and
              abs(r.collective - src[r.region].collective * 27 / 30) < 1e-4 + 1e-4 * src[r.region].collective
              for r in moved.result.requested), str(moved.result.requested))
    tr.relative, tr.source_prompt = True, "a person waves both hands"
    rel = stub.Transfer(tr, metadata=auth, timeout=120)
    check("relative Transfer reports both plain motions' effort", len(rel.source_typical) == 7 and len(rel.target_typical) == 7)

    try:
        stub.Generate(motion_pb2.GenerateRequest(prompt="x", frames=5000), metadata=auth, timeout=30)
        check("frames 5000 is refused", False)
    except grpc.RpcError as e:
        check("frames 5000 is INVALID_ARGUMENT naming the field", e.code() == grpc.StatusCode.INVALID_ARGUMENT and "frames" in e.details(),
              e.details())
    try:
        stub.GetModelInfo(motion_pb2.GetModelInfoRequest(), timeout=30)
        check("no token is refused", False)
    except grpc.RpcError as e:
        check("no token is UNAUTHENTICATED", e.code() == grpc.StatusCode.UNAUTHENTICATED)

    server.send_signal(signal.SIGTERM)
    code = server.wait(timeout=90)
    err = server.stderr.read()
    check("SIGTERM stops the server with exit 0", code == 0, err[-2000:])
    check("one log line per request", err.count("request id=") == 12, err[-2000:])
    check("the token is never logged", "py-token" not in err)
    server = None
finally:
    if server is not None:
        server.kill()
    shutil.rmtree(tmp, ignore_errors=True)

check.finish()
