#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Well-formedness of Orient's library manifests (run by scripts/ci/library.sh; exit 1 naming every problem).

library.json (PlatformIO)           JSON; required keys; version = the VERSION file; license MIT; srcDir, includeDir,
                                    the -I flags and every "+<...>" source filter name existing paths / files.
examples/arduino/library.properties key=value lines; the keys of the Arduino library specification (1.5 format);
                                    version; category from the specification's list; includes found in the package
                                    sources (examples/arduino/src or the public headers).
zephyr/module.yml                   YAML; name; build.cmake a folder with CMakeLists.txt; build.kconfig a file;
                                    every CONFIG_ORIENT* used in zephyr/CMakeLists.txt defined in that Kconfig.
"""
import glob
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
problems = []


def problem(where, what):
    problems.append(f"{where}: {what}")


def project_version():
    with open(os.path.join(ROOT, "VERSION"), encoding="utf-8") as f:
        m = re.fullmatch(r"(\d+\.\d+\.\d+)\s*", f.read())
    if not m:
        sys.exit("check_manifests: VERSION does not hold one x.y.z version")
    return m.group(1)


def check_library_json(version):
    where = "library.json"
    try:
        with open(os.path.join(ROOT, where), encoding="utf-8") as f:
            d = json.load(f)
    except (OSError, ValueError) as e:
        problem(where, f"not readable JSON: {e}")
        return
    for key in ("name", "version", "description", "keywords", "license", "authors", "frameworks", "platforms",
                "build"):
        if key not in d:
            problem(where, f"missing key '{key}'")
    if d.get("version") != version:
        problem(where, f"version {d.get('version')!r} differs from CMakeLists.txt's {version}")
    if d.get("license") != "MIT":
        problem(where, f"license {d.get('license')!r}, expected MIT")
    build = d.get("build", {})
    src = build.get("srcDir", "src")
    if not os.path.isdir(os.path.join(ROOT, src)):
        problem(where, f"build.srcDir '{src}' is not a folder")
    inc = build.get("includeDir", "include")
    if not os.path.isfile(os.path.join(ROOT, inc, "orient.h")):
        problem(where, f"build.includeDir '{inc}' has no orient.h")
    for flag in build.get("flags", []):
        m = re.match(r"-I\s*(\S+)$", flag)
        if m and not os.path.isdir(os.path.join(ROOT, m.group(1))):
            problem(where, f"build.flags '{flag}': no such folder")
    filters = build.get("srcFilter", [])
    if isinstance(filters, str):
        filters = re.findall(r"[+-]<[^>]*>", filters)
    n_plus = 0
    for flt in filters:
        m = re.match(r"([+-])<([^>]*)>$", flt)
        if not m:
            problem(where, f"build.srcFilter entry '{flt}' is not +<glob> or -<glob>")
            continue
        if m.group(1) == "+":
            n_plus += 1
            if not glob.glob(os.path.join(ROOT, src, m.group(2))):
                problem(where, f"build.srcFilter '{flt}' matches no file under {src}/")
    if n_plus == 0:
        problem(where, "build.srcFilter selects no sources")
    for h in d.get("headers", []):
        if not any(os.path.isfile(os.path.join(ROOT, p, h)) for p in
                   ("firmware/core/include", "firmware/protocol/include", "firmware/drivers/include")):
            problem(where, f"headers: '{h}' is not a public header")
    for ex in d.get("examples", []):
        for fname in ex.get("files", []):
            if not os.path.isfile(os.path.join(ROOT, ex.get("base", ""), fname)):
                problem(where, f"examples: {ex.get('base')}/{fname} does not exist")
    for p in d.get("export", {}).get("include", []):
        if not os.path.exists(os.path.join(ROOT, p)):
            problem(where, f"export.include: '{p}' does not exist")


ARDUINO_KEYS = ("name", "version", "author", "maintainer", "sentence", "paragraph", "category", "url",
                "architectures")
ARDUINO_CATEGORIES = ("Display", "Communication", "Signal Input/Output", "Sensors", "Device Control", "Timing",
                      "Data Storage", "Data Processing", "Other")


def check_library_properties(version):
    where = "examples/arduino/library.properties"
    props = {}
    try:
        with open(os.path.join(ROOT, where), encoding="utf-8") as f:
            for n, line in enumerate(f, 1):
                line = line.rstrip("\n")
                if not line.strip() or line.lstrip().startswith("#"):
                    continue
                if "=" not in line:
                    problem(f"{where}:{n}", f"not a key=value line: {line!r}")
                    continue
                k, v = line.split("=", 1)
                if k in props:
                    problem(f"{where}:{n}", f"key '{k}' repeated")
                props[k] = v
    except OSError as e:
        problem(where, str(e))
        return
    for k in ARDUINO_KEYS:
        if k not in props:
            problem(where, f"missing key '{k}'")
    if not re.match(r"^[A-Za-z0-9][A-Za-z0-9 _.-]*$", props.get("name", "")):
        problem(where, f"name {props.get('name')!r} has characters the specification does not allow")
    if props.get("version") != version:
        problem(where, f"version {props.get('version')!r} differs from CMakeLists.txt's {version}")
    if props.get("category") not in ARDUINO_CATEGORIES:
        problem(where, f"category {props.get('category')!r} is not one of {', '.join(ARDUINO_CATEGORIES)}")
    for h in filter(None, props.get("includes", "").split(",")):
        h = h.strip()
        if not (os.path.isfile(os.path.join(ROOT, "examples/arduino/src", h))
                or os.path.isfile(os.path.join(ROOT, "firmware/core/include", h))):
            problem(where, f"includes: '{h}' is not in the package's src/")
    if not glob.glob(os.path.join(ROOT, "examples/arduino/examples/*/*.ino")):
        problem(where, "no example sketch under examples/arduino/examples/NAME/NAME.ino")
    for ino in glob.glob(os.path.join(ROOT, "examples/arduino/examples/*/*.ino")):
        if os.path.basename(os.path.dirname(ino)) + ".ino" != os.path.basename(ino):
            problem(where, f"sketch {ino} is not in a folder of its own name")


def check_zephyr(version):
    where = "zephyr/module.yml"
    try:
        import yaml
    except ImportError:
        problem(where, "python3-yaml is needed to check it (apt-get install python3-yaml)")
        return
    try:
        with open(os.path.join(ROOT, where), encoding="utf-8") as f:
            d = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        problem(where, f"not readable YAML: {e}")
        return
    if not isinstance(d, dict) or not isinstance(d.get("name"), str) or not d["name"]:
        problem(where, "missing 'name'")
        return
    build = d.get("build")
    if not isinstance(build, dict):
        problem(where, "missing 'build' mapping")
        return
    cm = build.get("cmake")
    if not cm or not os.path.isfile(os.path.join(ROOT, cm, "CMakeLists.txt")):
        problem(where, f"build.cmake '{cm}' has no CMakeLists.txt")
        return
    kc = build.get("kconfig")
    if not kc or not os.path.isfile(os.path.join(ROOT, kc)):
        problem(where, f"build.kconfig '{kc}' does not exist")
        return
    with open(os.path.join(ROOT, kc), encoding="utf-8") as f:
        defined = set(re.findall(r"^\s*(?:menu)?config\s+(\w+)", f.read(), re.M))
    with open(os.path.join(ROOT, cm, "CMakeLists.txt"), encoding="utf-8") as f:
        used = set(re.findall(r"CONFIG_(ORIENT\w*)", f.read()))
    if "ORIENT" not in defined:
        problem(kc, "does not define 'config ORIENT'")
    for sym in sorted(used - defined):
        problem(f"{cm}/CMakeLists.txt", f"uses CONFIG_{sym}, which {kc} does not define")


def main():
    version = project_version()
    check_library_json(version)
    check_library_properties(version)
    check_zephyr(version)
    if problems:
        for p in problems:
            print(f"check_manifests: {p}", file=sys.stderr)
        return 1
    print(f"   manifests ok: library.json, examples/arduino/library.properties, zephyr/module.yml (version {version})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
