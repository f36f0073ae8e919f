"""Builds and installs the Python package oldex from a clone of the repository.

    /usr/bin/python3 -m venv --system-site-packages .venv
    .venv/bin/pip install --no-build-isolation ./clients/python

The C++ core is built with the repository's CMake (target oldex_python) in build-python/ at
the repository's root, or in $OLDEX_BUILD_DIR (relative to the repository's root unless
absolute; an existing build is reused).  numpy,
scikit-learn, pandas and grpcio come from Debian (deploy/install-deps.sh); nothing is
downloaded.
"""

import os
import re
import shutil
import subprocess
import sys

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def project_version():
    """The version CMake's project(VERSION) states: one place for every program and package."""
    with open(os.path.join(ROOT, "CMakeLists.txt"), encoding="utf-8") as f:
        found = re.search(r"project\(oldex\s+VERSION\s+([0-9][0-9.]*)", f.read())
    if not found:
        sys.exit(f"oldex: no project(oldex VERSION ...) in {ROOT}/CMakeLists.txt")
    return found.group(1)


class BuildWithCMake(build_py):
    def run(self):
        if not os.path.exists(os.path.join(ROOT, "CMakeLists.txt")):
            sys.exit(f"oldex: {ROOT} is not the repository's root; install from a clone "
                     "(pip install --no-build-isolation ./clients/python)")
        # pip runs this in clients/python: a relative OLDEX_BUILD_DIR is the repository's.
        build = os.path.join(ROOT, os.environ.get("OLDEX_BUILD_DIR") or "build-python")
        if not os.path.exists(os.path.join(build, "CMakeCache.txt")):
            subprocess.check_call(["cmake", "-S", ROOT, "-B", build, "-G", "Ninja",
                                   "-DCMAKE_BUILD_TYPE=Release", "-DOLDEX_BENCHMARKS=OFF",
                                   f"-DPython3_EXECUTABLE={sys.executable}"])
        subprocess.check_call(["cmake", "--build", build, "--target", "oldex_python", "-j",
                               str(os.cpu_count() or 2)])
        super().run()
        # The assembled package: the sources, the compiled core and the API's stubs.
        shutil.copytree(os.path.join(build, "clients", "python", "pkg", "oldex"),
                        os.path.join(self.build_lib, "oldex"), dirs_exist_ok=True)


class BinaryDistribution(Distribution):
    def has_ext_modules(self):
        return True  # the package carries the compiled _core


setup(
    name="oldex",
    version=project_version(),
    description="Exact incremental decision trees (ITI) and on-line context models (OLDEX)",
    packages=["oldex"],
    cmdclass={"build_py": BuildWithCMake},
    distclass=BinaryDistribution,
    python_requires=">=3.9",
)
