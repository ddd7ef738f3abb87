"""Builds effort_client with its gRPC stubs generated from the project's proto/ at build time, so
the package always speaks the checkout's contract and nothing generated is committed. The stubs
go under effort_client/_proto, not a top-level `effort`, so they cannot clobber another package
of that name; their imports are rewritten to match."""
import glob
import importlib.util
import os
import re
import shutil
import subprocess
import sys

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.errors import ExecError

HERE = os.path.dirname(os.path.abspath(__file__))
PROTO_DIR = os.environ.get("EFFORT_PROTO_DIR", os.path.join(HERE, "..", "..", "proto"))
PREFIX = "effort_client._proto"


def _tool(env, name):
    path = os.environ.get(env) or shutil.which(name) or ""
    return path if path and os.access(path, os.X_OK) else None


def _protoc_command():
    protoc = _tool("EFFORT_PROTOC", "protoc")
    plugin = _tool("EFFORT_GRPC_PYTHON_PLUGIN", "grpc_python_plugin")
    if protoc and plugin:
        return [protoc, "--plugin=protoc-gen-grpc_python=" + plugin]
    if importlib.util.find_spec("grpc_tools"):  # grpcio-tools bundles both, where Debian's are absent
        return [sys.executable, "-m", "grpc_tools.protoc"]
    missing = [name + (" (%s=%s)" % (env, os.environ[env]) if os.environ.get(env) else "")
               for name, env, path in (("protoc", "EFFORT_PROTOC", protoc),
                                       ("grpc_python_plugin", "EFFORT_GRPC_PYTHON_PLUGIN", plugin)) if not path]
    raise ExecError(
        "effort_client: cannot generate the gRPC stubs: %s not found (on Debian: apt-get install "
        "protobuf-compiler protobuf-compiler-grpc; or set EFFORT_PROTOC / EFFORT_GRPC_PYTHON_PLUGIN, "
        "or install grpcio-tools)" % " and ".join(missing))


def generate(out):
    protos = sorted(glob.glob(os.path.join(PROTO_DIR, "effort", "v1", "*.proto")))
    if not protos:
        raise ExecError("effort_client: no proto files under %s/effort/v1 (build from the project's "
                        "checkout, or set EFFORT_PROTO_DIR)" % os.path.abspath(PROTO_DIR))
    os.makedirs(out, exist_ok=True)
    cmd = _protoc_command() + ["--proto_path=" + PROTO_DIR, "--python_out=" + out,
                               "--grpc_python_out=" + out] + protos
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise ExecError("effort_client: %s failed:\n%s" % (" ".join(cmd), result.stderr))
    generated = []
    for root, _, files in os.walk(out):
        if root != out:
            generated.append(os.path.join(root, "__init__.py"))
            open(generated[-1], "a").close()
        for name in files:
            if name.endswith(".py") and name != "__init__.py":
                path = os.path.join(root, name)
                with open(path) as f:
                    text = f.read()
                # protoc writes absolute `effort.v1` imports and module names.
                text = re.sub(r"^from effort\.", "from %s.effort." % PREFIX, text, flags=re.M)
                text = text.replace("(DESCRIPTOR, 'effort.", "(DESCRIPTOR, '%s.effort." % PREFIX)
                with open(path, "w") as f:
                    f.write(text)
                generated.append(path)
    generated.append(os.path.join(out, "__init__.py"))
    open(generated[-1], "a").close()
    return generated


class BuildPyWithStubs(build_py):
    def run(self):
        super().run()
        # An editable install imports from the source tree, so its stubs must be there (git-ignored).
        base = HERE if getattr(self, "editable_mode", False) else self.build_lib
        self._stubs = generate(os.path.join(base, *PREFIX.split(".")))

    def get_outputs(self, include_bytecode=1):
        return super().get_outputs(include_bytecode) + list(getattr(self, "_stubs", []))


setup(cmdclass={"build_py": BuildPyWithStubs})
