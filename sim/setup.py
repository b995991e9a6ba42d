# SPDX-License-Identifier: MIT
"""Build hooks of the orient-imusim distribution (the rest of the metadata is in pyproject.toml).

- The version is the repository's VERSION file (the one version number of Orient); an sdist carries it in PKG-INFO.
- The simulator needs the host package of the same release: ``orient-imu>=V,<NEXT_MINOR`` (for 0.x,
  ``<0.(x+1)``; else ``<MAJOR+1``). Built from a source checkout (``pip install ./sim``), the requirement
  points at the checkout's own ``host`` directory instead (``orient-imu @ file:///.../host``: the same VERSION, so
  the range holds), so a fresh venv gets both without a package index. Not for an editable build or an sdist (see
  build_backend/orient_sim_backend.py): ``pip install -e host -e sim`` resolves the range to the editable host.
"""
import os
import re
from pathlib import Path

from setuptools import setup

HERE = Path(__file__).resolve().parent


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


def host_requirements(version: str, here: Path) -> list:
    major, minor, _ = (int(x) for x in version.split("."))
    upper = f"0.{minor + 1}" if major == 0 else f"{major + 1}"
    host = here.parent / "host"
    in_checkout = (host / "pyproject.toml").is_file() and (host / "src" / "orient" / "__init__.py").is_file()
    if in_checkout and not os.environ.get("ORIENT_SIM_HOST_BY_VERSION"):  # set by build_backend/orient_sim_backend.py
        # pip takes a URL requirement or a version range for one name, not both; the checkout's host has this
        # same VERSION, so the range below holds
        return [f"orient-imu @ {host.as_uri()}"]
    return [f"orient-imu>={version},<{upper}"]


VERSION = read_version(HERE)
setup(version=VERSION,
      install_requires=host_requirements(VERSION, HERE) + ["numpy>=1.22", "scipy>=1.7", "h5py>=3.0", "tqdm>=4.60"])
