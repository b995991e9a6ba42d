#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Cross-builds for the boards, and the bare-metal size check.
#   scripts/cross.sh [aarch64] [armhf] [m4f]      (default: all three)
# aarch64 / armhf: configure with cmake/<triple>.cmake (Debian's cross gcc), build, and run the C tests (CTest)
#   under qemu-user (the toolchain files set CMAKE_CROSSCOMPILING_EMULATOR to "qemu-<arch> -L /usr/<triple>").
# m4f: build the portable core, protocol and drivers for a Cortex-M4F (arm-none-eabi-gcc -mcpu=cortex-m4
#   -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2) with CMake and cmake/arm-none-eabi-cortex-m4f.cmake; link
#   firmware/mcu/m4f_main.c (the 9D estimator) with a minimal startup (firmware/mcu/m4f_startup.c, m4f.ld,
#   --specs=nosys.specs) and print the flash/RAM size (linking without any OS layer proves the core needs none);
#   then RUN on qemu-system-arm -M mps2-an386 (a Cortex-M4F; tests/mcu/, semihosting for files and output):
#   every C test of the core, protocol and drivers (tests/c/test_*.c but the hosted test_trace, test_linux_port,
#   test_fuzz_corpus), and the 9D estimator over recorded traces (../shared/datasets/inria, or $ORIENT_M4F_TRACES;
#   skipped with a message when absent), compared row by row with the same program built for the host.
#   Fails when a test fails on the MCU or the MCU's quaternions differ from the host's by more than 1e-5 rad.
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

# Bare-metal Cortex-M4F flags (FPv4-SP: single-precision FPU, hard-float ABI) and the warnings of the host build.
m4f_arch=(-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard)
m4f_warn=(-Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Wstrict-prototypes -Wmissing-prototypes
          -Wcast-qual -Wundef -Werror)

m4f() {
  local dir=build-m4f cc=arm-none-eabi-gcc
  need $cc "apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi"
  need qemu-system-arm "apt-get install qemu-system-arm"
  mkdir -p "$dir"
  local cflags=("${m4f_arch[@]}" -O2 -std=c99 -ffunction-sections -fdata-sections "${m4f_warn[@]}")
  local rc=0

  # 1. The libraries as a microcontroller project's CMake build makes them (toolchain file, no Linux port/tests).
  echo "== m4f: orient::core, orient::protocol, orient::drivers with CMake (cmake/arm-none-eabi-cortex-m4f.cmake, -O2)"
  cmake -S . -B "$dir/lib" -G Ninja -DCMAKE_TOOLCHAIN_FILE="$root/cmake/arm-none-eabi-cortex-m4f.cmake" \
        -DCMAKE_BUILD_TYPE=RelWithDebInfo -DORIENT_BUILD_LINUX=OFF -DORIENT_BUILD_TESTS=OFF \
        -DORIENT_BUILD_BENCH=OFF >"$dir/lib-configure.log" 2>&1 \
    || { echo "!! m4f: configure failed, see $dir/lib-configure.log" >&2; tail -20 "$dir/lib-configure.log" >&2; return 1; }
  cmake --build "$dir/lib" -j "$jobs" >"$dir/lib-build.log" 2>&1 \
    || { echo "!! m4f: library build failed, see $dir/lib-build.log" >&2; grep -E "^FAILED|error:" "$dir/lib-build.log" | head -20 >&2; return 1; }
  local libs=("$dir/lib/firmware/drivers/liborient_drivers.a" "$dir/lib/firmware/protocol/liborient_protocol.a"
              "$dir/lib/firmware/core/liborient_core.a")
  local inc=(-Ifirmware/core/include -Ifirmware/protocol/include -Ifirmware/drivers/include -I"$dir/lib/include")
  echo "   libraries compiled (all functions, before --gc-sections):"
  local l
  for l in "${libs[@]}"; do
    arm-none-eabi-size -t "$l" | tail -1 | awk -v n="${l##*/}" '{printf "     %-22s text %6s  data %4s  bss %4s bytes\n", n, $1, $2, $3}'
  done

  # 2. The size image: the 9D estimator with a minimal startup, no OS (firmware/mcu/).
  $cc "${cflags[@]}" "${inc[@]}" -nostartfiles --specs=nosys.specs -Wl,--gc-sections -Wl,-T,firmware/mcu/m4f.ld \
      -Wl,-Map,"$dir/m4f.map" firmware/mcu/m4f_startup.c firmware/mcu/m4f_main.c "${libs[@]}" -lm -o "$dir/m4f.elf"
  echo "   image $dir/m4f.elf (estimator 9D + startup + libm; firmware/mcu/m4f_main.c):"
  arm-none-eabi-size "$dir/m4f.elf" | tail -1 | awk '{printf "     flash (text+data) %d bytes, RAM (data+bss, incl. 4 KiB stack) %d bytes\n", $1+$2, $2+$3}'
  # Same image with -fno-math-errno: sqrtf/sinf then need no errno, so newlib's 1 KiB reentrancy struct drops out.
  $cc "${cflags[@]}" "${inc[@]}" -fno-math-errno -nostartfiles --specs=nosys.specs -Wl,--gc-sections \
      -Wl,-T,firmware/mcu/m4f.ld firmware/mcu/m4f_startup.c firmware/mcu/m4f_main.c firmware/core/src/*.c -lm \
      -o "$dir/m4f_noerrno.elf"
  arm-none-eabi-size "$dir/m4f_noerrno.elf" | tail -1 | awk '{printf "     with -fno-math-errno: flash %d bytes, RAM %d bytes\n", $1+$2, $2+$3}'
  # The FPv4-SP unit has no double precision: every double operation left in the core is a library call.
  local dbl
  dbl=$(arm-none-eabi-objdump -d "$dir/m4f.elf" | awk '/^[0-9a-f]+ <.*>:$/ {fn = $2}
        fn != "<main>:" && fn !~ /^<__aeabi/ && /\tbl\t.*<__aeabi_(d|f2d|i2d|l2d|ui2d)/ {n++; f[fn]++}
        END {printf "%d", n; for (k in f) printf " %s%d", k, f[k]; print ""}')
  echo "   soft-float double call sites in the image's core code (function: count): $dbl"
  # Calls to OS-facing functions would show as undefined stubs from nosys: list any that got linked.
  local os
  os=$(arm-none-eabi-nm "$dir/m4f.elf" | grep -E " (_write|_read|_sbrk|_open|_close|malloc|printf)$" | awk '{print $3}' | tr '\n' ' ')
  echo "   OS/libc I/O symbols linked: ${os:-none}"

  # 3. The C tests of the core, protocol and drivers, run on the emulated MCU (firmware/mcu/README.md): every
  #    tests/c/test_*.c except the hosted ones (HOSTED below: they test the Linux port or use POSIX files/dirs).
  echo "== m4f: C tests on qemu-system-arm -M mps2-an386 (Cortex-M4F), files and output through semihosting"
  local qemu=(qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none)
  local hs=(tests/mcu/semihost_startup.c -Wl,-T,tests/mcu/mps2_an386.ld --specs=rdimon.specs -Wl,--gc-sections)
  local tinc=("${inc[@]}" -Itests/c -Ifirmware/drivers -Isim/devices -Ifirmware/app)
  local hosted=" test_trace test_linux_port test_fuzz_corpus " # trace reader (POSIX), Linux port, dirent
  # The simulated IMUs (sim/devices, portable C) for the driver tests, as one archive.
  mkdir -p "$dir/sim"
  local f objs=()
  for f in sim/devices/*.c; do
    $cc "${cflags[@]}" -Wno-format "${tinc[@]}" -c "$f" -o "$dir/sim/$(basename "$f" .c).o"
    objs+=("$dir/sim/$(basename "$f" .c).o")
  done
  rm -f "$dir/libsim.a"
  arm-none-eabi-ar rcs "$dir/libsim.a" "${objs[@]}"
  local src name def args log semi a n_ok=0 tests=()
  for src in tests/c/test_*.c; do
    name=$(basename "$src" .c)
    [[ "$hosted" == *" $name "* ]] || tests+=("$name")
  done
  for name in "${tests[@]}"; do
    log="$dir/$name.log"
    def="" args=""
    case $name in
      test_rotation) def=-DORIENT_TEST_INTEGRATE_STEPS=300000 ;; # 1e7 strapdown steps in the host build
      test_longrun) args=30000 ;;                                 # 1e6 updates in the host build
    esac
    # -Wno-format: the tests print uint32_t with %u / %x, and newlib's uint32_t is unsigned long (the same 32 bits
    # on this target, so the output is right; the host and qemu-user builds check the formats with -Werror).
    # shellcheck disable=SC2086
    if ! $cc "${cflags[@]}" -Wno-format "${tinc[@]}" $def -DORIENT_SOURCE_DIR='"."' "${hs[@]}" "tests/c/$name.c" \
         "$dir/libsim.a" "${libs[@]}" -lm -o "$dir/$name.elf" >"$log" 2>&1; then
      echo "!! m4f: $name did not build:" >&2; grep -E "error" "$log" | head -10 >&2; rc=1; continue
    fi
    semi="enable=on,target=native,arg=$name"
    for a in $args; do semi+=",arg=$a"; done
    local t0=$SECONDS st=0
    timeout 600 "${qemu[@]}" -semihosting-config "$semi" -kernel "$dir/$name.elf" >>"$log" 2>&1 || st=$?
    local summary
    summary=$(grep -E "^$name: [0-9]+ checks, [0-9]+ failed" "$log" | tail -1)
    if [ $st -eq 0 ] && [[ "$summary" == *" 0 failed" ]]; then
      printf '   %-18s %s  (%ds, image text %s bytes)\n' "$name" "${summary#*: }" $((SECONDS - t0)) \
             "$(arm-none-eabi-size "$dir/$name.elf" | awk 'NR == 2 {print $1}')"
      n_ok=$((n_ok + 1))
    else
      echo "!! m4f: $name failed on the MCU (exit $st${summary:+, $summary}); see $log:" >&2
      grep -vE "^$" "$log" | tail -15 >&2
      rc=1
    fi
  done
  echo "   $n_ok of ${#tests[@]} test programs passed on the Cortex-M4F"

  # 4. The 9D estimator over recorded traces (Inria smartphone trials, in Orient's trace format): the same program
  #    on the MCU and on the host must give the same quaternions within float rounding.
  echo "== m4f: 9D estimator over recorded traces, Cortex-M4F (qemu) vs host"
  local shared=${ORIENT_SHARED_DIR:-$root/../shared}
  local traces=()
  if [ -n "${ORIENT_M4F_TRACES:-}" ]; then
    read -r -a traces <<<"$ORIENT_M4F_TRACES"
  else
    for t in Thibaud_iPhone5_Dist_Phoning Jakob_Nexus5_NoDist_RunningHand; do
      [ -e "$shared/datasets/inria/$t.csv" ] && traces+=("$shared/datasets/inria/$t.csv")
    done
  fi
  if [ ${#traces[@]} -eq 0 ]; then
    echo "   SKIPPED: no recorded trace ($shared/datasets/inria/ not found; the datasets live outside the"
    echo "   repository, see ../shared/datasets/README.md; or set ORIENT_M4F_TRACES=\"trace.csv ...\")"
  else
    local host_cc=${CC:-cc}
    $cc "${cflags[@]}" "${tinc[@]}" "${hs[@]}" tests/mcu/trace_9d.c firmware/app/trace.c firmware/app/csvparse.c "${libs[@]}" -lm \
        -o "$dir/trace_9d.elf"
    $host_cc -O2 -std=c99 "${m4f_warn[@]}" -Ifirmware/core/include -Ifirmware/app tests/mcu/trace_9d.c \
        firmware/app/trace.c firmware/app/csvparse.c firmware/core/src/*.c -lm -o "$dir/trace_9d_host"
    $host_cc -O2 -std=c99 "${m4f_warn[@]}" tests/mcu/compare_runs.c -lm -o "$dir/compare_runs"
    echo "   image $dir/trace_9d.elf: text $(arm-none-eabi-size "$dir/trace_9d.elf" | awk 'NR == 2 {print $1}') bytes (core, trace reader, newlib stdio)"
    local tr base
    for tr in "${traces[@]}"; do
      base=$(basename "$tr" .csv)
      if ! "$dir/trace_9d_host" "$tr" "$dir/$base.host.csv" >"$dir/$base.host.log" 2>&1; then
        echo "!! m4f: host run over $tr failed:" >&2; cat "$dir/$base.host.log" >&2; rc=1; continue
      fi
      local t0=$SECONDS st=0
      timeout 600 "${qemu[@]}" -semihosting-config "enable=on,target=native,arg=trace_9d,arg=$tr,arg=$dir/$base.mcu.csv" \
        -kernel "$dir/trace_9d.elf" >"$dir/$base.mcu.log" 2>&1 || st=$?
      if [ $st -ne 0 ]; then
        echo "!! m4f: MCU run over $tr failed (exit $st):" >&2; tail -5 "$dir/$base.mcu.log" >&2; rc=1; continue
      fi
      echo "   $base: $(sed 's/^trace_9d: //' "$dir/$base.mcu.log") ($((SECONDS - t0))s on qemu)"
      # Limit: 1e-5 rad (84 float eps, 0.0006 deg): room for libm last-bit differences between newlib and glibc,
      # far below any real disagreement.
      if "$dir/compare_runs" "$dir/$base.host.csv" "$dir/$base.mcu.csv" 1e-5 >"$dir/$base.compare.log" 2>&1; then
        echo "   $(sed 's/^compare_runs: //' "$dir/$base.compare.log")"
      else
        echo "!! m4f: MCU and host disagree over $tr:" >&2; cat "$dir/$base.compare.log" >&2; rc=1
      fi
    done
  fi
  return $rc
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
