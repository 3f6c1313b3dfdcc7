# SPDX-License-Identifier: GPL-3.0-or-later
"""Write sample_configs/*.toml: the dissertation's looks, as short look files (only what differs
from the default look; no scan).

    python tools/make_sample_configs.py
"""

from __future__ import annotations

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from npr_anatomy_addon.look.config_files import save
from npr_anatomy_addon.look.gallery_looks import style_look
from npr_anatomy_addon.look.illustration import Camera, Illustration
from npr_anatomy_addon.look.model import Look

OUT = os.path.join(ROOT, "sample_configs")


def looks():
    hatched = style_look("HATCHING", True)
    hatched.levels[0].hatching.spacing = 5.0
    outlined = Look()  # beyond the dissertation: image-space outline of the bone, abstracted skin
    outlined.post.edges.method, outlined.post.edges.source, outlined.post.edges.threshold = "SOBEL", "FOCUS_MASK", 0.2
    outlined.post.abstraction.method, outlined.post.abstraction.where = "KUWAHARA", "CONTEXT"
    lit = Look()  # a lit-sphere style transfer function on the bone, thin contours
    bone = lit.levels[0]
    bone.shading = "MATCAP"
    bone.matcap.spheres, bone.matcap.at = 3, [0.0, 0.3, 0.7]
    bone.matcap.sphere, bone.matcap.sphere_2, bone.matcap.sphere_3 = "matcap_warm_cool", "matcap_clay", "matcap_metal"
    bone.contours.width_mode, bone.contours.width = "PIXELS", 1.5
    cutaway = Look()  # the skin cut open on the patient's left: the skull shows there, the skin stays on the right
    cutaway.transfer_function.skin.opacity = 0.3
    cutaway.cutaway.enabled, cutaway.cutaway.direction = True, "LEFT"
    return {
        "cutaway_skull": cutaway.validate(),
        "lit_sphere_skull": lit.validate(),
        "focus_context_skull": Look().validate(),
        "toon_bone": style_look("TOON", True, tf__opacity=0.0),
        "two_tone_head": style_look("TWO_TONE", True, skin="TWO_TONE"),
        "hatched_skull": hatched,
        "xtoon_skin_opacity_0.02": style_look("PHONG", True, skin="XTOON", tf__opacity=0.02),
        "xtoon_skin_opacity_0.08": style_look("PHONG", True, skin="XTOON", tf__opacity=0.08),
        "xtoon_skin_opacity_0.25": style_look("PHONG", True, skin="XTOON", tf__opacity=0.25),
        "phong_bone_xtoon_skin": style_look("PHONG", True, skin="XTOON"),
        "outlined_skull_abstract_skin": outlined.validate(),
        **modality_looks(),
    }


VIEW = {"mri_abdomen_organs": "SUPERIOR", "mri_head_brain": "LEFT"}  # looks that come with their own view


# Contours that read at print size on any scan (bench/bench_legibility.py --modalities: >= 3x darker than
# the surface beside them): strokes at full strength, inked, so a translucent focus (the whole head's
# brain) does not show through them
INKED = {"ink": 1.0, "strength": 1.0}


def modality_looks() -> dict:
    """Looks per kind of scan: peaks and levels placed on the scan's tissue classes (``at``), so
    they fit every scan of that kind; marked with the modality they are made for."""
    return {
        name: Look.from_dict(data).validate()
        for name, data in {
            # CT head: skull in focus, skin as context (the default look), for CT only
            "ct_head_skull": {"modality": "CT"},
            # CT chest/abdomen: bones in focus (Phong + contours), the organs as a faint red haze
            "ct_abdomen_bones": {
                "modality": "CT",
                "transfer_function": {
                    "skin": {
                        "name": "organs",
                        "at": "soft tissue | class 3 of 4",
                        "width": 0.01,
                        "opacity": 0.02,
                        "color": [0.85, 0.45, 0.4],
                    },
                    "bone": {"at": "bone | class 4 of 4"},
                },
                # the bones' thin, spongy surfaces: lines of a width in pixels (the angle contour speckles them),
                # 4 px: at 3 px the 1024² DRAFT lines were 2.8x darker than the bone beside them, at 4 px 3.6x
                "levels": [
                    {
                        "name": "bone",
                        "at": "bone | class 4 of 4",
                        "contours": {**INKED, "width_mode": "PIXELS", "width": 4.0},
                    },
                    {"name": "skin", "contours": {"enabled": False}},
                ],
            },
            # CT angiography: the contrast-filled vessels (iodine, about 200-550 HU) red with contours, opaque where a
            # few mm thick, the bone (cortical, from about 800 HU) a pale ghost, the skin a faint shell. Cancellous
            # bone and cortical bone's partial-volume rim share the vessels' HU (a transfer function cannot tell
            # them apart: a segmentation's labels can)
            "cta_vessels": {
                "modality": "CT",
                "transfer_function": {
                    "skin": {"opacity": 0.02},
                    "bone": {
                        "name": "vessels",
                        "at": "375 HU",
                        "width": 0.11,
                        "opacity": 0.3,
                        "color": [0.78, 0.12, 0.1],
                    },
                    "other": {
                        "name": "bone",
                        "at": "1300 HU",
                        "width": 0.3,
                        "opacity": 0.04,
                        "color": [0.95, 0.93, 0.88],
                    },
                },
                "levels": [{"name": "bone", "enabled": False}, {"name": "vessels", "at": "180 HU", "shading": "PHONG"}],
            },
            # industrial / micro-CT of a tooth: enamel (the brightest class) toon-shaded, dentin two-tone
            "industrial_tooth": {
                "transfer_function": {
                    "skin": {
                        "name": "dentin",
                        "at": "class 3 of 4",
                        "width": 0.2,
                        "opacity": 0.08,
                        "color": [0.95, 0.85, 0.7],
                    },
                    "bone": {
                        "name": "enamel",
                        "at": "brightest",
                        "width": 0.2,
                        "opacity": 0.9,
                        "color": [0.97, 0.97, 0.93],
                    },
                    "other": {"opacity": 0.0},
                },
                "levels": [
                    {"name": "bone", "at": "brightest", "shading": "TOON", "contours": INKED},
                    {"name": "skin", "shading": "TWO_TONE"},
                ],
            },
            # MRI of a skull-stripped brain: the brain surface (gyri) with contours; the brightest class
            # (fluid in T2) and the background clear
            "mri_brain_gyri": {
                "modality": "MRI",
                "transfer_function": {
                    "skin": {"opacity": 0.0},
                    "bone": {
                        "name": "brain",
                        "at": "class 2 of 4",
                        "width": 0.15,
                        "opacity": 0.9,
                        "color": [0.92, 0.8, 0.75],
                    },
                    "other": {"opacity": 0.0},
                },
                "levels": [{"name": "bone", "at": "class 2 of 4"}],
                # the thin translucent gyri need 4x the samples and the finest step for each quality's
                # image quality (bench/bench_quality.py: at step 1.5, 3 samples reach 27.9 dB; at step 1, 33.6),
                # and FINAL half a voxel's step: at one voxel it is 34.2 dB from a render at a quarter voxel's
                # step, at half a voxel 48.8 dB, converged in depth (docs/user/eevee.md)
                "render": {"sample_factor": 4.0, "max_step": 1.0, "final_step": 0.5},
            },
            # MRI of a whole head (T1): the brain in focus, the scalp and the skull ghosted around it. The scalp's
            # fat and skin are as bright as the brain in T1, so the look asks for the brain mask (the label
            # "brain", found at import) and its focus level shows that label; ghosting clears the context within
            # 15 mm of the brain (the scalp and skull over it), fading back in over 7.5 mm more; the fat (the
            # brightest class) stays clear; seen from the left. Without a brain mask (none found: the import
            # says why) the focus level falls back to the brain's class 12 mm below the skin. The sulci's lines
            # at |n.v| < 0.4: at the default 0.3 a ray crosses too little of a sulcus's wall for a dark line
            # (1024² DRAFT: 2.7x darker than the brain beside them; at 0.4, 3.9x)
            "mri_head_brain": {
                "modality": "MRI",
                "brain_mask": True,
                "transfer_function": {
                    "skin": {"at": "class 2 of 4", "opacity": 0.0},
                    "bone": {"name": "brain", "at": "class 3 of 4", "width": 0.2, "color": [0.92, 0.78, 0.72]},
                    "other": {"at": "brightest", "opacity": 0.0},
                },
                "levels": [
                    {"name": "brain", "labels": "brain", "at": "class 3 of 4", "contours": {**INKED, "threshold": 0.4}},
                    {"name": "bone", "enabled": False},
                    {"name": "skin", "opacity_scale": 0.05},
                ],
                "labels": {"ghosting": 1.0},
            },
            # MRI of an abdomen (a thin slab): the organs (class 3 of 4) in focus, the body wall faint, fat
            # nearly clear, seen from above (the slab's face)
            "mri_abdomen_organs": {
                "modality": "MRI",
                "transfer_function": {
                    "skin": {"name": "body", "at": "class 2 of 4", "width": 0.1, "opacity": 0.03},
                    "bone": {
                        "name": "organs",
                        "at": "class 3 of 4",
                        "width": 0.2,
                        "opacity": 0.6,
                        "color": [0.85, 0.55, 0.5],
                    },
                    "other": {"name": "fat", "at": "brightest", "opacity": 0.05},
                },
                "levels": [{"name": "bone", "at": "class 3 of 4", "contours": INKED}],
            },
            # CT with a TotalSegmentator segmentation (its label names): the liver in focus (toon, its own
            # colour), the vertebrae hatched, the rest of the body a faint haze cleared around the liver;
            # render with --labels SEG (or [scan] labels): the same look for every such segmentation
            "ct_labels_liver_focus": {
                "modality": "CT",
                "transfer_function": {"skin": {"opacity": 0.02}},
                "levels": [
                    {
                        "name": "liver",
                        "labels": "liver",
                        "own_colour": True,
                        "colour": [0.62, 0.2, 0.16],
                        "opacity": 0.9,
                        "shading": "TOON",
                    },
                    {
                        "name": "vertebrae",
                        "labels": "vertebrae_*",
                        "density_from": 0.46,
                        "shading": "HATCHING",
                        "hatching": {"spacing": 4.0, "thresholds": [0.97, 0.75]},
                    },
                ],
                "labels": {"ghosting": 1.0, "ghost_radius": 30.0},
                # a label's soft edge (a voxel or two over which the level's weight rises) is what one-voxel
                # steps skip over: FINAL at half a voxel's step (one voxel: 38.1 dB from a render at a quarter
                # voxel's step, half a voxel: 49.0 dB, converged in depth; docs/user/eevee.md)
                "render": {"final_step": 0.5},
            },
        }.items()
    }


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, look in looks().items():
        # a look file: no [scan] (the scan and its import settings belong to the scan, not the look)
        camera = Camera(view=VIEW.get(name, "ANTERIOR"))
        print("wrote", save(Illustration(look=look, camera=camera), os.path.join(OUT, f"{name}.toml")))


if __name__ == "__main__":
    main()
