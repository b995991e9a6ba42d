#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# tests/arduino_standin/compile_check.sh PKG BUILD - compile the Arduino package PKG (scripts/package_arduino.sh's
# OUT/Orient) as the Arduino builder does, for a Cortex-M4F with arm-none-eabi-gcc/g++ against the declaration-only
# Arduino API stand-in in this folder (README.md): every src/**/*.c (gnu11) and src/*.cpp (gnu++11), each example
# sketch as C++ with #include <Arduino.h> first; then one relocatable link (-r) and a check that every symbol left
# undefined is provided by newlib/libgcc or is an Arduino API function declared here. Exit 0 only if all of it holds.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
pkg=${1:?usage: compile_check.sh PKG_DIR BUILD_DIR}
out=${2:?usage: compile_check.sh PKG_DIR BUILD_DIR}
cc=arm-none-eabi-gcc cxx=arm-none-eabi-g++
for t in $cc $cxx; do command -v $t >/dev/null || { echo "compile_check: $t not found (apt-get install gcc-arm-none-eabi)" >&2; exit 2; }; done
arch=(-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard)
common=("${arch[@]}" -Os -ffunction-sections -fdata-sections -Wall -Wextra -Werror -I"$here" -I"$pkg/src")
rm -rf "$out"; mkdir -p "$out"
objs=()
n_c=0 n_cpp=0 n_ino=0
while IFS= read -r -d '' f; do
  o="$out/$(echo "${f#"$pkg"/}" | tr / _).o"
  $cc "${common[@]}" -std=gnu11 -c "$f" -o "$o"
  objs+=("$o"); n_c=$((n_c + 1))
done < <(find "$pkg/src" -name '*.c' -print0 | sort -z)
while IFS= read -r -d '' f; do
  o="$out/$(echo "${f#"$pkg"/}" | tr / _).o"
  $cxx "${common[@]}" -std=gnu++11 -fno-exceptions -fno-rtti -c "$f" -o "$o"
  objs+=("$o"); n_cpp=$((n_cpp + 1))
done < <(find "$pkg/src" -name '*.cpp' -print0 | sort -z)
for ino in "$pkg"/examples/*/*.ino; do
  s="$out/$(basename "$ino" .ino).ino.cpp"
  { echo '#include <Arduino.h>'; echo "#line 1 \"$ino\""; cat "$ino"; } >"$s"
  $cxx "${common[@]}" -std=gnu++11 -fno-exceptions -fno-rtti -c "$s" -o "$s.o"
  objs+=("$s.o"); n_ino=$((n_ino + 1))
done
[ $n_c -gt 0 ] && [ $n_cpp -gt 0 ] && [ $n_ino -gt 0 ] || { echo "compile_check: nothing to compile in $pkg" >&2; exit 1; }
$cxx "${arch[@]}" -r -nostdlib "${objs[@]}" -o "$out/all.o"
# Symbols the toolchain's libraries define (newlib libc/libm, libgcc, libstdc++ support).
libdir=$($cc "${arch[@]}" -print-file-name=libc.a); libdir=${libdir%/*}
libgcc=$($cc "${arch[@]}" -print-libgcc-file-name)
arm-none-eabi-nm -g --defined-only "$libdir/libc.a" "$libdir/libm.a" "$libgcc" 2>/dev/null \
  | awk 'NF == 3 {print $3}' | sort -u >"$out/libsyms.txt"
arm-none-eabi-nm -u "$out/all.o" | awk '{print $2}' | sort -u >"$out/undefined.txt"
comm -23 "$out/undefined.txt" "$out/libsyms.txt" >"$out/left.txt"
# What the stand-in declares: the Arduino API (C functions and the TwoWire / HardwareSerial / Print members).
bad=$(arm-none-eabi-c++filt <"$out/left.txt" | grep -vE '^(delay|delayMicroseconds|millis|micros|Wire|Serial)$|^(TwoWire|Print|HardwareSerial|Stream)::|^(vtable|typeinfo) for (TwoWire|Print|HardwareSerial|Stream)$' || true)
if [ -n "$bad" ]; then
  echo "compile_check: undefined symbols that neither the toolchain nor the Arduino API provides:" >&2
  echo "$bad" | sed 's/^/  /' >&2
  exit 1
fi
text=$(arm-none-eabi-size -t "${objs[@]}" | tail -1 | awk '{print $1}')
echo "   Arduino package: $n_c C files, $n_cpp C++ files, $n_ino sketch(es) compiled (-Os, Cortex-M4F, -Werror), text $text bytes before --gc-sections;"
echo "   undefined after linking them together: only newlib/libgcc and the Arduino API ($(wc -l <"$out/left.txt") symbols: $(arm-none-eabi-c++filt <"$out/left.txt" | sed 's/(.*//' | sort -u | tr '\n' ' '))"
