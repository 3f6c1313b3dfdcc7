# SPDX-License-Identifier: GPL-3.0-or-later
"""Command line: ``python -m npr_anatomy_addon COMMAND ...`` (with the ``bpy`` module).

Inside Blender: blender -b -P npr_anatomy_addon/blender_cli.py -- COMMAND ...

The arguments are in ``cli.parser`` (``--help`` lists the commands), the commands in ``cli.commands``.
Bad input prints one clear line on stderr and exits with status 1; the user's files are not touched.
"""

from __future__ import annotations

import sys
import traceback

from .cli.parser import parser
from .core.errors import describe


def _fail(msg: str) -> int:
    print(f"npr_anatomy: error: {msg}", file=sys.stderr)
    return 1


def main(argv: list[str] | None = None) -> int:
    """Run one command; every failure becomes one line on stderr and exit status 1 (the traceback
    too with ``--debug``)."""
    args = parser().parse_args(argv)
    try:
        # the commands import Blender: parsing (--help, a mistyped option) answers without it
        from .cli import commands, mesh_command

        return {**commands.COMMANDS, **mesh_command.COMMANDS}[args.command](args)
    except KeyboardInterrupt:
        return _fail("interrupted")
    except Exception as exc:  # noqa: BLE001 - the one place every failure is turned into a message
        if args.debug:
            traceback.print_exc()
        return _fail(describe(exc, hint="" if args.debug else "run again with --debug for the details"))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
