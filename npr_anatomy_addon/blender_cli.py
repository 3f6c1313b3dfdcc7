# SPDX-License-Identifier: GPL-3.0-or-later
"""The command line inside Blender itself:

    blender -b -P npr_anatomy_addon/blender_cli.py -- render CONFIG.toml... [--scan PATH] [--output PATH] ...

Same commands and options as ``python -m npr_anatomy_addon`` (``-- --help`` lists them), for a
Blender installation instead of the ``bpy`` module. The package is imported from this file's folder
(a clone of the repository, or the installed extension's folder); SimpleITK comes from Blender's
Python or, when the NPR Anatomy extension is installed, from the wheels Blender installed for it.
Exits with the command's status (1 and a message on stderr for bad input).
"""

import importlib.util
import os
import sys

import bpy


def _args():
    return sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []


def _find_simpleitk():
    if importlib.util.find_spec("SimpleITK") is not None:
        return True
    ver = f"python{sys.version_info.major}.{sys.version_info.minor}"
    site = bpy.utils.user_resource("EXTENSIONS", path=os.path.join(".local", "lib", ver, "site-packages"))
    if os.path.isdir(site) and site not in sys.path:
        sys.path.append(site)
    return importlib.util.find_spec("SimpleITK") is not None


def main() -> None:
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != here]  # not the package's own folder
    if root not in sys.path:
        sys.path.insert(0, root)
    if not _find_simpleitk():
        print(
            "npr_anatomy: error: SimpleITK is not available to this Blender: install the NPR Anatomy "
            "extension (it brings SimpleITK), or run with the bpy module: python -m npr_anatomy_addon",
            file=sys.stderr,
        )
        sys.exit(1)
    # the package is found only now, from this file's folder put on sys.path above
    from npr_anatomy_addon.__main__ import main as run

    sys.exit(run(_args()))


if __name__ == "__main__":
    main()
