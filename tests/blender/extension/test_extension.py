# SPDX-License-Identifier: GPL-3.0-or-later
"""Build the extension zip and install it into a fresh Blender through Blender's own extension API,
in a Python that has ``bpy`` (and what ``bpy`` itself depends on, as a real Blender ships it) and
nothing else of the development venv: no Pillow, SimpleITK, tomli-w, tqdm or pytest. Whatever the add-on
imports must come from the wheels the zip carries."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import tomllib
import zipfile

import pytest
from support.paths import ROOT

INSTALL_SCRIPT = textwrap.dedent("""
    import json, os, sys
    import bpy, addon_utils
    zip_path, cache = sys.argv[1], sys.argv[2]
    out = {}
    r = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    out["install"] = sorted(r)
    mod = "bl_ext.user_default.npr_anatomy"
    out["enabled"] = mod in bpy.context.preferences.addons
    out["module_file"] = sys.modules[mod].__file__
    out["user_extensions"] = bpy.utils.user_resource("EXTENSIONS")
    site = os.path.join(out["user_extensions"], ".local", "lib", "python3.11", "site-packages")
    out["wheel_installed"] = os.path.isdir(os.path.join(site, "SimpleITK"))
    prefs = bpy.context.preferences.addons[mod].preferences
    prefs.cache_dir = cache
    bpy.ops.wm.read_factory_settings(use_empty=True, use_factory_startup_app_template_only=True)
    r = bpy.ops.npr_anatomy.add_sample(sample="CT_HEAD_SMALL")
    out["import"] = sorted(r)
    ob = bpy.context.active_object
    out["object"] = ob.name if ob else None
    out["grids"] = sorted(g.name for g in ob.data.grids)
    out["vdb"] = bpy.path.abspath(ob.data.filepath)
    out["operator_from"] = bpy.types.NPR_ANATOMY_OT_import_scan.__module__
    out["panel"] = hasattr(bpy.types, "NPR_ANATOMY_PT_main") and ob.npr_anatomy.initialized
    import PIL, SimpleITK, tomli_w, tqdm
    out["from_wheels"] = {m.__name__: m.__file__.startswith(site) for m in (PIL, SimpleITK, tomli_w, tqdm)}
    try:
        import pytest  # noqa: F401
        out["pytest_visible"] = True
    except ImportError:
        out["pytest_visible"] = False
    # a render with PNG metadata, then a two-frame turntable with its GIF preview, through the
    # installed copy's operator (background mode: synchronous)
    p = ob.npr_anatomy
    p.look.render.quality = "DRAFT"
    p.output.size = (48, 48)
    p.output_path = os.path.join(cache, "out", "still.png")
    out["render"] = sorted(bpy.ops.npr_anatomy.render_illustration())
    from PIL import Image
    with Image.open(p.output_path) as im:
        out["still"] = [im.size, "npr_anatomy_config" in im.text, im.getextrema()[3][1]]
    p.output.turntable = 2
    p.output_path = os.path.join(cache, "out", "turn.png")
    out["turntable"] = sorted(bpy.ops.npr_anatomy.render_illustration())
    out["files"] = sorted(os.listdir(os.path.join(cache, "out")))
    with Image.open(os.path.join(cache, "out", "turn_turntable.gif")) as im:
        out["gif_frames"] = im.n_frames
    ob.npr_anatomy.look.levels[0].shading = "TOON"            # the panel's properties drive the material
    handle = sys.modules[mod + ".shader_nodes.handle"]
    out["toon"] = "TOON" in handle.NprMaterial(ob.data.materials[0]).level(0).node_tree.name
    # the scripting API of the installed copy, reached as docs/reference/api.md says (whatever the repository)
    import importlib
    name = next(k for k in bpy.context.preferences.addons.keys() if k.endswith(".npr_anatomy"))
    api = importlib.import_module(name + ".npr_anatomy_addon.api")
    out["api"] = api.__name__
    saved = api.save_look(os.path.join(cache, "mine.toml"), ob)
    out["api_look"] = [api.look_of(ob).levels[0].shading, api.load_look(saved).look.levels[0].shading]
    ob.npr_anatomy.look.post.edges.method = "SOBEL"            # the image-space stack on the scene
    ob.npr_anatomy.look.post.edges.source = "FOCUS_MASK"
    out["layers"] = [vl.name for vl in bpy.context.scene.view_layers]
    out["shipped_looks"] = len(sys.modules[mod + ".npr_anatomy_addon.ui.panels"].shipped_looks())
    menus = [bpy.types.TOPBAR_MT_file_import, bpy.types.VIEW3D_MT_add]
    out["menu_entries_enabled"] = [getattr(f, "__module__", "") for m in menus
                                   for f in getattr(m.draw, "_draw_funcs", [])
                                   if str(getattr(f, "__module__", "")).startswith(mod)]
    bpy.ops.preferences.addon_disable(module=mod)
    out["still_enabled"] = mod in bpy.context.preferences.addons
    out["leftover_types"] = [n for n in dir(bpy.types) if n.startswith("NPR_ANATOMY")]
    out["our_handlers"] = [f"{k}:{getattr(f, '__module__', '')}" for k in dir(bpy.app.handlers)
                           if isinstance(getattr(bpy.app.handlers, k), list)
                           for f in getattr(bpy.app.handlers, k)
                           if str(getattr(f, "__module__", "")).startswith(mod)]
    out["our_menu_entries"] = [getattr(f, "__module__", "") for m in menus
                               for f in getattr(m.draw, "_draw_funcs", [])
                               if str(getattr(f, "__module__", "")).startswith(mod)]
    print("RESULT " + json.dumps(out))
""")


def _bpy_only(folder) -> str:
    """A folder holding links to ``bpy`` and the packages ``bpy`` declares it needs (numpy, cython,
    requests with its own, zstandard: what Blender bundles), taken from this venv."""
    import importlib.metadata as md

    folder.mkdir()
    site = os.path.dirname(os.path.dirname(md.distribution("bpy").locate_file("bpy/__init__.so")))
    wanted, todo = set(), ["bpy"]
    while todo:
        dist = md.distribution(todo.pop())
        if dist.metadata["Name"].lower() in wanted:
            continue
        wanted.add(dist.metadata["Name"].lower())
        for req in dist.requires or []:
            if "extra ==" not in req:
                todo.append(req.split(";")[0].split("<")[0].split(">")[0].split("=")[0].split("[")[0].strip())
        tops = (dist.read_text("top_level.txt") or "").split() or [dist.metadata["Name"].lower().replace("-", "_")]
        for f in dist.files or []:
            top = str(f).split("/")[0]
            if (
                (top.split(".")[0] in tops or top.endswith(".libs") or top.endswith(".py"))
                and not top.endswith(".dist-info")
                and not (folder / top).exists()
            ):
                src = os.path.join(site, top)
                if os.path.exists(src):
                    os.symlink(src, folder / top)
    return str(folder)


@pytest.fixture(scope="module")
def built_zip(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    r = subprocess.run(
        [sys.executable, os.path.join(ROOT, "tools", "build_extension.py"), "--output-dir", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    with open(os.path.join(ROOT, "blender_manifest.toml"), "rb") as fh:
        manifest = tomllib.load(fh)
    path = out / f"{manifest['id']}-{manifest['version']}.zip"
    assert path.exists(), os.listdir(out)
    return path, manifest


def test_zip_content_matches_manifest(built_zip):
    path, manifest = built_zip
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert "npr_anatomy_addon/ui/import_ops.py" in names and "shader_nodes/material.py" in names
    assert {f"shader_nodes/textures/{t}.png" for t in ("warm_depth", "charcoal", "cool_warm", "banded")} <= names
    assert "npr_anatomy_addon/data/samples/ct_head_small/COPYRIGHT.txt" in names
    assert "npr_anatomy_addon/data/samples/ct_head/CThead.info" in names
    for wheel in manifest["wheels"]:
        assert wheel[2:] in names
    assert not any(n.startswith(("tests/", ".venv/", "bench/", "tools/", ".git")) for n in names)
    assert sorted(manifest["platforms"]) == ["linux-x64", "macos-arm64", "macos-x64", "windows-x64"]
    assert list(manifest["permissions"]) == ["files"]
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]


def test_install_enable_import_disable(built_zip, tmp_path):
    path, _ = built_zip
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"), PYTHONPATH=_bpy_only(tmp_path / "site"))
    env.pop("PYTHONHOME", None)
    script = tmp_path / "install.py"
    script.write_text(INSTALL_SCRIPT)
    # -S: no site-packages of the venv; PYTHONPATH: bpy and its own dependencies only
    r = subprocess.run(
        [sys.executable, "-S", str(script), str(path), str(tmp_path / "cache")],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        cwd=str(tmp_path),
    )
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("RESULT ")]
    assert r.returncode == 0 and lines, r.stdout[-3000:] + r.stderr[-3000:]
    out = json.loads(lines[-1][7:])
    assert out["install"] == ["FINISHED"] and out["enabled"]
    assert out["module_file"].startswith(out["user_extensions"]), "the installed copy is the one running"
    assert out["operator_from"].startswith("bl_ext.user_default.npr_anatomy.")
    assert out["wheel_installed"], "the bundled SimpleITK wheel was installed by Blender"
    assert out["import"] == ["FINISHED"] and out["object"] == "headsq"
    assert out["grids"] == ["density", "normal"]
    assert out["panel"] and out["toon"]
    assert out["api"] == "bl_ext.user_default.npr_anatomy.npr_anatomy_addon.api", out["api"]
    assert out["api_look"] == ["TOON", "TOON"], "the installed API reads and saves the panel's look"
    assert out["from_wheels"] == {"PIL": True, "SimpleITK": True, "tomli_w": True, "tqdm": True}, out["from_wheels"]
    assert not out["pytest_visible"]
    assert out["render"] == ["FINISHED"] and out["still"][:2] == [[48, 48], True] and out["still"][2] > 0
    assert out["turntable"] == ["FINISHED"]
    assert out["files"] == ["still.png", "turn_0001.png", "turn_0002.png", "turn_turntable.gif"], out["files"]
    assert out["gif_frames"] == 2
    assert out["layers"] == ["ViewLayer", "NPR Focus Mask"]
    assert out["shipped_looks"] >= 8, "sample_configs travel with the extension (the presets menu)"
    assert out["vdb"].startswith(str(tmp_path / "cache")), "the cache-folder preference is honoured"
    assert len(out["menu_entries_enabled"]) == 2, out["menu_entries_enabled"]
    assert not out["still_enabled"]
    assert out["leftover_types"] == [] and out["our_handlers"] == [] and out["our_menu_entries"] == []
