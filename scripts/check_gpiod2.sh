#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Compile-check the libgpiod 2.x data-ready path of firmware/linux/gpio.c (Debian 12 ships libgpiod 1.6 only).
#
# The PyPI sdist of the `gpiod` Python bindings vendors the libgpiod 2.x C library (lib/*.c, include/gpiod.h).
# This script downloads that sdist with pip into a scratch folder (default /tmp/orient-gpiod2; nothing is added
# to the repository), builds the C library from it as a static archive, then compiles gpio.c with
# -DORIENT_GPIOD_API=2 and the project's warning flags and links it, with clock.c and a small driver program
# that opens a timer and a (nonexistent) GPIO chip, against that archive, and runs it.
#   usage: bash scripts/check_gpiod2.sh [SCRATCH_DIR]     env: PIP (default: .venv/bin/pip or pip3), CC (cc)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
work=${1:-/tmp/orient-gpiod2}
cc=${CC:-cc}
pip=${PIP:-}
if [ -z "$pip" ]; then
  if [ -x "$root/.venv/bin/pip" ]; then pip="$root/.venv/bin/pip"; else pip=pip3; fi
fi
mkdir -p "$work"
cd "$work"
sdist=$(ls gpiod-*.tar.gz 2>/dev/null | head -n1 || true)
if [ -z "$sdist" ]; then
  "$pip" download -q --no-deps --no-binary gpiod gpiod -d . >/dev/null
  sdist=$(ls gpiod-*.tar.gz | head -n1)
fi
src=${sdist%.tar.gz}
rm -rf "$src"
tar xzf "$sdist"
libver=$(cat "$src/libgpiod-version.txt" 2>/dev/null || echo unknown)
echo "check_gpiod2: $sdist vendors libgpiod $libver"

# libgpiod 2.x as a static library (the same source list the sdist's setup.py compiles).
mkdir -p build
objs=()
for f in "$src"/lib/*.c; do
  o="build/$(basename "${f%.c}").o"
  "$cc" -std=gnu11 -O1 -D_GNU_SOURCE -DGPIOD_API_VERSION_STR="\"$libver\"" -I"$src/include" -I"$src/lib" \
    -c "$f" -o "$o"
  objs+=("$o")
done
ar rcs build/libgpiod2.a "${objs[@]}"

warn=(-Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Wstrict-prototypes -Wmissing-prototypes
      -Wpointer-arith -Wcast-qual -Wundef -Werror)
inc=(-I"$src/include" -I"$root/firmware/linux/include" -I"$root/firmware/linux" -I"$root/firmware/drivers/include" -I"$root/firmware/drivers" -I"$root/firmware/protocol/include" -I"$root/firmware/core/include")
"$cc" -std=c99 -D_GNU_SOURCE -DORIENT_GPIOD_API=2 "${warn[@]}" "${inc[@]}" -c "$root/firmware/linux/gpio.c" \
  -o build/gpio.o
"$cc" -std=c99 -D_GNU_SOURCE "${warn[@]}" "${inc[@]}" -c "$root/firmware/linux/clock.c" -o build/clock.o
cat > build/main.c <<'C'
#include <stdio.h>
#include <string.h>
#include "gpio.h"
#include "orient/error.h"
int main(void)
{
    orient_drdy d;
    uint64_t ts = 0;
    int n = 0, rc;
    if (strcmp(orient_drdy_api(), "libgpiod 2.x API") != 0) return 1;
    rc = orient_drdy_open_gpio(&d, "/nonexistent/gpiochip99", 17, 100.0, false);
    if (rc != ORIENT_EIO || d.error[0] == 0) return 2;
    printf("check_gpiod2: missing chip reported: %s\n", d.error);
    if (orient_drdy_open_timer(&d, 1000.0) != ORIENT_OK) return 3;
    for (int i = 0; i < 100 && n < 5; i++) {
        rc = orient_drdy_wait(&d, 100, &ts);
        if (rc < 0) return 4;
        n += rc;
    }
    orient_drdy_close(&d);
    printf("check_gpiod2: timer fallback delivered %d ticks, missed %llu\n", n, (unsigned long long)d.missed);
    return n >= 5 ? 0 : 5;
}
C
"$cc" -std=c99 -D_GNU_SOURCE "${inc[@]}" build/main.c build/gpio.o build/clock.o build/libgpiod2.a -o build/check
./build/check
echo "check_gpiod2: OK: firmware/linux/gpio.c compiles and links against libgpiod $libver (ORIENT_GPIOD_API=2)"
