# SPDX-License-Identifier: GPL-3.0-or-later
"""The command line's arguments, without Blender: every command parses, ``--help`` lists them, and a
mistyped option is refused by name before anything is imported or rendered."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from support.paths import ROOT

from npr_anatomy_addon.cli.parser import parser


def test_every_command_parses_its_options():
    ap = parser()
    args = ap.parse_args(["render", "a.toml", "b.toml", "--scan", "x.nrrd", "--view", "LEFT", "--exr", "--svg"])
    assert args.command == "render" and args.configs == ["a.toml", "b.toml"] and args.scan == ["x.nrrd"]
    assert args.view == "LEFT" and args.exr and args.svg
    assert ap.parse_args(["demo", "--sample", "CT_HEAD_SMALL"]).sample == "CT_HEAD_SMALL"
    assert ap.parse_args(["gallery", "--labels"]).labels
    assert ap.parse_args(["batch", "plan.toml", "--workers", "2"]).workers == 2
    assert ap.parse_args(["import", "a.mha", "--orientation", "LPI"]).orientation == "LPI"
    assert ap.parse_args(["slicer-presets", "presets.xml"]).output == "slicer_looks"


def test_a_mistyped_choice_is_refused_by_name(capsys):
    with pytest.raises(SystemExit) as info:
        parser().parse_args(["render", "a.toml", "--view", "UP"])
    assert info.value.code == 2
    assert "--view: invalid choice: 'UP'" in capsys.readouterr().err


def test_help_answers_without_blender(tmp_path):
    code = "import sys; sys.modules['bpy'] = None; from npr_anatomy_addon.__main__ import main; main(['--help'])"
    r = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env=dict(os.environ, PYTHONPATH=ROOT),
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    for command in ("render", "demo", "gallery", "batch", "import", "slicer-presets", "plate"):
        assert command in r.stdout
