# SPDX-License-Identifier: GPL-3.0-or-later
"""Build the installable extension zip: ``python tools/build_extension.py [--output-dir dist]``.

1. Downloads the wheels of everything the add-on imports that Blender does not ship (``PACKAGES``:
   SimpleITK, Pillow, tomli-w, tqdm, contourpy, shapely) for Blender's Python (3.11) and every platform
   in the manifest from PyPI into ``wheels/`` (kept there as a download cache, never committed).
2. Checks that ``blender_manifest.toml``'s ``platforms`` and ``wheels`` are in step with
   ``PLATFORM_TAGS`` / ``PACKAGES`` here and with the downloaded file names.
3. Runs Blender's own extension builder (``blender_ext.py build``, shipped with the ``bpy`` module),
   which validates the manifest and writes ``dist/npr_anatomy-<version>.zip``.
"""

from __future__ import annotations

import argparse
import glob
import importlib.util
import os
import re
import subprocess
import sys
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PYTHON_VERSION = "3.11"  # Blender 5.0's Python
# What the add-on imports beyond Blender's own Python (numpy, OpenImageIO and openvdb ship with
# Blender): name on PyPI -> version. Kept in step with requirements-dev.txt by tests/fast.
PACKAGES = {
    "SimpleITK": "2.5.8",
    "pillow": "13.0.0",
    "tomli-w": "1.2.0",
    "tqdm": "4.70.1",
    "contourpy": "1.3.3",
    "shapely": "2.2.0",
}
# Blender platform -> (pip --platform tags to accept, what the chosen wheel's file name contains).
# Blender 5.0 needs glibc 2.28 on Linux and macOS 11 on both Mac architectures. pip accepts older
# macOS wheels for a newer macOS tag by itself, but not older manylinux ones: those are listed.
PLATFORM_TAGS = {
    "linux-x64": (("manylinux_2_28_x86_64", "manylinux_2_17_x86_64", "manylinux2014_x86_64"), r"manylinux\S*_x86_64"),
    "windows-x64": (("win_amd64",), r"win_amd64"),
    "macos-arm64": (("macosx_11_0_arm64",), r"macosx_\d+_\d+_arm64"),
    "macos-x64": (("macosx_11_0_x86_64",), r"macosx_\d+_\d+_x86_64"),
}


def fail(msg: str):
    print(f"build_extension: error: {msg}", file=sys.stderr)
    sys.exit(1)


def blender_ext_script() -> str:
    """Blender's extension command-line tool, from the ``bpy`` module or the running Blender."""
    try:
        import bpy  # noqa: F401  (inside Blender, or the bpy module already imported)

        scripts = bpy.utils.system_resource("SCRIPTS")
    except ImportError:
        spec = importlib.util.find_spec("bpy")
        if spec is None or not spec.submodule_search_locations:
            fail("the 'bpy' module is needed to build (pip install bpy==5.0.1), or run this inside Blender")
        base = list(spec.submodule_search_locations)[0]
        candidates = glob.glob(os.path.join(base, "*", "scripts"))
        if not candidates:
            fail(f"no Blender scripts folder inside {base}")
        scripts = sorted(candidates)[-1]
    path = os.path.join(scripts, "addons_core", "bl_pkg", "cli", "blender_ext.py")
    if not os.path.isfile(path):
        fail(f"Blender's extension tool is missing: {path}")
    return path


def read_manifest() -> dict:
    with open(os.path.join(ROOT, "blender_manifest.toml"), "rb") as fh:
        return tomllib.load(fh)


def _wheel_name(package: str) -> str:
    return package.lower().replace("-", "_")


def _matching(wheel_dir, package, version, pattern) -> list[str]:
    prefix = f"{_wheel_name(package)}-{version}-"
    return sorted(
        n
        for n in os.listdir(wheel_dir)
        if n.lower().startswith(prefix)
        and n.endswith(".whl")
        and (n.endswith("-none-any.whl") or re.search(pattern, n))
    )


def _download(wheel_dir: str, package: str, version: str, plat: str, tags: tuple) -> None:
    print(f"downloading {package} {version} for {plat}", flush=True)
    platforms = [arg for tag in tags for arg in ("--platform", tag)]
    cmd = [
        sys.executable,
        "-m",
        "pip",
        "download",
        "--quiet",
        "--no-deps",
        "--only-binary=:all:",
        "--python-version",
        PYTHON_VERSION,
        *platforms,
        "--dest",
        wheel_dir,
        f"{package}=={version}",
    ]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        fail(f"pip could not download the {package} wheel for {plat}:\n{r.stdout[-2000:]}")


def download_wheels(platforms, wheel_dir) -> list[str]:
    """The wheel file names for every package and platform (downloaded once into ``wheel_dir``)."""
    os.makedirs(wheel_dir, exist_ok=True)
    found = set()
    for package, version in PACKAGES.items():
        for plat in platforms:
            tags, pattern = PLATFORM_TAGS[plat]
            have = _matching(wheel_dir, package, version, pattern)
            if not have:
                _download(wheel_dir, package, version, plat, tags)
                have = _matching(wheel_dir, package, version, pattern)
            if len(have) != 1:
                fail(f"expected one {package} wheel for {plat} in {wheel_dir}, found {have}")
            found.add(have[0])
    return sorted(found)


def check_manifest(manifest: dict, wheels: list[str]):
    platforms = manifest.get("platforms", [])
    if sorted(platforms) != sorted(PLATFORM_TAGS):
        fail(f"manifest platforms {platforms} != build platforms {sorted(PLATFORM_TAGS)}")
    listed = sorted(os.path.basename(w) for w in manifest.get("wheels", []))
    if listed != sorted(wheels):
        fail(
            "manifest 'wheels' is out of step with the downloaded wheels:\n  manifest: "
            + "\n            ".join(listed)
            + "\n  wheels/:  "
            + "\n            ".join(sorted(wheels))
        )
    perms = manifest.get("permissions", {})
    if set(perms) != {"files"}:
        fail(f"the manifest must ask for the 'files' permission only, not {sorted(perms)}")
    if manifest.get("license") != ["SPDX:GPL-3.0-or-later"]:
        fail("licence must be SPDX:GPL-3.0-or-later")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--output-dir", default=os.path.join(ROOT, "dist"))
    ap.add_argument("--wheel-dir", default=os.path.join(ROOT, "wheels"))
    ap.add_argument(
        "--split-platforms", action="store_true", help="one smaller zip per platform instead of one zip for all"
    )
    args = ap.parse_args(argv)

    manifest = read_manifest()
    wheels = download_wheels(manifest.get("platforms", []), args.wheel_dir)
    check_manifest(manifest, wheels)
    if os.path.abspath(args.wheel_dir) != os.path.join(ROOT, "wheels"):
        fail("the manifest references ./wheels/: keep --wheel-dir at its default")
    os.makedirs(args.output_dir, exist_ok=True)
    cmd = [sys.executable, blender_ext_script(), "build", "--source-dir", ROOT, "--output-dir", args.output_dir]
    if args.split_platforms:
        cmd.append("--split-platforms")
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(r.stdout.strip())
    if r.returncode != 0 or "FATAL_ERROR" in r.stdout or "ERROR" in r.stdout.split("\n")[-1]:
        fail("Blender's extension builder failed (see above)")
    zips = sorted(glob.glob(os.path.join(args.output_dir, f"{manifest['id']}-{manifest['version']}*.zip")))
    for z in zips:
        print(f"built {z} ({os.path.getsize(z) / 1e6:.1f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
