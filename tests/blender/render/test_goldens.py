# SPDX-License-Identifier: GPL-3.0-or-later
"""Golden frames: every shading style on the bundled small CT head, in Cycles and in EEVEE.

Compared with Blender's render-test tolerance: a pixel fails when any channel differs by more than
4/255; an image fails when more than 1% of its pixels fail.

Regenerate after an intended change of the look (then look at the new PNGs before committing):

    NPR_ANATOMY_UPDATE_GOLDENS=1 .venv/bin/python -m pytest tests/blender/render/test_goldens.py
"""

from __future__ import annotations

import os

import bpy
import numpy as np
import pytest
from PIL import Image
from support.paths import GOLDEN_DIR, HEAD_SMALL

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look.levels import SHADING_STYLES
from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.volume.pipeline import prepare_volume

SIZE = 128
UPDATE = os.environ.get("NPR_ANATOMY_UPDATE_GOLDENS") == "1"
ENGINES = ("CYCLES", "EEVEE")


def golden_look(style: str) -> Look:
    """The default focus + context look with the bone level in ``style``."""
    look = Look()
    look.levels[0].shading = style
    look.levels[0].hatching.spacing = 5.0
    look.levels[0].matcap.spheres = 2  # a style transfer function: clay, then metal in the densest bone
    return look.validate()


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    """(engine, style) -> RGBA uint8 image, rendered on first use, in one Blender file."""
    tmp = tmp_path_factory.mktemp("goldens")
    prepared = prepare_volume(HEAD_SMALL, ImportSettings(orientation="LPI"), tmp / "cache")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    obj = scan_object.create_scan_object(prepared)
    sc.render.resolution_x = sc.render.resolution_y = SIZE
    camera_mod.frame_camera(sc, obj, "ANTERIOR")
    cache = {}

    def get(engine, style):
        if (engine, style) not in cache:
            look = golden_look(style)
            scan_object.apply_look(obj, look)
            render_mod.configure_render(sc, obj, "DRAFT", engine, look)
            path = tmp / f"{engine}_{style}.png"
            render_mod.render_to_file(sc, str(path))
            cache[engine, style] = np.asarray(Image.open(path).convert("RGBA"))
        return cache[engine, style]

    return get


def compare_to_golden(img: np.ndarray, name: str):
    path = os.path.join(GOLDEN_DIR, f"{name}.png")
    if UPDATE:
        os.makedirs(GOLDEN_DIR, exist_ok=True)
        Image.fromarray(img).save(path, optimize=True)
        pytest.skip(f"golden updated: {path}")
    assert os.path.exists(path), f"no golden {path}: run with NPR_ANATOMY_UPDATE_GOLDENS=1"
    gold = np.asarray(Image.open(path).convert("RGBA"))
    assert gold.shape == img.shape
    failed = (np.abs(img.astype(int) - gold.astype(int)) > 4).any(axis=2)
    assert failed.mean() <= 0.01, f"{name}: {failed.mean():.2%} of pixels differ by more than 4/255"


@pytest.mark.parametrize("style", SHADING_STYLES)
def test_cycles_golden(renders, style):
    compare_to_golden(renders("CYCLES", style), f"cycles_{style.lower()}")


@pytest.mark.parametrize("style", SHADING_STYLES)
def test_eevee_golden(renders, style):
    compare_to_golden(renders("EEVEE", style), f"eevee_{style.lower()}")


@pytest.mark.parametrize("style", SHADING_STYLES)
def test_cycles_and_eevee_agree(renders, style):
    """EEVEE integrates volumes on a blurred froxel grid, Cycles per pixel: the images agree in
    coverage and overall colour, not pixel for pixel. Bounds: alpha masks overlap (IoU >= 0.85) and
    the premultiplied colours differ by at most 0.08 on average (about 20/255), which a wrong normal
    transform, a missing level or a swapped style all exceed by far."""
    a = renders("CYCLES", style).astype(np.float64) / 255
    b = renders("EEVEE", style).astype(np.float64) / 255
    ma, mb = a[..., 3] > 0.3, b[..., 3] > 0.3
    iou = (ma & mb).sum() / max(1, (ma | mb).sum())
    assert iou >= 0.85, f"coverage IoU {iou:.2f}"
    pa, pb = a[..., :3] * a[..., 3:], b[..., :3] * b[..., 3:]
    diff = np.abs(pa - pb).mean()
    assert diff <= 0.08, f"mean premultiplied colour difference {diff:.3f}"
    both = ma & mb
    assert np.abs(pa[both].mean(axis=0) - pb[both].mean(axis=0)).max() < 0.08, "overall colour"


def roughness_across(img: np.ndarray) -> float:
    """How much rougher the picture is across (from column to column) than down (row to row): the mean
    second difference of the premultiplied colour along rows over that along columns, inside the subject.
    Stripes running down the picture raise it; a picture without them is about as rough either way."""
    a = img.astype(np.float64) / 255
    p, cov = a[..., :3] * a[..., 3:], a[..., 3] > 0.5
    across = np.abs(p[:, 1:-1] - (p[:, :-2] + p[:, 2:]) / 2).sum(-1)[cov[:, 1:-1] & cov[:, :-2] & cov[:, 2:]]
    down = np.abs(p[1:-1] - (p[:-2] + p[2:]) / 2).sum(-1)[cov[1:-1] & cov[:-2] & cov[2:]]
    return float(across.mean() / down.mean())


@pytest.mark.parametrize("style", ("XTOON", "MATCAP"))
def test_eevee_image_lookups_draw_no_stripes(renders, style):
    """X-Toon's texture and the lit spheres read per froxel: with a mip-mapped (Linear) lookup EEVEE
    drew fine stripes down the picture (matcap, CT head 128², EEVEE DRAFT: 1.44 times as rough across
    as down, Cycles 1.05-1.12); the nearest-texel lookup reads the full-size image (1.14)."""
    eevee, cycles = roughness_across(renders("EEVEE", style)), roughness_across(renders("CYCLES", style))
    assert eevee < 1.2 * cycles, f"EEVEE {eevee:.2f} times as rough across as down, Cycles {cycles:.2f}"
