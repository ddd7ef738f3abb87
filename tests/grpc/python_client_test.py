#!/usr/bin/env python3
"""A client in a second language against a real `effort serve` on 127.0.0.1: Debian's
python3-grpcio with stubs generated from proto/effort/v1/motion.proto at build time.
Trains a tiny run, serves it, and checks health, reflection, every RPC, a bad request, the
bearer token, and a graceful stop on SIGTERM. Prints 'N passed, N failed' and exits non-zero on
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

passed, failed = 0, 0


def check(name, cond, detail=""):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print(f"FAILED: {name} {detail}", flush=True)


def run(*args):
    p = subprocess.run([a.effort, *args], capture_output=True, text=True)
    if p.returncode != 0:
        print(p.stdout, p.stderr)
        raise SystemExit(f"effort {' '.join(args)} failed")


tmp = tempfile.mkdtemp(prefix="effort_pyclient_")
server = None
try:
    run("data", "prepare", "--source", a.samples, "--out", f"{tmp}/data")
    run("train", a.experiment, f"data.root={tmp}/data", "denoiser.dim=32", "text.dim=16", "train.vae.steps=4",
        "train.denoiser.steps=4", "train.vae.batch_size=4", "train.denoiser.batch_size=4", "train.crop_frames=48",
        "train.threads=1", "--run-dir", f"{tmp}/run")
    with open(f"{tmp}/token", "w") as f:
        f.write("py-token\n")
    server = subprocess.Popen([a.effort, "serve", "--run", f"{tmp}/run", "--address", "127.0.0.1:0", "--token-file", f"{tmp}/token"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = server.stdout.readline()
    port = int(re.search(r"listening on port (\d+)", line).group(1))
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

    events = list(stub.GenerateStream(req, metadata=auth, timeout=120))
    steps = [e.step for e in events if e.WhichOneof("event") == "step"]
    check("GenerateStream: steps 1..4 then the motion", steps == [1, 2, 3, 4] and events[-1].WhichOneof("event") == "result")
    check("streamed motion equals the unary one", list(events[-1].result.motion.positions) == list(resp.motion.positions))

    eff = stub.ComputeEffort(motion_pb2.ComputeEffortRequest(motion=resp.motion), metadata=auth, timeout=30)
    check("ComputeEffort agrees with Generate's measurement",
          all(abs(x.peak - y.peak) < 1e-6 and abs(x.collective - y.collective) < 1e-5 for x, y in zip(eff.regions, resp.measured)))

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
    check("one log line per request", err.count("request id=") == 6, err[-2000:])
    check("the token is never logged", "py-token" not in err)
    server = None
finally:
    if server is not None:
        server.kill()
    shutil.rmtree(tmp, ignore_errors=True)

print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
