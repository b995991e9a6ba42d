# SPDX-License-Identifier: MIT
"""Packaging (issue 11): distribution names, one version, the MIT license, ``--version``, ``python -m``, the
optional plotting extra. Quick checks on the tree and the installed commands; the fresh-venv installs (pip install
./host, ./sim, alone and in both orders, no compiler, editable) are scripts/ci/packaging.sh, run here only with
ORIENT_TEST_PACKAGING=1 (CI runs the script itself).
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
VERSION = (REPO / "VERSION").read_text().strip()

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None


def pyproject(part: str) -> dict:
    if tomllib is None:
        pytest.skip("tomllib needs Python 3.11")
    return tomllib.loads((REPO / part / "pyproject.toml").read_text())


def test_version_is_one_number_from_one_place():
    import imusim
    import orient

    assert re.fullmatch(r"\d+\.\d+\.\d+", VERSION)
    assert orient.__version__ == VERSION and imusim.__version__ == VERSION
    for part in ("host", "sim"):
        assert pyproject(part)["project"]["dynamic"][0] == "version"
        assert "version" not in pyproject(part)["project"]
    # CMake's project() version (orient/version.h, the manifests): read from the same file, or the same number
    cmake = (REPO / "CMakeLists.txt").read_text()
    m = re.search(r"project\(\s*orient\s+VERSION\s+(\S+)", cmake)
    assert m, "no project(orient VERSION ...) in CMakeLists.txt"
    reads = re.search(r'file\(STRINGS\s+"\$\{CMAKE_CURRENT_SOURCE_DIR\}/VERSION"\s+(\w+)', cmake)
    assert reads and m.group(1) == "${" + reads.group(1) + "}", \
        f"CMakeLists.txt project() has its own version {m.group(1)} instead of reading VERSION"


def test_distribution_names_and_metadata():
    host, sim = pyproject("host")["project"], pyproject("sim")["project"]
    # `orient` and `imusim` on the package index are unrelated projects (checked with pip index versions)
    assert host["name"] == "orient-imu" and sim["name"] == "orient-imusim"
    assert host["scripts"] == {"orient": "orient.cli:main"} and sim["scripts"] == {"imusim": "imusim.cli:main"}
    for p in (host, sim):
        assert p["license"] == "MIT" and p["license-files"] == ["LICENSE"]
        assert any(d.startswith("matplotlib") for d in p["optional-dependencies"]["plot"])
    # a headless board needs numpy, pyserial, smbus2: matplotlib is only the [plot] extra
    assert not any(d.startswith("matplotlib") for d in host["dependencies"])
    assert {re.split(r"[<>=!~ ]", d)[0] for d in host["dependencies"]} == {"numpy", "pyserial", "smbus2"}
    assert "dependencies" in sim["dynamic"]  # orient-imu with a version bound: sim/setup.py
    setup = (REPO / "sim" / "setup.py").read_text()
    assert 'f"orient-imu>={version},<{upper}"' in setup and "orient-imu @ " in setup


def test_license_files():
    text = (REPO / "LICENSE").read_text()
    assert text.startswith("MIT License") and "Copyright (c) 2026 the Orient authors" in text
    for part in ("host", "sim"):
        assert (REPO / part / "LICENSE").resolve() == (REPO / "LICENSE").resolve()


def test_every_source_file_has_an_spdx_line():
    p = subprocess.run(["git", "-C", str(REPO), "ls-files"], capture_output=True, text=True)
    if p.returncode != 0:
        pytest.skip("not a git checkout")
    names = [f for f in p.stdout.splitlines()
             if re.search(r"(\.c|\.h|\.cpp|\.py|\.sh|\.cmake|(^|/)CMakeLists\.txt)$", f) and (REPO / f).is_file()]
    missing = [f for f in names if "SPDX-License-Identifier: MIT" not in "".join(
        (REPO / f).read_text(errors="replace").splitlines(keepends=True)[:3])]
    assert not missing, f"no 'SPDX-License-Identifier: MIT' in the first lines of: {', '.join(missing)}"


def test_typed_packages():
    for pkg in ("host/src/orient", "sim/src/imusim"):
        assert (REPO / pkg / "py.typed").is_file()


@pytest.mark.parametrize("module", ["orient", "imusim"])
def test_version_and_python_m(module):
    p = subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == f"{module} {VERSION}"
    p = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True)
    assert p.returncode == 0 and f"usage: {module}" in p.stdout


BLOCK_MATPLOTLIB = "import sys; sys.modules['matplotlib'] = None; "


def test_plot_without_matplotlib_names_the_extra(tmp_path):
    log = tmp_path / "log.csv"
    log.write_text("t,qw,qx,qy,qz\n" + "".join(f"{i / 100},1,0,0,0\n" for i in range(50)))
    code = BLOCK_MATPLOTLIB + "from orient.cli import main; sys.exit(main(sys.argv[1:]))"
    p = subprocess.run([sys.executable, "-c", code, "plot", str(log), "-o", str(tmp_path / "p.png")],
                       capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    assert "pip install 'orient-imu[plot]'" in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "p.png").exists()


def test_imusim_plot_without_matplotlib_names_the_extra(tmp_path):
    from imusim.cli import main as imusim_main

    trace = tmp_path / "s.csv"
    assert imusim_main(["generate", "static", "--preset", "noise_free", "--rate", "50", "--duration", "1",
                        "-o", str(trace)]) == 0
    code = BLOCK_MATPLOTLIB + "from imusim.cli import main; sys.exit(main(sys.argv[1:]))"
    p = subprocess.run([sys.executable, "-c", code, "plot", str(trace), "-o", str(tmp_path / "p.png")],
                       capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    assert "pip install 'orient-imusim[plot]'" in p.stderr and "Traceback" not in p.stderr


def test_board_commands_do_not_import_matplotlib():
    """`orient log` and friends load without matplotlib (their imports happen before any I/O)."""
    code = BLOCK_MATPLOTLIB + ("import orient.cli, orient.log, orient.listen, orient.send, orient.record, "
                               "orient.probe, orient.estimator; print('ok')")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr


@pytest.mark.skipif(os.environ.get("ORIENT_TEST_PACKAGING") != "1",
                    reason="fresh-venv installs take minutes: CI runs scripts/ci/packaging.sh (or set "
                           "ORIENT_TEST_PACKAGING=1)")
def test_fresh_venvs():
    p = subprocess.run(["bash", str(REPO / "scripts" / "ci" / "packaging.sh")], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
