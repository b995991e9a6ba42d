#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# CI step (issue 12 item 10): the board's systemd unit, sysusers.d file and udev rules.
# - systemd-analyze security --offline=true on firmware/linux/orientd.service: exposure <= 2.0 (MAX_EXPOSURE);
# - systemd-analyze verify: no error other than the binary not being installed on this machine;
# - the unit names no SupplementaryGroups and no device unit of one bus (dev-i2c...);
# - systemd-sysusers on a scratch root without i2c/gpio groups (stock Debian 12): creates the user and the groups,
#   and makes orientd a member of i2c, gpio and dialout;
# - 60-orientd.rules: every rule line is udev syntax (KEY[{attr}] OP "value", ...), with the rules issue 12 asks for.
# Installs systemd (for systemd-analyze/systemd-sysusers) with apt where missing. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/../.."
MAX_EXPOSURE=${MAX_EXPOSURE:-2.0}
UNIT=firmware/linux/orientd.service
SYSUSERS=firmware/linux/orientd.sysusers.conf
RULES=firmware/linux/60-orientd.rules
fail() { echo "systemd.sh: FAIL: $*" >&2; exit 1; }

if ! command -v systemd-analyze >/dev/null || ! command -v systemd-sysusers >/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq systemd >/dev/null
    else
        fail "systemd-analyze/systemd-sysusers missing (apt-get install systemd)"
    fi
fi
for f in "$UNIT" "$SYSUSERS" "$RULES"; do [ -f "$f" ] || fail "$f missing"; done

# 1. exposure score
out=$(systemd-analyze security --offline=true "$UNIT" 2>&1) || true
score=$(printf '%s\n' "$out" | sed -n 's/.*Overall exposure level for [^:]*: \([0-9.]*\).*/\1/p' | tail -1)
[ -n "$score" ] || { printf '%s\n' "$out" >&2; fail "no exposure score from systemd-analyze security"; }
awk -v s="$score" -v m="$MAX_EXPOSURE" 'BEGIN { exit !(s <= m) }' ||
    { printf '%s\n' "$out" | grep '✗' >&2; fail "exposure $score > $MAX_EXPOSURE"; }
echo "systemd.sh: $UNIT exposure $score (<= $MAX_EXPOSURE)"

# 2. verify (the binary is not installed here: that one message is expected)
vout=$(systemd-analyze verify "$UNIT" 2>&1 || true)
other=$(printf '%s\n' "$vout" | grep -v 'is not executable: No such file or directory' | grep -v '^$' || true)
[ -z "$other" ] || { printf '%s\n' "$other" >&2; fail "systemd-analyze verify"; }

# 3. no groups the system may lack, no device unit of one bus
grep -Eq '^[[:space:]]*SupplementaryGroups=' "$UNIT" && fail "$UNIT names SupplementaryGroups (216/GROUP where missing)"
grep -Eq '^[[:space:]]*(Wants|After|Requires|BindsTo)=.*dev-i2c' "$UNIT" && fail "$UNIT depends on a dev-i2c device unit"
grep -Eq '^ExecStart=.*--config /etc/orientd.conf' "$UNIT" || fail "$UNIT does not take its settings from /etc/orientd.conf"

# 4. sysusers on a stock-Debian-like root (no i2c, no gpio group)
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/etc"
printf 'root:x:0:0:root:/root:/bin/bash\n' >"$root/etc/passwd"
printf 'root:x:0:\ndialout:x:20:\n' >"$root/etc/group"
systemd-sysusers --root="$root" "$PWD/$SYSUSERS" >/dev/null 2>&1 || fail "systemd-sysusers $SYSUSERS"
grep -q '^orientd:' "$root/etc/passwd" || fail "sysusers created no orientd user"
for g in i2c gpio dialout; do
    grep -Eq "^$g:[^:]*:[0-9]+:(.*,)?orientd(,|$)" "$root/etc/group" || fail "orientd is not in group $g after sysusers"
done
echo "systemd.sh: sysusers: user orientd, member of i2c gpio dialout"

# 5. udev rules syntax and content
python3 - "$RULES" <<'PY'
import re, sys
path = sys.argv[1]
pair = re.compile(r'\s*([A-Z_]+)(\{[^}]+\})?\s*(==|!=|\+=|-=|:=|=)\s*"([^"]*)"\s*(,|$)')
keys = {"ACTION", "SUBSYSTEM", "KERNEL", "ATTRS", "ATTR", "ENV", "GROUP", "MODE", "OWNER", "TAG", "SYMLINK",
        "GOTO", "LABEL", "IMPORT", "RUN", "DRIVERS", "SUBSYSTEMS", "KERNELS", "NAME"}
text = open(path, encoding="utf-8").read()
rules = []
for no, line in enumerate(text.splitlines(), 1):
    s = line.strip()
    if not s or s.startswith("#"):
        continue
    pos, items = 0, []
    while pos < len(s):
        m = pair.match(s, pos)
        if not m:
            sys.exit(f"{path}:{no}: not udev syntax at column {pos + 1}: {s[pos:]!r}")
        if m.group(1) not in keys:
            sys.exit(f"{path}:{no}: unknown key {m.group(1)}")
        items.append((m.group(1), m.group(2) or "", m.group(3), m.group(4)))
        pos = m.end()
    rules.append(items)
labels = {v for r in rules for k, _, _, v in r if k == "LABEL"}
gotos = {v for r in rules for k, _, _, v in r if k == "GOTO"}
if gotos - labels:
    sys.exit(f"{path}: GOTO without LABEL: {sorted(gotos - labels)}")
flat = [(k, a, o, v) for r in rules for k, a, o, v in r]
need = [("i2c-dev group/mode", lambda r: ("SUBSYSTEM", "", "==", "i2c-dev") in r and any(k == "GROUP" for k, *_ in r)
         and any(k == "MODE" for k, *_ in r) and ("TAG", "", "+=", "systemd") in r),
        ("gpiochip group/mode", lambda r: ("SUBSYSTEM", "", "==", "gpio") in r and any(k == "GROUP" for k, *_ in r)
         and ("TAG", "", "+=", "systemd") in r)]
for what, ok in need:
    if not any(ok(r) for r in rules):
        sys.exit(f"{path}: no rule for {what}")
if ("ENV", "{ID_MM_DEVICE_IGNORE}", "=", "1") not in flat:
    sys.exit(f"{path}: ModemManager is not told to ignore the board")
if ("SYMLINK", "", "+=", "orient-board") not in flat:
    sys.exit(f"{path}: no /dev/orient-board symlink")
print(f"systemd.sh: {path}: {len(rules)} rules, udev syntax ok")
PY
echo "systemd.sh: ok"
