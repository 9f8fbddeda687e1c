#!/usr/bin/env bash
# Re-resolve the development toolchain: for each Python given, a fresh venv installs snnctl[test,docs] as a user
# would today, and constraints/pyX.Y.txt records every version it got (pip, setuptools and wheel included).
# `make setup` and `.ci/run` install with these files, so a fresh machine tomorrow gets today's versions.
# With --bpy, the same for the separate venv of Blender's Python module (bpy, the 4.5 LTS line) that the slow
# Blender tests use: constraints/bpy-pyX.Y.txt.
#
#   constraints/lock.sh python3.11 python3.12 python3.13
#   constraints/lock.sh --bpy python3.11
#
# A bump is this script's output committed on its own, after `make test` passed with it on each Python.
set -euo pipefail
cd "$(dirname "$0")/.."
bpy=0
if [ "${1:-}" = "--bpy" ]; then bpy=1; shift; fi
[ $# -gt 0 ] || { echo "usage: constraints/lock.sh [--bpy] PYTHON [PYTHON ...]" >&2; exit 2; }
for py in "$@"; do
    ver=$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
    d=$(mktemp -d)
    trap 'rm -rf "$d"' EXIT
    "$py" -m venv "$d/venv"
    "$d/venv/bin/python" -m pip install --quiet --upgrade pip setuptools wheel
    if [ "$bpy" = 1 ]; then
        out="constraints/bpy-py$ver.txt"
        what="Blender's Python module for the slow Blender tests (bpy 4.5 LTS)"
        "$d/venv/bin/python" -m pip install --quiet "bpy==4.5.*"
    else
        out="constraints/py$ver.txt"
        what="everything 'make setup' installs (snnctl[test,docs,nir-consumers])"
        # not editable: the checkout's own package is then left out of the freeze by name
        "$d/venv/bin/python" -m pip install --quiet ".[test,docs,nir-consumers]"
    fi
    {
        echo "# Exact versions for Python $ver of $what, pip, setuptools"
        echo "# and wheel; written by constraints/lock.sh on $(date -u +%Y-%m-%d). Do not edit by hand."
        "$d/venv/bin/python" -m pip freeze --all --exclude snnctl | LC_ALL=C sort -f
    } > "$out.new"
    mv "$out.new" "$out"
    rm -rf "$d"
    trap - EXIT
    echo "wrote $out"
done
