#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# scripts/ci/packaging.sh - the Python distributions as a new user gets them (issue 11): fresh venvs, plain pip.
#  1. pip install ./host alone: orient --version, python -m orient, the Python API with the C core that pip built
#     into the package (orient.estimate equal to this tree's orientd --replay where it is built), no matplotlib:
#     `orient plot` says which extra to install; then pip install ./sim on top (order host -> sim): imusim works.
#  2. pip install ./sim alone (it brings the host package from ../host): imusim --version, python -m imusim,
#     imusim generate; then pip install ./host on top (order sim -> host).
#  3. No C compiler (CC=false): the host package still installs; orient.Estimator says what is missing.
#  4. pip install -e host -e sim (the developer set-up of scripts/setup.sh): the host stays editable even after
#     pip install -e sim alone.
#  5. The metadata: names orient-imu / orient-imusim, one version (VERSION), License-Expression MIT, the [plot]
#     extra, py.typed in both packages, sim's requirement on orient-imu.
# Works on a copy of the working tree's package sources (so nothing is built inside the checkout). The
# dependencies (numpy, scipy, h5py, ..., and setuptools for the builds) come from the package index once, into a
# wheelhouse ($ORIENT_WHEELHOUSE, default ~/.cache/orient-packaging/wheels); the installs then use it alone.
# Exits non-zero on the first failure, saying which step.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
python=${PYTHON:-python3}
work=$(mktemp -d "${TMPDIR:-/tmp}/orient-packaging.XXXXXX")
trap 'rm -rf "$work"' EXIT
start=$SECONDS
step() { echo "packaging.sh: [$((SECONDS - start)) s] $*"; }
fail() { echo "packaging.sh: FAILED: $*" >&2; exit 1; }

# The package sources as the working tree has them (tracked and new files, not ignored build outputs).
src="$work/src"
mkdir -p "$src"
parts=(host sim firmware/core firmware/app VERSION LICENSE README.md)
if git -C "$root" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  (cd "$root" && git ls-files -co --exclude-standard -- "${parts[@]}" | tar -cf - -T -) | tar -xf - -C "$src"
else  # an exported tree: everything but build outputs
  (cd "$root" && tar -cf - --exclude=build --exclude='*.egg-info' --exclude='_capi*' --exclude=__pycache__ \
     "${parts[@]}") | tar -xf - -C "$src"
fi
[ -f "$src/VERSION" ] || fail "no VERSION file at the repository root"
version=$(tr -d '[:space:]' < "$src/VERSION")

pipq() {  # pip, quiet unless it fails
  if ! "$@" --quiet --disable-pip-version-check >"$work/pip.log" 2>&1; then
    tail -n 40 "$work/pip.log" >&2
    fail "${*#$work/}"
  fi
}
mkvenv() { "$python" -m venv "$work/$1" && echo "$work/$1"; }
clean() { rm -rf "$src/host/build" "$src/sim/build" "$src"/host/src/*.egg-info "$src"/sim/src/*.egg-info \
          "$src"/host/src/orient/_capi*; }
# The dependencies once into a wheelhouse (kept between runs), then every install from it alone (--no-index), so
# the index is asked once and a rerun needs no network at all.
wh=${ORIENT_WHEELHOUSE:-${XDG_CACHE_HOME:-$HOME/.cache}/orient-packaging/wheels}
mkdir -p "$wh"
boot=$(mkvenv boot)
if ! "$boot/bin/pip" download --quiet --disable-pip-version-check -d "$wh" "$src/host" "$src/sim" "setuptools>=77" \
     >"$work/download.log" 2>&1; then
  if ls "$wh"/*.whl >/dev/null 2>&1; then
    step "note: could not refresh $wh from the package index; installing from the wheels already there"
  else
    tail -n 20 "$work/download.log" >&2
    fail "the dependencies could not be downloaded into $wh (no package index?)"
  fi
fi
export PIP_NO_INDEX=1 PIP_FIND_LINKS="$wh"

# a trace to replay, written by the standard library only (the venvs have no imusim in step 1)
trace="$work/trace.csv"
"$python" - "$trace" <<'EOF'
import math, sys
rows = ["t,gx,gy,gz,ax,ay,az,mx,my,mz"]
for i in range(4000):
    t = 1.7e9 + i * 0.005
    w = 0.5 * math.sin(0.7 * i * 0.005)
    mag = f"{20 * math.cos(0.1 * i * 0.005):.6f},{20:.6f},-45" if i % 4 == 0 else ",,"
    acc = "" if i == 100 else "0.3,-0.2,9.8"
    rows.append(f"{t!r},{w:.6f},0.01,-0.02,{acc if acc else ',,'},{mag}")
open(sys.argv[1], "w").write("\n".join(rows) + "\n")
log = ["t,qw,qx,qy,qz"] + [f"{i * 0.01:.2f},{math.cos(i * 0.001):.9f},{math.sin(i * 0.001):.9f},0,0" for i in range(500)]
open(sys.argv[1][:-4] + "-log.csv", "w").write("\n".join(log) + "\n")
EOF
orientd="${ORIENT_BUILD_DIR:-$root/build}/orientd"
# the installed packages must find their own library, not a build tree's
unset ORIENT_BUILD_DIR ORIENT_LIB

# --- 1. host alone, then sim ---------------------------------------------------------------------------------
step "1: pip install ./host in a fresh venv"
v=$(mkvenv host-first)
clean
pipq "$v/bin/pip" install "$src/host"
"$v/bin/python" -c "import orient" || fail "pip install ./host did not install the orient package"
out=$("$v/bin/orient" --version) && [ "$out" = "orient $version" ] || fail "orient --version printed '$out', not 'orient $version'"
out=$(cd "$work" && "$v/bin/python" -m orient --version) && [ "$out" = "orient $version" ] || fail "python -m orient --version: '$out'"
(cd "$work" && "$v/bin/python" - "$trace" "$orientd") <<'EOF' || fail "the Python API of the installed host package"
import subprocess, sys
from pathlib import Path
import numpy as np
import orient
from orient.estimator import library_path
assert "site-packages" in str(library_path()), f"the library is not the package's own: {library_path()}"
tr = orient.read_trace(sys.argv[1])
q = orient.estimate(tr.t, tr.gyr, tr.acc, tr.mag, mode="9d")
assert q.shape == (len(tr), 4) and np.isfinite(q).all()
est = orient.Estimator("6d", tau_acc=2.0)
q6 = est.update_batch(tr.t, tr.gyr, tr.acc)
assert est.bias.shape == (len(tr), 3) and est.flags.shape == (len(tr),)
orientd = Path(sys.argv[2])
if orientd.exists():
    p = subprocess.run([str(orientd), "--replay", sys.argv[1], "--mode", "9d"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    rows = np.array([[float(x) for x in ln.split(",")[:5]] for ln in p.stdout.splitlines()[1:]])
    assert np.max(np.abs(rows[:, 0] - tr.t)) <= 1e-6
    err = np.max(np.abs(rows[:, 1:] - q))
    assert err <= 5.000001e-10, (f"orient.estimate differs from {orientd} --replay by {err} (is that orientd "
                                 "built from this tree's sources?)")
    print(f"packaging.sh: the installed package's estimator equals {orientd} --replay to the printed digit")
else:
    print(f"packaging.sh: note: {orientd} not built: the estimator was not compared with orientd --replay")
EOF
"$v/bin/python" -c "import matplotlib" 2>/dev/null && fail "matplotlib was installed although it is only the [plot] extra"
set +e
msg=$(cd "$work" && "$v/bin/orient" plot "$work/trace-log.csv" -o "$work/p.png" 2>&1); rc=$?
set -e
[ $rc -eq 2 ] && grep -q "orient-imu\[plot\]" <<<"$msg" || fail "orient plot without matplotlib: rc $rc, '$msg'"
"$v/bin/python" -c "import imusim" 2>/dev/null && fail "the host package installed imusim"
step "1: pip install ./sim on top (host first, then sim)"
clean
pipq "$v/bin/pip" install "$src/sim"
out=$("$v/bin/imusim" --version) && [ "$out" = "imusim $version" ] || fail "imusim --version (host then sim): '$out'"
"$v/bin/imusim" generate static --preset mpu9250 --rate 100 --duration 2 --seed 1 -o "$work/s1.csv" >/dev/null \
  || fail "imusim generate (host then sim)"
"$v/bin/orient" --version >/dev/null || fail "orient --version after installing sim"

# --- 2. sim alone, then host ---------------------------------------------------------------------------------
step "2: pip install ./sim alone in a fresh venv"
v=$(mkvenv sim-first)
clean
pipq "$v/bin/pip" install "$src/sim"
out=$("$v/bin/imusim" --version) && [ "$out" = "imusim $version" ] || fail "imusim --version (sim alone): '$out'"
out=$(cd "$work" && "$v/bin/python" -m imusim --version) && [ "$out" = "imusim $version" ] || fail "python -m imusim --version: '$out'"
"$v/bin/imusim" generate handheld --preset mpu9250 --rate 200 --duration 3 --seed 2 -o "$work/s2.csv" >/dev/null \
  || fail "imusim generate (sim alone)"
(cd "$work" && "$v/bin/python" -c "import orient, sys; tr = orient.read_trace(sys.argv[1]); \
  q = orient.estimate(tr.t, tr.gyr, tr.acc, tr.mag); assert q.shape == (len(tr), 4)" "$work/s2.csv") \
  || fail "orient.estimate on a generated trace (sim alone)"
step "2: pip install ./host on top (sim first, then host)"
clean
pipq "$v/bin/pip" install "$src/host"
"$v/bin/orient" --version >/dev/null && "$v/bin/imusim" --version >/dev/null || fail "sim then host"

# --- 3. no compiler --------------------------------------------------------------------------------------------
step "3: pip install ./host without a C compiler"
v=$(mkvenv no-compiler)
clean
CC=false pipq "$v/bin/pip" install "$src/host"
"$v/bin/orient" --version >/dev/null || fail "the host package did not install without a compiler"
set +e
msg=$(cd "$work" && "$v/bin/python" -c "import orient; orient.Estimator()" 2>&1); rc=$?
set -e
[ $rc -ne 0 ] && grep -q "EstimatorUnavailable: orient.Estimator needs the Orient C core" <<<"$msg" \
  && grep -q "pip install ./host" <<<"$msg" || fail "Estimator without the library: rc $rc, '$msg'"

# --- 4. editable (developer) install -----------------------------------------------------------------------------
step "4: pip install -e host -e sim, then pip install -e sim alone"
v=$(mkvenv editable)
clean
pipq "$v/bin/pip" install -e "$src/host" -e "$src/sim"
pipq "$v/bin/pip" install -e "$src/sim"
loc=$("$v/bin/python" -c "import orient, imusim; print(orient.__file__, imusim.__file__)")
case "$loc" in "$src/host/src/orient/__init__.py $src/sim/src/imusim/__init__.py") ;;
  *) fail "editable installs not used: $loc" ;; esac
"$v/bin/orient" --version >/dev/null && "$v/bin/imusim" --version >/dev/null || fail "editable commands"

# --- 5. metadata -------------------------------------------------------------------------------------------------
step "5: metadata"
"$work/sim-first/bin/python" - "$version" <<'EOF' || fail "metadata"
import sys
from importlib import metadata as md
from importlib.resources import files
v = sys.argv[1]
for dist, pkg in (("orient-imu", "orient"), ("orient-imusim", "imusim")):
    m = md.metadata(dist)
    assert m["Version"] == v, (dist, m["Version"], v)
    assert m["License-Expression"] == "MIT", (dist, m["License-Expression"])
    assert "plot" in (m.get_all("Provides-Extra") or []), dist
    assert files(pkg).joinpath("py.typed").is_file(), f"{pkg} has no py.typed"
    assert any(f.name == "LICENSE" for f in md.files(dist)), f"{dist} carries no LICENSE file"
req = [r for r in md.requires("orient-imusim") if r.startswith("orient-imu")]
assert len(req) == 1 and ("@ file:" in req[0] or ">=" in req[0]), req
assert not any(r.startswith("matplotlib") and "extra" not in r for r in md.requires("orient-imu"))
print("packaging.sh: metadata ok:", req[0])
EOF
step "all passed (version $version)"
