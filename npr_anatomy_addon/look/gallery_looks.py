# SPDX-License-Identifier: GPL-3.0-or-later
"""The looks of the galleries: the dissertation's figures as looks on the bundled CT head, the
filters sheet, the looks per kind of scan, label looks on the abdomen CT, the lit spheres and
enhancement rows. Pure (no Blender); ``outputs.gallery`` renders them, tools and tests build on them."""

from __future__ import annotations

import os
from typing import Any, Callable

from ..io.import_settings import ImportSettings
from ..io.samples import DATA_DIR
from . import config_files as config
from .model import Look

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # holds sample_configs/


def style_look(bone="NONE", contours=False, skin=None, **kw) -> Look:
    look = Look()
    lv = look.levels[0]
    lv.shading = bone
    lv.contours.enabled = contours
    if skin is not None:
        look.levels[1].shading = skin
    for key, value in kw.items():
        obj, attr = key.split("__")
        target = {
            "tf": look.transfer_function.skin,
            "bone": lv,
            "toon": lv.toon,
            "skin": look.levels[1],
            "skinx": look.levels[1].xtoon,
        }[obj]
        setattr(target, attr, value)
    return look.validate()


def style_panels() -> list[tuple[str, Look]]:
    """(caption, look) for each panel, in the order of the dissertation's figures (its numbering:
    contours 11, Phong 12, toon 13, two-tone 14, hatching 15, X-Toon 16, toon thresholds 19, X-Toon
    skin opacities 20, Phong bone + X-Toon skin 23, Phong focus + desaturated context 24)."""
    toon = []
    for th, tones in (
        ([0.5], [0.45, 1.0]),
        ([0.35, 0.7], [0.4, 0.75, 1.0]),
        ([0.15, 0.35, 0.6, 0.85], [0.3, 0.55, 0.75, 0.9, 1.0]),
    ):
        toon.append(
            (
                f"Toon, {len(th)} threshold{'s' if len(th) > 1 else ''} (fig. {13 if len(th) == 4 else 19})",
                style_look("TOON", True, toon__thresholds=th, toon__tones=tones),
            )
        )
    return [
        ("Contours (fig. 11)", style_look("NONE", True)),
        ("Phong (fig. 12)", style_look("PHONG", False)),
        *toon,
        ("Two-tone (fig. 14)", style_look("TWO_TONE", True)),
        ("Hatching (fig. 15)", style_look("HATCHING", True)),
        ("X-Toon (fig. 16)", style_look("XTOON", True)),
        ("Phong bone, X-Toon skin 0.02 (fig. 20, 23)", style_look("PHONG", True, skin="XTOON", tf__opacity=0.02)),
        ("X-Toon skin, opacity 0.08 (fig. 20)", style_look("PHONG", True, skin="XTOON", tf__opacity=0.08)),
        ("X-Toon skin, opacity 0.25 (fig. 20)", style_look("PHONG", True, skin="XTOON", tf__opacity=0.25)),
        ("Focus + desaturated context (fig. 24)", Look().validate()),
    ]


def filter_look(filtered: bool) -> Look:
    look = Look()
    skin = look.levels[1]
    skin.shading, skin.filtered = "PHONG", filtered
    skin.abstraction.saturation = False
    look.transfer_function.skin.opacity = 0.12
    return look.validate()


def filter_panels() -> list[tuple[str, dict, Look]]:
    """(caption, import settings overrides, look): figure 25, then image-space effects."""

    def post(**parts):
        look = filter_look(False)
        for part, values in parts.items():
            for k, v in values.items():
                setattr(getattr(look.post, part), k, v)
        return look.validate()

    return [
        ("Original (fig. 25a)", {}, filter_look(False)),
        ("3D Kuwahara r=2 skin (fig. 25b)", {"filter": "KUWAHARA", "filter_radius": 2.0}, filter_look(True)),
        ("3D bilateral s=1.5 skin (fig. 25c)", {"filter": "BILATERAL", "filter_radius": 1.5}, filter_look(True)),
        ("3D box r=2 skin (fig. 25d)", {"filter": "BOX", "filter_radius": 2.0}, filter_look(True)),
        (
            "2D Sobel outline of the bone",
            {},
            post(edges={"method": "SOBEL", "source": "FOCUS_MASK", "threshold": 0.2, "color": (0.1, 0.05, 0.02)}),
        ),
        ("2D DoG lines on depth", {}, post(edges={"method": "DOG", "source": "DEPTH", "width": 1.2, "threshold": 0.1})),
        ("2D Kuwahara on the skin", {}, post(abstraction={"method": "KUWAHARA", "where": "CONTEXT", "size": 6})),
        (
            "2D anisotropic Kuwahara + outline",
            {},
            post(
                abstraction={"method": "ANISOTROPIC_KUWAHARA", "where": "ALL", "size": 6},
                edges={"method": "SOBEL", "source": "FOCUS_MASK", "threshold": 0.2},
            ),
        ),
    ]


# The looks per modality and the real scans of their kind they are shown on (the project's shared
# scans, ../shared/data, and the bundled head): (caption, look file, scan, modality of the scan).
MODALITY_PANELS = (
    ("CT head: skull focus, skin context", "ct_head_skull.toml", ("bundled", "ct_head/CThead.mha"), "CT"),
    (
        "CT abdomen: bones focus, organs context",
        "ct_abdomen_bones.toml",
        ("shared", "ct_abdomen/example_ct.nii.gz"),
        "AUTO",
    ),
    ("Industrial CT: enamel toon, dentin two-tone", "industrial_tooth.toml", ("shared", "ct_tooth/tooth.nhdr"), "AUTO"),
    ("MRI T2, skull-stripped brain: gyri", "mri_brain_gyri.toml", ("shared", "mri_brain/T2.nii.gz"), "MRI_T2"),
    ("MRI T1, whole head: the brain mask in focus", "mri_head_brain.toml", ("shared", "mri_head/MR.nii.gz"), "MRI_T1"),
    (
        "MRI abdomen slab from above: organs",
        "mri_abdomen_organs.toml",
        ("shared", "mri_abdomen/example_mr_sm.nii.gz"),
        "MRI_T1",
    ),
)


def modality_items(shared_data: str) -> list:
    """(caption, scan, import settings, look, camera) of every modality panel whose scan is there."""
    looks = os.path.join(ROOT, "sample_configs")
    items = []
    for caption, look_file, (where, rel), modality in MODALITY_PANELS:
        scan = os.path.join(DATA_DIR if where == "bundled" else shared_data, rel)
        if os.path.exists(scan):
            ill = config.load(os.path.join(looks, look_file), need_scan=False)
            items.append((caption, scan, ImportSettings(modality=modality), ill.look, ill.camera))
    return items


# Label looks on the shared abdomen CT (anterior unless the camera says otherwise): (caption, look, camera).
ORGANS = [
    ("liver", "liver", (0.62, 0.2, 0.16)),
    ("kidneys", "kidney_*", (0.45, 0.25, 0.6)),
    ("spleen", "spleen", (0.75, 0.45, 0.2)),
]


def organ_levels(**extra) -> dict:
    levels = [
        {"name": n, "labels": spec, "own_colour": True, "colour": list(c), "opacity": 0.9, "shading": "PHONG"}
        for n, spec, c in ORGANS
    ]
    return {"levels": levels, **extra}


# bold strokes on most of a surface lit from the camera (legible at a gallery tile's size)
STROKES = {"thresholds": [0.97, 0.75], "spacing": 4.0, "width": 0.5, "strength": 1.0}


SHOWN = "all, unlabelled, -liver, -kidney_*, -spleen, -vertebrae_*, -rib_*, -sacrum, -hip_*"


LABEL_PANELS = (
    (
        "Liver in focus (toon), spine hatched, skin 0.01",
        {
            "levels": [
                {
                    "name": "liver",
                    "labels": "liver",
                    "own_colour": True,
                    "colour": [0.1, 0.7, 0.25],
                    "opacity": 1.0,
                    "shading": "TOON",
                },
                {
                    "name": "spine",
                    "labels": "vertebrae_*",
                    "density_from": 0.46,
                    "shading": "HATCHING",
                    "hatching": STROKES,
                },
            ],
            "transfer_function": {"skin": {"opacity": 0.01}},
        },
        {},
    ),
    ("Organs by label over the skeleton", organ_levels(transfer_function={"skin": {"opacity": 0.0}}), {}),
    (
        "Organs, ghosting 1.0 over 40 mm, skin 0.03",
        organ_levels(transfer_function={"skin": {"opacity": 0.03}}, labels={"ghosting": 1.0, "ghost_radius": 40.0}),
        {},
    ),
    ("Organs and bones only: the rest hidden", organ_levels(labels={"hidden": SHOWN}), {"azimuth": -35.0}),
    (
        "Cutaway: the front cut, the liver whole",
        {
            "levels": [
                {
                    "name": "liver",
                    "labels": "liver",
                    "own_colour": True,
                    "colour": [0.62, 0.2, 0.16],
                    "opacity": 0.9,
                    "shading": "PHONG",
                }
            ],
            "transfer_function": {"skin": {"opacity": 0.04}},
            "cutaway": {"enabled": True, "direction": "ANTERIOR", "position": [0.0, -40.0, 0.0]},
        },
        {"azimuth": 30.0},
    ),
    (
        "Vertebrae and ribs from behind, hatched",
        {
            "levels": [
                {
                    "name": "spine",
                    "labels": "vertebrae_* | rib_*",
                    "density_from": 0.46,
                    "shading": "HATCHING",
                    "hatching": STROKES,
                }
            ],
            "transfer_function": {"skin": {"opacity": 0.0}},
            "labels": {"hidden": "all, unlabelled, -vertebrae_*, -rib_*"},
        },
        {"view": "POSTERIOR", "elevation": 20.0},
    ),
)


def _focus(look: Look) -> Any:
    return look.levels[0]


def _spheres(*names: str, at: tuple = (0.0, 0.5, 1.0)) -> Callable:
    def edit(look: Look) -> None:
        lv = _focus(look)
        lv.shading, lv.contours.enabled = "MATCAP", False
        m = lv.matcap
        m.spheres, m.at = len(names), list(at)
        for field, name in zip(("sphere", "sphere_2", "sphere_3"), names):
            setattr(m, field, name)

    return edit


def _edit(**fields) -> Callable:
    """Set ``part__field`` of the focus level (``skin_part__field``: of the last level)."""

    def edit(look: Look) -> None:
        for key, value in fields.items():
            where, part, name = (
                (look.levels[-1], *key[5:].split("__")) if key.startswith("skin_") else (_focus(look), *key.split("__"))
            )
            setattr(getattr(where, part), name, value)

    return edit


# (caption, edit of the kind's look): what each panel changes on the look made for its kind of scan
STYLES2_PANELS = (
    ("The kind's look", lambda look: None),
    ("Lit sphere: clay", _spheres("matcap_clay")),
    ("Lit sphere: pencil", _spheres("matcap_pencil")),
    (
        "Style TF: warm-cool, clay, metal",
        _spheres("matcap_warm_cool", "matcap_clay", "matcap_metal", at=(0.0, 0.3, 0.7)),
    ),
    ("Boundary enhancement (power 1)", _edit(enhancement__boundary=True, skin_enhancement__boundary=True)),
    ("Silhouette enhancement: glass", _edit(enhancement__silhouette=True, enhancement__silhouette_power=1.5)),
    ("Depth cueing, warm near / cool far", _edit(depth_cue__cue=True, depth_cue__shift=True)),
    (
        "Contours 2 px (curvature-corrected)",
        _edit(contours__enabled=True, contours__width_mode="PIXELS", contours__width=2.0),
    ),
)


# the scans: (row caption, look file, scan (where, path), modality)
STYLES2_SCANS = (
    ("CT head", "ct_head_skull.toml", ("bundled", "ct_head/CThead.mha"), "CT"),
    ("MRI brain", "mri_brain_gyri.toml", ("shared", "mri_brain/T2.nii.gz"), "MRI_T2"),
)


def styles2_items(shared_data: str) -> list:
    """(caption, scan, import settings, look, camera) of every styles2 panel whose scan is there."""
    looks = os.path.join(ROOT, "sample_configs")
    items = []
    for row, look_file, (where, rel), modality in STYLES2_SCANS:
        scan = os.path.join(DATA_DIR if where == "bundled" else shared_data, rel)
        if not os.path.exists(scan):
            continue
        for caption, edit in STYLES2_PANELS:
            ill = config.load(os.path.join(looks, look_file), need_scan=False)
            edit(ill.look)
            items.append(
                (f"{row}: {caption}", scan, ImportSettings(modality=modality), ill.look.validate(), ill.camera)
            )
    return items
