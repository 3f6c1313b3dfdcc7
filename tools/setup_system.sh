#!/usr/bin/env bash
# Installs the Debian/Ubuntu packages the bpy module needs (X11 client libraries it links against,
# Mesa EGL for headless EEVEE), those the tests need (Cairo, headless Chromium) and Python 3.11 with
# venv, when they are missing.
# Runs apt-get as root, or through sudo; prints what is missing otherwise. Safe to run again.
set -euo pipefail

pkgs=(libx11-6 libxrender1 libxfixes3 libxi6 libxkbcommon0 libsm6 libxext6 libgl1 libegl1 libgl1-mesa-dri)
# --test: also what the tests need: Cairo (cairosvg rasterises the line art's SVGs), a real browser
# (headless Chromium, Debian's package) and Inkscape (lists the layers, exports PNGs) that open them
# (Inkscape 1.2 on Debian 12: a 21 MB package, about 100 MB installed)
if [ "${1:-}" = "--test" ]; then
  pkgs+=(libcairo2 chromium-headless-shell inkscape)
fi

if ! command -v dpkg-query >/dev/null 2>&1; then
  echo "setup_system: not a Debian/Ubuntu system; install the equivalents of: ${pkgs[*]} and Python 3.11" >&2
  exit 0
fi

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

py=""
for cand in python3.11 python3; do
  if command -v "$cand" >/dev/null 2>&1 && "$cand" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
    py=$cand; break
  fi
done
if [ -z "$py" ]; then
  missing+=(python3.11 python3.11-venv)
elif ! "$py" -c 'import ensurepip, venv' >/dev/null 2>&1; then
  missing+=(python3.11-venv)
fi
command -v make >/dev/null 2>&1 || missing+=(make)

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "setup_system: installing ${missing[*]}"
if [ "$(id -u)" -eq 0 ]; then
  SUDO=""
elif command -v sudo >/dev/null 2>&1; then
  SUDO="sudo"
else
  echo "setup_system: please install as root: apt-get install ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
