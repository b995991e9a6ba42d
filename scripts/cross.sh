#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Cross-builds for the boards, and the bare-metal size check.
#   scripts/cross.sh [aarch64] [armhf] [m4f]      (default: all three)
# aarch64 / armhf: configure with cmake/<triple>.cmake (Debian's cross gcc), build, and run the C tests (CTest)
#   under qemu-user (the toolchain files set CMAKE_CROSSCOMPILING_EMULATOR to "qemu-<arch> -L /usr/<triple>").
# m4f: build the portable core (firmware/core) and protocol (firmware/protocol) for a Cortex-M4F with
#   arm-none-eabi-gcc -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2, link firmware/mcu/m4f_main.c (runs the 9D
#   estimator) with a minimal startup (firmware/mcu/m4f_startup.c, firmware/mcu/m4f.ld, --specs=nosys.specs) and print the
#   flash/RAM size (arm-none-eabi-size). Linking without any OS layer is the proof that the core needs none.
# Build folders: build-<triple>/, build-m4f/ (ignored by git). Parallelism: $JOBS (default 2).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs=${JOBS:-2}
stages=("$@")
[ ${#stages[@]} -gt 0 ] || stages=(aarch64 armhf m4f)
status=0

need() { command -v "$1" >/dev/null || { echo "cross.sh: $1 not found ($2)" >&2; exit 2; }; }

linux_cross() { # triple qemu
  local triple=$1 qemu=$2 dir="build-$1"
  need "$triple-gcc" "apt-get install gcc-$triple"
  need "$qemu" "apt-get install qemu-user"
  echo "== $triple: configure + build ($dir)"
  mkdir -p "$dir"
  cmake -S . -B "$dir" -G Ninja -DCMAKE_TOOLCHAIN_FILE="$root/cmake/$triple.cmake" \
        -DCMAKE_BUILD_TYPE=RelWithDebInfo -DORIENT_BUILD_BENCH=OFF >"$dir/configure.log" 2>&1 \
    || { echo "!! $triple: configure failed, see $dir/configure.log" >&2; tail -20 "$dir/configure.log" >&2; return 1; }
  local rc=0
  # Keep going past a failed target, so the tests that did build still run (a missing one fails in CTest).
  if ! cmake --build "$dir" -j "$jobs" -- -k 0 >"$dir/build.log" 2>&1; then
    echo "!! $triple: some targets failed to build, see $dir/build.log:" >&2
    grep -E "^FAILED|error:" "$dir/build.log" | head -20 >&2
    rc=1
  fi
  file -b "$dir"/tests/c/test_* 2>/dev/null | head -1 | sed 's/^/   binaries: /'
  echo "== $triple: C tests under $qemu"
  ctest --test-dir "$dir" --output-on-failure -j "$jobs" --timeout 300 || rc=1
  return $rc
}

m4f() {
  local dir=build-m4f cc=arm-none-eabi-gcc
  need $cc "apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi"
  mkdir -p "$dir"
  local arch=(-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard)
  local cflags=("${arch[@]}" -O2 -std=c99 -ffunction-sections -fdata-sections
                -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Wstrict-prototypes -Wmissing-prototypes
                -Wcast-qual -Wundef -Werror -Ifirmware/core/include -Ifirmware/protocol/include)
  local srcs=(firmware/core/src/*.c)
  local proto=(); for f in firmware/protocol/*.c; do [ -e "$f" ] && proto+=("$f"); done
  echo "== m4f: core (${#srcs[@]} files) + protocol (${#proto[@]} files) with $cc ${arch[*]} -O2"
  local objs=()
  for f in "${srcs[@]}" "${proto[@]}"; do
    local o="$dir/$(echo "$f" | tr / _).o"
    $cc "${cflags[@]}" -c "$f" -o "$o"
    objs+=("$o")
  done
  $cc "${cflags[@]}" -c firmware/mcu/m4f_main.c -o "$dir/m4f_main.o"
  $cc "${cflags[@]}" -c firmware/mcu/m4f_startup.c -o "$dir/m4f_startup.o"
  # Only the core/protocol objects, the image's main and startup, newlib's libm/libc (for sinf etc.), nosys stubs.
  $cc "${arch[@]}" -nostartfiles --specs=nosys.specs -Wl,--gc-sections -Wl,-T,firmware/mcu/m4f.ld \
      -Wl,-Map,"$dir/m4f.map" "$dir/m4f_startup.o" "$dir/m4f_main.o" "${objs[@]}" -lm -o "$dir/m4f.elf"
  echo "   libraries compiled (all functions, before --gc-sections):"
  arm-none-eabi-size -t "${objs[@]}" | tail -1 | awk '{printf "     text %s  data %s  bss %s bytes\n", $1, $2, $3}'
  echo "   image $dir/m4f.elf (estimator 9D + startup + libm):"
  arm-none-eabi-size "$dir/m4f.elf" | tail -1 | awk '{printf "     flash (text+data) %d bytes, RAM (data+bss, incl. 4 KiB stack) %d bytes\n", $1+$2, $2+$3}'
  # Same image with -fno-math-errno: sqrtf/sinf then need no errno, so newlib's 1 KiB reentrancy struct drops out.
  $cc "${cflags[@]}" -fno-math-errno -nostartfiles --specs=nosys.specs -Wl,--gc-sections -Wl,-T,firmware/mcu/m4f.ld \
      firmware/mcu/m4f_startup.c firmware/mcu/m4f_main.c "${srcs[@]}" "${proto[@]}" -lm -o "$dir/m4f_noerrno.elf"
  arm-none-eabi-size "$dir/m4f_noerrno.elf" | tail -1 | awk '{printf "     with -fno-math-errno: flash %d bytes, RAM %d bytes\n", $1+$2, $2+$3}'
  # The FPv4-SP unit has no double precision: every double operation left in the core is a library call.
  local dbl
  dbl=$(arm-none-eabi-objdump -d "$dir/m4f.elf" | awk '/^[0-9a-f]+ <.*>:$/ {fn = $2}
        fn != "<main>:" && fn !~ /^<__aeabi/ && /\tbl\t.*<__aeabi_(d|f2d|i2d|l2d|ui2d)/ {n++; f[fn]++}
        END {printf "%d", n; for (k in f) printf " %s%d", k, f[k]; print ""}')
  echo "   soft-float double call sites in the core (function: count): $dbl"
  # Calls to OS-facing functions would show as undefined stubs from nosys: list any that got linked.
  local os
  os=$(arm-none-eabi-nm "$dir/m4f.elf" | grep -E " (_write|_read|_sbrk|_open|_close|malloc|printf)$" | awk '{print $3}' | tr '\n' ' ')
  echo "   OS/libc I/O symbols linked: ${os:-none}"
}

for s in "${stages[@]}"; do
  case "$s" in
    aarch64) linux_cross aarch64-linux-gnu qemu-aarch64 || status=1 ;;
    armhf) linux_cross arm-linux-gnueabihf qemu-arm || status=1 ;;
    m4f) m4f || status=1 ;;
    *) echo "cross.sh: unknown stage '$s' (aarch64, armhf, m4f)" >&2; exit 2 ;;
  esac
done
exit $status
