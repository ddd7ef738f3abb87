"""What the Python tests against a real `effort serve` share: counting checks, training the tiny
run on the sample clips, and starting the server on 127.0.0.1 with a token."""
import re
import subprocess
import sys


class Checks:
    """Counts passed and failed checks, printing each failure; `finish` prints the count and exits."""

    def __init__(self):
        self.passed, self.failed = 0, 0

    def __call__(self, name, cond, detail=""):
        if cond:
            self.passed += 1
        else:
            self.failed += 1
            print(f"FAILED: {name} {detail}", flush=True)

    def finish(self):
        print(f"{self.passed} passed, {self.failed} failed")
        sys.exit(1 if self.failed else 0)


def run_effort(effort, *args):
    """`effort ARGS`; its output and an exit naming the command where it fails."""
    p = subprocess.run([effort, *args], capture_output=True, text=True)
    if p.returncode != 0:
        print(p.stdout, p.stderr)
        raise SystemExit(f"effort {' '.join(args)} failed")


def train_tiny_run(effort, samples, experiment, tmp):
    """The sample clips prepared into TMP/data and a tiny model trained into TMP/run (seconds)."""
    run_effort(effort, "data", "prepare", "--source", samples, "--out", f"{tmp}/data")
    run_effort(effort, "train", experiment, f"data.root={tmp}/data", "denoiser.dim=32", "text.dim=16",
               "train.vae.steps=4", "train.denoiser.steps=4", "train.vae.batch_size=4", "train.denoiser.batch_size=4",
               "train.crop_frames=48", "train.threads=1", "--run-dir", f"{tmp}/run")
    return f"{tmp}/run"


def serve(effort, run, tmp, token):
    """`effort serve` of RUN on 127.0.0.1 (a free port) with TOKEN; returns the process and its port."""
    with open(f"{tmp}/token", "w") as f:
        f.write(token + "\n")
    server = subprocess.Popen([effort, "serve", "--run", run, "--address", "127.0.0.1:0", "--token-file", f"{tmp}/token"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return server, int(re.search(r"listening on port (\d+)", server.stdout.readline()).group(1))
