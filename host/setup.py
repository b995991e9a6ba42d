# SPDX-License-Identifier: MIT
"""Build hooks of the orient-imu distribution (the metadata is in pyproject.toml).

- The version is the repository's VERSION file (the one version number of Orient: CMake's project() reads it
  too); an sdist carries it in PKG-INFO.
- In a source checkout (``pip install ./host``: pip builds a local directory in place), the Orient C core,
  its settings-by-name table and the CSV parser (firmware/app/csvparse.c, orient.csvio's fast path) are compiled
  into ``orient/_capi*.so``, the shared library that ``orient.Estimator`` (and orient.csvio) loads with ctypes. It is optional: without a C compiler (or outside a checkout) the package installs without
  it and ``orient.Estimator`` says what is missing. An editable install (``pip install -e host``) does not build
  it: a developer's CMake build (``$ORIENT_BUILD_DIR`` or ``<repo>/build``, target ``orient_capi``) is used, so
  the library never goes stale against the sources.
"""
import os
import re
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FIRMWARE = ROOT / "firmware"


def read_version(here: Path) -> str:
    """The repository's VERSION file, else (building from an sdist) the Version line of PKG-INFO."""
    f = here.parent / "VERSION"
    if f.is_file():
        v = f.read_text(encoding="utf-8").strip()
    else:
        m = None
        pkg = here / "PKG-INFO"
        if pkg.is_file():
            m = re.search(r"^Version:\s*(\S+)", pkg.read_text(encoding="utf-8"), re.M)
        if not m:
            raise SystemExit(f"{here}: cannot find the version: neither {f} nor PKG-INFO (build from the Orient "
                             "source tree or its sdist)")
        v = m.group(1)
    if not re.fullmatch(r"\d+\.\d+\.\d+", v):
        raise SystemExit(f"{f}: '{v}' is not a version of the form MAJOR.MINOR.PATCH")
    return v


class optional_build_ext(build_ext):
    """Builds the core library where it can; never fails the install over it."""

    def run(self):
        if getattr(self, "editable_mode", False):
            print("orient-imu: editable install: orient._capi is not built; orient.Estimator uses the CMake build "
                  "(target orient_capi in $ORIENT_BUILD_DIR or <repo>/build)")
            return
        super().run()

    def get_outputs(self):
        return [] if getattr(self, "editable_mode", False) else super().get_outputs()

    def get_output_mapping(self):
        return {} if getattr(self, "editable_mode", False) else super().get_output_mapping()

    def build_extension(self, ext):
        if self.compiler.compiler_type == "unix":
            # As the CMake build: C99 (no FMA contraction), so the numbers equal orientd's.
            ext.extra_compile_args = ["-std=c99", "-ffp-contract=off"]
        try:
            super().build_extension(ext)
        except Exception as e:  # no compiler, a failed compile: the package is still useful without it
            print(f"orient-imu: WARNING: the C estimator library (orient._capi) was not built: {e}. "
                  "orient.Estimator will say how to get it.")


def extensions():
    core = sorted((FIRMWARE / "core" / "src").glob("*.c"))
    params = FIRMWARE / "app" / "ahrs_params.c"
    csv = FIRMWARE / "app" / "csvparse.c"  # orient.csvio's fast path
    if not core or not params.is_file() or not csv.is_file():
        return []  # not in a source checkout (an sdist): a pure package
    # setuptools takes only paths relative to this directory
    rel = [os.path.relpath(p, HERE).replace(os.sep, "/") for p in core + [params, csv]]
    return [Extension("orient._capi", sources=rel, include_dirs=["../firmware/core/include", "../firmware/app"],
                      optional=True)]


setup(version=read_version(HERE), ext_modules=extensions(), cmdclass={"build_ext": optional_build_ext})
