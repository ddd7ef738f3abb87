#!/usr/bin/env python3
"""The Python client package, clients/python, as a user gets it: installed offline from a copy of
the checkout (so its build writes nothing into the source tree) into a venv over Debian's
python3-grpcio, python3-protobuf and python3-numpy, with its stubs generated from proto/ at build
time; then driven, with the venv's python, against a real `effort serve` on a tiny trained run.
Prints 'N passed, N failed' and exits non-zero on any failure."""
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback

from served_run import Checks, serve, train_tiny_run  # noqa: E402

check = Checks()


def raises(fn, kind):
    try:
        fn()
    except kind as e:
        return e
    return None


def drive(port, token):
    """Runs under the venv's python: every call of effort_client.Client against the server."""
    import numpy as np
    import effort_client
    from effort_client import Asked, Client, EffortError
    import grpc
    import importlib.util

    check("effort_client is imported from the venv", effort_client.__file__.startswith(sys.prefix), effort_client.__file__)
    check("the stubs do not claim a top-level `effort` package", importlib.util.find_spec("effort") is None)
    target = f"127.0.0.1:{port}"
    c = Client(target, token=token, timeout=120)
    c.ready(30)

    info = c.info()
    check("info() names the regions", info.regions[:2] == ["root", "left_lower"] and len(info.regions) == 7, str(info.regions))
    check("info() has the baseline and the limits", list(info.baseline) == info.regions and info.frame_multiple == 4
          and info.min_frames <= 32 <= info.max_frames and info.default_steps > 0, str(info))
    check("info() lists the vocabulary", "person" in info.vocabulary)
    check("info() has the skeleton", len(info.skeleton.joints) == 22 and len(info.skeleton.parents) == 22)

    prompt = "a person waves both hands"
    g = c.generate(prompt, frames=30, steps=4, seed=3, regions={"left_upper": 1.3, "right_upper": 0})
    check("generate: 32 frames of 22 joints, float32, finite", g.joints.shape == (32, 22, 3) and g.joints.dtype == np.float32
          and bool(np.isfinite(g.joints).all()), f"{g.joints.shape} {g.joints.dtype}")
    lu = g.effort.requested.get("left_upper")
    check("generate: the requested left_upper is reported as a scale", lu is not None and lu.peak > 0
          and lu.peak_asked == Asked.SCALE and lu.collective_asked == Asked.SCALE, str(lu))
    check("generate: right_upper asked still", g.effort.requested["right_upper"].peak_asked == Asked.STILL,
          str(g.effort.requested["right_upper"]))
    check("generate: measured effort in 7 regions", list(g.effort.measured) == info.regions
          and all(r.peak >= 0 and r.collective >= 0 for r in g.effort.measured.values()), str(g.effort.measured))
    check("generate: seconds, batch size, no unknown words", g.seconds > 0 and g.batch_size >= 1 and g.unknown_words == [],
          f"{g.seconds} {g.batch_size} {g.unknown_words}")

    a = c.generate(prompt, frames=30, steps=4, seed=3, regions={"left_upper": {"peak": 0.05}})
    lu = a.effort.requested["left_upper"]
    check("generate: an absolute peak is asked as given", abs(lu.peak - 0.05) < 1e-6 and lu.peak_asked == Asked.ABSOLUTE
          and lu.collective_asked == Asked.OVERALL, str(lu))

    odd = c.generate("a person zorbles", frames=8, steps=2, seed=1)
    check("generate: made-up words are unknown_words", odd.unknown_words == ["zorbles"], str(odd.unknown_words))

    seen = []
    s = c.generate(prompt, frames=30, steps=4, seed=3, regions={"left_upper": 1.3, "right_upper": 0},
                   progress=lambda step, steps: seen.append((step, steps)))
    check("generate(progress=...): steps 1..4 in order", seen == [(1, 4), (2, 4), (3, 4), (4, 4)], str(seen))
    check("the streamed motion equals the unary one", np.array_equal(s.joints, g.joints))
    seen = []
    c.generate(prompt, frames=8, seed=1, progress=lambda step, steps: seen.append((step, steps)))
    check("steps=None takes the run's default", [x for x, _ in seen] == list(range(1, info.default_steps + 1))
          and all(n == info.default_steps for _, n in seen), str(seen))

    def stop(step, steps):
        raise KeyboardInterrupt("stop")
    check("a raising progress callback stops the call with its own exception",
          raises(lambda: c.generate(prompt, frames=30, steps=4, progress=stop), KeyboardInterrupt) is not None)

    e = c.edit(g, prompt, strength=0.5, keep_unnamed=True, regions={"left_upper": 1.5}, steps=4, seed=2)
    check("edit: the edit and its input on 28 frames", e.joints.shape == (28, 22, 3) and e.input.shape == (28, 22, 3),
          f"{e.joints.shape} {e.input.shape}")
    asked, own = e.effort.requested["left_upper"], e.input_effort["left_upper"]
    check("edit: 1.5x the input's own left_upper peak", abs(asked.peak - 1.5 * own.peak) < 1e-5 + 1e-4 * own.peak
          and asked.peak_asked == Asked.SCALE, f"{asked} {own}")
    check("edit: distances and foot skating", e.untouched_distance_m >= 0 and e.reconstruction_distance_m >= 0
          and e.foot_skate >= 0 and e.reconstruction_foot_skate > 0, str(e))
    seen = []
    e2 = c.edit(g.joints, prompt, strength=0.5, keep_unnamed=True, regions={"left_upper": 1.5}, steps=4, seed=2,
                progress=lambda step, steps: seen.append((step, steps)))
    check("edit(progress=...) of a plain array: the 2 denoised steps of 4", seen == [(1, 2), (2, 2)], str(seen))
    check("the streamed edit equals the unary one", np.array_equal(e2.joints, e.joints))

    t = c.transfer(g, "a person walks forward", steps=4, seed=4)
    check("transfer: the source's length, every region asked", t.joints.shape == (28, 22, 3) and len(t.source) == 7
          and len(t.effort.requested) == 7 and t.source_typical == {}, f"{t.joints.shape} {len(t.source)}")
    r = c.transfer(g, "a person walks forward", relative=True, source_prompt=prompt, steps=4, seed=4)
    check("transfer(relative=True): both plain motions' effort", len(r.source_typical) == 7 and len(r.target_typical) == 7)

    eff = c.effort(g.joints)
    check("effort(): every region, as generate measured", list(eff) == info.regions and all(
        abs(eff[k].peak - m.peak) < 1e-6 and abs(eff[k].collective - m.collective) < 1e-5
        for k, m in g.effort.measured.items()), str(eff))

    for what, call, needle in (
            ("frames=-4", lambda: c.generate(prompt, frames=-4), "frames"),
            ("an unknown region", lambda: c.generate(prompt, frames=8, regions={"left_wing": 1.2}), "left_wing"),
            ("frames=-4 streamed", lambda: c.generate(prompt, frames=-4, progress=lambda *_: None), "frames"),
            ("a relative transfer without source_prompt", lambda: c.transfer(g, prompt, relative=True), "")):
        err = raises(call, EffortError)
        check(f"{what}: EffortError INVALID_ARGUMENT with the server's message", err is not None
              and err.code == grpc.StatusCode.INVALID_ARGUMENT and needle in err.message
              and str(err) == "INVALID_ARGUMENT: " + err.message, repr(err))
    check("a malformed motion is a ValueError", raises(lambda: c.effort(np.zeros((4, 22))), ValueError) is not None)
    check("a malformed region is a TypeError", raises(lambda: c.generate(prompt, regions={"root": "big"}), TypeError) is not None)

    with Client(target, token="wrong-token") as bad:
        for what, call in (("info", bad.info), ("a stream", lambda: bad.generate(prompt, frames=8, progress=lambda *_: None))):
            err = raises(call, EffortError)
            check(f"a wrong token on {what}: EffortError UNAUTHENTICATED", err is not None
                  and err.code == grpc.StatusCode.UNAUTHENTICATED, repr(err))
    err = raises(Client("127.0.0.1:1", timeout=10).info, EffortError)
    check("no server: EffortError UNAVAILABLE", err is not None and err.code == grpc.StatusCode.UNAVAILABLE, repr(err))
    c.close()


def sh(cmd, env=None, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, env=env, **kw)


def main():
    import argparse
    ap = argparse.ArgumentParser()
    ap.add_argument("--effort", required=True)
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--samples", required=True)
    ap.add_argument("--experiment", required=True)
    a = ap.parse_args()

    tmp = tempfile.mkdtemp(prefix="effort_pypackage_")
    server = None
    try:
        t0 = time.time()
        src = os.path.join(tmp, "src")
        shutil.copytree(os.path.join(a.source_dir, "clients", "python"), os.path.join(src, "clients", "python"),
                        ignore=shutil.ignore_patterns("build", "dist", "*.egg-info", "__pycache__", "_proto"))
        shutil.copytree(os.path.join(a.source_dir, "proto"), os.path.join(src, "proto"))
        venv = os.path.join(tmp, "venv")
        p = sh([sys.executable, "-m", "venv", "--system-site-packages", venv])
        if p.returncode != 0:
            raise SystemExit(f"python3 -m venv failed (python3-venv installed?):\n{p.stdout}{p.stderr}")
        py = os.path.join(venv, "bin", "python")
        pip = [py, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index", "clients/python"]
        env = dict(os.environ, PIP_NO_CACHE_DIR="1", PIP_DISABLE_PIP_VERSION_CHECK="1")

        p = sh(pip, env=dict(env, EFFORT_PROTOC="/nonexistent/protoc"), cwd=src)
        check("without protoc the build fails naming it", p.returncode != 0 and "protoc (EFFORT_PROTOC=/nonexistent/protoc) not found"
              in p.stdout + p.stderr, (p.stdout + p.stderr)[-1500:])
        p = sh(pip, env=env, cwd=src)
        check("pip installs the package offline", p.returncode == 0 and "Successfully installed effort-client" in p.stdout,
              (p.stdout + p.stderr)[-3000:])
        check("the build generates no stubs into the package's sources",
              not os.path.exists(os.path.join(src, "clients", "python", "effort_client", "_proto")))
        print(f"installed in {time.time() - t0:.1f} s", flush=True)
        if p.returncode != 0:
            return

        t0 = time.time()
        run = train_tiny_run(a.effort, a.samples, a.experiment, tmp)
        print(f"trained in {time.time() - t0:.1f} s", flush=True)
        server, port = serve(a.effort, run, tmp, "pkg-token")

        t0 = time.time()
        # Outside the source tree, so that only the installed package can be imported.
        try:
            p = sh([py, os.path.abspath(__file__), "--drive", str(port), "pkg-token"], cwd=tmp, timeout=480)
            out = p.stdout + p.stderr
        except subprocess.TimeoutExpired as e:
            out = f"{e.stdout or ''}{e.stderr or ''}\ntimed out after {e.timeout} s"
        print(out, end="", flush=True)
        m = re.search(r"^(\d+) passed, (\d+) failed$", out, re.M)
        check("the checks under the venv ran to the end", m is not None)
        if m:
            check.passed += int(m.group(1))
            check.failed += int(m.group(2))
        print(f"driven in {time.time() - t0:.1f} s", flush=True)

        server.send_signal(signal.SIGTERM)
        code = server.wait(timeout=90)
        check("SIGTERM stops the server with exit 0", code == 0, server.stderr.read()[-2000:])
        server = None
    finally:
        if server is not None:
            server.kill()
            server.wait()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--drive"]:
        try:
            drive(int(sys.argv[2]), sys.argv[3])
        except Exception:
            traceback.print_exc()
            check("the checks ran to the end", False)
        check.finish()
    main()
    check.finish()
