# SPDX-License-Identifier: MIT
"""The build backend of orient-imusim: setuptools, told whether the build is an editable one or an sdist.

setup.py points the orient-imu requirement at the checkout's own ``host`` directory for a regular build from a
source checkout (so ``pip install ./sim`` works in a fresh venv without a package index), but not for an editable
one (a developer installs ``-e host -e sim`` together, and a file URL requirement would make pip replace, or
refuse as a conflict, the editable host) nor for an sdist (it is built elsewhere: the version range applies).
"""
import os

from setuptools import build_meta as _setuptools
from setuptools.build_meta import *  # noqa: F401,F403 (every hook not redefined here is setuptools' own)


def _by_version(hook, *args, **kwargs):
    os.environ["ORIENT_SIM_HOST_BY_VERSION"] = "1"
    try:
        return hook(*args, **kwargs)
    finally:
        del os.environ["ORIENT_SIM_HOST_BY_VERSION"]


def prepare_metadata_for_build_editable(metadata_directory, config_settings=None):
    return _by_version(_setuptools.prepare_metadata_for_build_editable, metadata_directory, config_settings)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    return _by_version(_setuptools.build_editable, wheel_directory, config_settings, metadata_directory)


def get_requires_for_build_editable(config_settings=None):
    return _by_version(_setuptools.get_requires_for_build_editable, config_settings)


def build_sdist(sdist_directory, config_settings=None):
    return _by_version(_setuptools.build_sdist, sdist_directory, config_settings)


def get_requires_for_build_sdist(config_settings=None):
    return _by_version(_setuptools.get_requires_for_build_sdist, config_settings)
