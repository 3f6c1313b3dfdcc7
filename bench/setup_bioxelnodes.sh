#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Makes the folder `bench/bench_import.py --bioxelnodes DIR` runs BioxelNodes 2.0.3 from (a benchmark
# baseline only: nothing of it goes into the extension):
#   DIR/bioxelnodes/  the add-on's package, from its git tag v2.0.3 (MIT)
#   DIR/deps/         the PyPI packages it imports that the project's .venv lacks, at the versions its
#                     Blender 5.0 extension ships as wheels (blender_manifest.toml); numpy, SimpleITK,
#                     Pillow, contourpy, packaging and python-dateutil come from the .venv (Blender's own)
# Needs the network (GitHub and PyPI) unless SOURCE is a local clone or bare mirror of the repository.
#   bench/setup_bioxelnodes.sh [DIR [SOURCE]]     (make bench-bioxelnodes-setup)
# DIR defaults to .bench-bioxelnodes in the repository; SOURCE to https://github.com/OmooLab/BioxelNodes.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DIR="$(realpath -m "${1:-$ROOT/.bench-bioxelnodes}")"
SOURCE="${2:-https://github.com/OmooLab/BioxelNodes}"
TAG=v2.0.3
PY="${PYTHON:-$ROOT/.venv/bin/python}"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
if git --git-dir="$SOURCE" rev-parse --verify --quiet "$TAG^{commit}" >/dev/null 2>&1; then
  git --git-dir="$SOURCE" archive "$TAG" src/bioxelnodes | tar -x -C "$work"  # a bare mirror
elif git -C "$SOURCE" rev-parse --verify --quiet "$TAG^{commit}" >/dev/null 2>&1; then
  git -C "$SOURCE" archive "$TAG" src/bioxelnodes | tar -x -C "$work"  # a clone with a work tree
else
  git clone --quiet --depth 1 --branch "$TAG" "$SOURCE" "$work/clone"
  mv "$work/clone/src" "$work/src"
fi
grep -q '^version = "2.0.3"' "$work/src/bioxelnodes/blender_manifest.toml" \
  || { echo "$SOURCE: tag $TAG is not BioxelNodes 2.0.3" >&2; exit 1; }

mkdir -p "$DIR"
rm -rf "$DIR/bioxelnodes" "$DIR/deps"
mv "$work/src/bioxelnodes" "$DIR/bioxelnodes"
# every module of the add-on is imported when its package loads (its auto_load), so all of these are on
# its import path: scipy (resizing), matplotlib (the histogram), h5py, mrcfile, pyometiff (+ tifffile,
# lxml), transforms3d; --no-deps: numpy and the rest stay the .venv's, never a second copy
"$PY" -m pip install --quiet --no-deps --target "$DIR/deps" \
  scipy==1.17.1 matplotlib==3.10.7 h5py==3.14.0 mrcfile==1.5.1 pyometiff==1.0.0 tifffile==2024.7.24 \
  lxml==6.1.1 transforms3d==0.4.2 cycler==0.12.1 fonttools==4.63.0 kiwisolver==1.5.0 pyparsing==3.3.2 \
  six==1.17.0
echo "BioxelNodes 2.0.3 in $DIR: bench/bench_import.py --bioxelnodes $DIR"
