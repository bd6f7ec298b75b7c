"""Builds the stylemotion package; the gRPC stubs are generated here, at build
time, from proto/stylemotion/v1/animation.proto with protoc and Debian's
grpc_python_plugin (or grpc_tools, where installed), so no one runs protoc by
hand. STYLEMOTION_PROTO_DIR overrides where the .proto is looked for."""

import os
import shutil
import subprocess

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
PROTO = os.path.join("stylemotion", "v1", "animation.proto")


def proto_dir():
    for candidate in (os.environ.get("STYLEMOTION_PROTO_DIR"),
                      os.path.join(HERE, "..", "..", "proto")):
        if candidate and os.path.isfile(os.path.join(candidate, PROTO)):
            return os.path.abspath(candidate)
    raise RuntimeError(
        f"cannot find {PROTO}: build from the StyleMotion checkout "
        "(client/python) or set STYLEMOTION_PROTO_DIR")


def generate_stubs(out_dir):
    plugin = shutil.which("grpc_python_plugin")
    protoc = shutil.which("protoc")
    if protoc is None or plugin is None:
        raise RuntimeError("generating the stubs needs protoc and "
                           "grpc_python_plugin (apt install protobuf-compiler "
                           "protobuf-compiler-grpc)")
    subprocess.run([protoc, "-I", proto_dir(), f"--python_out={out_dir}",
                    f"--grpc_python_out={out_dir}",
                    f"--plugin=protoc-gen-grpc_python={plugin}", PROTO],
                   check=True)
    init = os.path.join(out_dir, "stylemotion", "v1", "__init__.py")
    with open(init, "w", encoding="utf-8") as f:
        f.write('"""Generated from proto/stylemotion/v1/animation.proto."""\n')


class BuildWithStubs(build_py):
    def run(self):
        super().run()
        generate_stubs(self.build_lib)


setup(cmdclass={"build_py": BuildWithStubs})
