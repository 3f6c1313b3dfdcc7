# SPDX-License-Identifier: GPL-3.0-or-later
"""Label levels on the real ct_abdomen segmentation (41 structures): the liver in the focus colour,
the vertebrae hatched at the set stroke period, a hidden label removes exactly its pixels, the label
grids are smooth memberships three to a grid, a folder of masks, the panel's label list.

The shared ``example_seg.nii.gz`` is read as it is: its header places its 30 slices over the scan's slices
82-111, where its anatomy lies (``test_the_shared_segmentation_lies_over_its_anatomy``).
"""

from __future__ import annotations

import json
import os
import shutil

import bpy
import numpy as np
import pytest
import SimpleITK as sitk
from PIL import Image
from support.paths import shared

from npr_anatomy_addon.core.errors import ScanError
from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.io.label_maps import read_label_map
from npr_anatomy_addon.look.model import Look, LookError
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.ui import props
from npr_anatomy_addon.volume import label_grids
from npr_anatomy_addon.volume.pipeline import prepare_volume

CT = shared("ct_abdomen", "example_ct.nii.gz")
SEG = shared("ct_abdomen", "example_seg.nii.gz")
NAMES = shared("ct_abdomen", "example_seg_labels.json")
GREEN = (0.1, 0.75, 0.2)


def _fit(seg_path):
    """Median HU of the scan under the liver, the lungs and the vertebrae of a label map."""
    ct = sitk.ReadImage(CT)
    ids = read_label_map(seg_path, ct, CT).ids_array()
    hu = sitk.GetArrayFromImage(ct)
    return tuple(float(np.median(hu[np.isin(ids, group)])) for group in ([5], [10, 11, 12, 13, 14], [30, 31, 32]))


@pytest.fixture(scope="module")
def abdomen(tmp_path_factory):
    d = tmp_path_factory.mktemp("labels")
    return prepare_volume(CT, ImportSettings(), d / "cache", labels=SEG)


class Stage:
    def __init__(self, prepared, tmp_path, look, view="ANTERIOR", size=128):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.scene = bpy.context.scene
        self.obj = scan_object.create_scan_object(prepared, look=look)
        self.scene.render.resolution_x = self.scene.render.resolution_y = size
        camera_mod.frame_camera(self.scene, self.obj, view)
        self.tmp, self.count = tmp_path, 0

    def render(self, look, engine="CYCLES", denoise=True):
        # denoise=False: each pixel's own samples, for tests that compare pixels between renders (a
        # denoiser mixes in its neighbours')
        look.render.denoise = denoise
        scan_object.apply_look(self.obj, look)
        render_mod.configure_render(self.scene, self.obj, "DRAFT", engine, look)
        self.scene.render.film_transparent = True
        self.count += 1
        path = self.tmp / f"r{self.count}.png"
        render_mod.render_to_file(self.scene, str(path))
        return np.asarray(Image.open(path).convert("RGBA")).astype(int)


def label_look(skin: float = 0.02, **hidden) -> Look:
    look = Look.from_dict(
        {
            "levels": [
                {
                    "name": "liver",
                    "labels": "liver",
                    "own_colour": True,
                    "colour": list(GREEN),
                    "opacity": 1.0,
                    "shading": "NONE",
                    "contours": {"enabled": False},
                },
                {
                    "name": "vertebrae",
                    "labels": "vertebrae_*",
                    "density_from": 0.46,
                    "shading": "HATCHING",
                    "hatching": {"spacing": 8.0, "angle": 90.0, "thresholds": [1.0]},
                },
            ],
            "transfer_function": {"skin": {"opacity": skin}},
            "labels": hidden,
        }
    )
    return look


def only(look: Look, spec: str) -> Look:
    out = look.copy()
    out.labels.hidden = f"all, unlabelled, -{spec}"
    return out.validate()


def test_the_shared_segmentation_lies_over_its_anatomy(tmp_path):
    """Read as it is, in patient space: liver tissue under the liver, air under the lungs, bone under the
    vertebrae. A label map placed anywhere else (its old header said slice 0: the liver over the pelvis's
    soft tissue and fat, the lungs over +1 HU) fails this."""
    liver, lungs, vertebrae = _fit(SEG)
    assert 30 < liver < 90, f"liver tissue under the liver label: {liver:.0f} HU"
    assert lungs < -600 and vertebrae > 150, f"lungs {lungs:.0f} HU, vertebrae {vertebrae:.0f} HU"
    seg = sitk.ReadImage(SEG)
    misplaced = sitk.Image(seg)
    origin = list(seg.GetOrigin())
    origin[2] -= 82 * seg.GetSpacing()[2]  # where the old header put it: over the scan's slice 0
    misplaced.SetOrigin(origin)
    path = tmp_path / "misplaced.nii.gz"
    sitk.WriteImage(misplaced, str(path))
    liver, lungs, vertebrae = _fit(path)
    assert not (30 < liver < 90 and lungs < -600), "a misplaced label map is caught"


def test_the_liver_is_drawn_in_the_focus_colour(abdomen, tmp_path):
    look = label_look(skin=0.0).validate()  # nothing in front of it: its own colour, unmixed
    st = Stage(abdomen, tmp_path, look)
    px = st.render(look)
    alone = st.render(only(look, "liver"))
    liver = alone[..., 3] > 200
    assert liver.sum() > 300, "the liver is in view"
    g = px[..., 1] - np.maximum(px[..., 0], px[..., 2])
    green = g > 40
    assert green[liver].mean() > 0.8, f"liver pixels in the focus colour: {green[liver].mean():.2f}"
    near = np.zeros_like(liver)
    near[1:-1, 1:-1] = (alone[..., 3] > 0)[1:-1, 1:-1]
    assert green[~near].mean() < 0.01, "nothing else is"
    ys, xs = np.nonzero(liver)
    assert xs.mean() < 64 and ys.mean() < 64, "the liver at the patient's right (image left), up in the belly"


def test_hiding_a_label_removes_exactly_its_pixels(abdomen, tmp_path):
    look = label_look()
    st = Stage(abdomen, tmp_path, look)
    shown = st.render(look, denoise=False)
    gone = st.render(label_look(hidden="liver").validate(), denoise=False)
    alone = st.render(only(look, "liver"), denoise=False)
    changed = np.abs(shown - gone).max(axis=2) > 3
    core, reach = alone[..., 3] > 200, alone[..., 3] > 0
    for _ in range(2):  # within two pixels: a voxel's soft edge
        reach = reach | np.roll(reach, 1, 0) | np.roll(reach, -1, 0) | np.roll(reach, 1, 1) | np.roll(reach, -1, 1)
    assert changed[core].mean() > 0.97, "every liver pixel changes"
    assert changed[~reach].sum() == 0, f"{changed[~reach].sum()} pixels outside the liver changed"


def test_the_vertebrae_are_hatched_at_the_set_period(abdomen, tmp_path):
    look = label_look(skin=0.0).validate()
    st = Stage(abdomen, tmp_path, look, view="POSTERIOR", size=256)
    px = st.render(look, denoise=False)
    alone = st.render(only(look, "vertebrae_*"), denoise=False)
    spine = alone[..., 3] > 200
    assert spine.sum() > 400
    n = 32

    def spectrum(lum):  # strokes at angle 90 run along image x: their period shows down the spine's columns
        out = np.zeros(n // 2 + 1)
        for c in cols:
            rows = np.nonzero(spine[:, c])[0]
            seg = lum[rows[0] : rows[0] + n, c]
            out += np.abs(np.fft.rfft((seg - seg.mean()) * np.hanning(n)))
        return out

    cols = [c for c in range(px.shape[1]) if spine[:, c].sum() >= n]
    hatched = spectrum(px[..., :3].mean(axis=2))
    peak = max(range(1, n // 2 + 1), key=lambda k: hatched[k])
    period = n / peak
    assert len(cols) > 5 and abs(period - 8.0) <= 1.5, f"stroke period {period:.1f} px on the vertebrae, set 8"
    phong = look.copy()
    phong.levels[1].shading = "PHONG"
    plain = spectrum(st.render(phong.validate())[..., :3].mean(axis=2))
    assert hatched[peak] > 2 * plain[peak], "the period is the strokes', not the anatomy's"


def test_ghosting_clears_the_context_in_front_of_the_focus(abdomen, tmp_path):
    from npr_anatomy_addon.look.gallery_looks import organ_levels

    plain = Look.from_dict(organ_levels(transfer_function={"skin": {"opacity": 0.03}})).validate()
    ghosted = Look.from_dict(
        organ_levels(transfer_function={"skin": {"opacity": 0.03}}, labels={"ghosting": 1.0, "ghost_radius": 40.0})
    ).validate()
    st = Stage(abdomen, tmp_path, plain)
    a, b = st.render(plain), st.render(ghosted)
    liver = st.render(only(plain, "liver"))[..., 3] > 200
    far = ~st.render(only(ghosted, "liver"))[..., 3].astype(bool)
    red = lambda px: (px[..., 0] - px[..., 1]).astype(float)  # noqa: E731
    assert red(b)[liver].mean() > red(a)[liver].mean() + 15, "the liver shows through its cleared surroundings"
    assert np.abs(b - a)[far & (np.abs(np.indices(far.shape)[0] - 100) < 10)].mean() < 2, (
        "the context far from the focus is as it was"
    )


def test_label_grids_are_smooth_memberships_three_to_a_grid(abdomen, tmp_path):
    look = label_look(hidden="stomach", ghosting=0.5).validate()
    roles = label_grids.slots(look, abdomen.meta)
    assert set(roles) == {("level", 0), ("level", 1), "hidden", "ghost"}
    key, where = label_grids.layout(roles)
    assert len({g for g, _ in where.values()}) == 2, "four slots: two vec3 grids"
    st = Stage(abdomen, tmp_path, look)
    names = {g.name for g in st.obj.data.grids}
    assert {g for g, _ in where.values()} <= names and "label_ids" in names
    assert st.obj.data.filepath.endswith(f"-L{key}.vdb"), "a derived file beside the scan's"
    ids = read_label_map(abdomen.meta["labels"]["path"], sitk.ReadImage(CT), CT).ids_array()
    liver = label_grids.membership(ids, roles[("level", 0)], (3.0, 3.0, 3.0))
    inside, outside = ids == 5, ids != 5
    assert liver[inside].mean() > 0.7 and liver[outside].mean() < 0.02
    assert 0.05 < liver[(liver > 0) & (liver < 1)].size / max(1, inside.sum()), "a soft edge, not a step"
    with pytest.raises(LookError, match="names no label"):
        scan_object.apply_look(st.obj, Look.from_dict({"levels": [{"name": "heart", "labels": "heart_x"}]}))


def test_a_label_look_on_a_scan_without_labels_says_so(tmp_path):
    from support.paths import HEAD_SMALL

    prepared = prepare_volume(HEAD_SMALL, ImportSettings(), tmp_path / "cache")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    with pytest.raises(LookError, match="has no label map"):
        scan_object.create_scan_object(prepared, look=label_look())
    assert not bpy.data.objects and not bpy.data.volumes, "nothing left behind"


def test_the_last_level_is_a_density_level():
    with pytest.raises(LookError, match="the last level"):
        Look.from_dict({"levels": [{"name": "skin", "enabled": False}, {"name": "bone", "labels": "liver"}]})


def test_a_folder_of_masks_is_one_label_map(tmp_path):
    seg_path = SEG
    seg = sitk.ReadImage(seg_path)
    folder = tmp_path / "masks"
    folder.mkdir()
    for name, label in (("spleen", 1), ("liver", 5)):
        sitk.WriteImage(sitk.Cast(seg == label, sitk.sitkUInt8), str(folder / f"{name}.nii.gz"))
    ct = sitk.ReadImage(CT)
    lm = read_label_map(folder, ct, CT)
    assert lm.names == {1: "liver", 2: "spleen"}, "ids in name order, named by the files"
    whole = read_label_map(seg_path, ct, CT).ids_array()
    ids = lm.ids_array()
    assert np.array_equal(ids == 1, whole == 5) and np.array_equal(ids == 2, whole == 1)
    (folder / "notes.txt").write_text("not a mask")
    assert read_label_map(folder, ct, CT).names == lm.names, "other files are not masks"
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ScanError, match="holds no mask files"):
        read_label_map(empty, ct, CT)


def test_the_panel_label_list_hides_and_moves_labels(addon, abdomen, tmp_path):
    from npr_anatomy_addon.ui import label_panel

    look = label_look().validate()
    st = Stage(abdomen, tmp_path, look)
    props.store(st.obj, look)
    bpy.context.view_layer.objects.active = st.obj
    assert bpy.ops.npr_anatomy.label_visibility(label="liver") == {"FINISHED"}
    assert st.obj.npr_anatomy.look.labels.hidden == "liver"
    assert (
        "hidden"
        in scan_object.label_grid_meta(
            st.obj.data, props.read_look(st.obj), st.obj.data and scan_object.scan_meta(st.obj), st.obj.name
        )["label_layout"]
    )
    assert bpy.ops.npr_anatomy.label_visibility(label="liver") == {"FINISHED"}
    assert st.obj.npr_anatomy.look.labels.hidden == ""
    names = scan_object.scan_info(st.obj).label_names
    assert label_panel.level_of(st.obj.npr_anatomy.look.levels, names, 31) == 1
    assert bpy.ops.npr_anatomy.label_level(label="vertebrae_L1", index=0) == {"FINISHED"}
    levels = st.obj.npr_anatomy.look.levels
    assert label_panel.level_of(levels, names, 31) == 0 and label_panel.level_of(levels, names, 30) == 1
    assert "-vertebrae_L1" in levels[1].labels, "the pattern keeps the others"
    assert not props.error(st.obj)
    from support import layout_check

    from npr_anatomy_addon.ui import panels

    lay = layout_check.draw(label_panel.NPR_ANATOMY_PT_labels, bpy.context)
    assert {"hidden", "ghosting", "colour"} <= lay.props_drawn() and not lay.untold()
    assert {"liver", "spleen", "vertebrae_L1"} <= set(lay.texts()), "every label is listed"
    assert "liver: none" in lay.texts(), "with its level and that level's style"
    st.obj.npr_anatomy.active_level = 0
    drawn = layout_check.draw(panels.NPR_ANATOMY_PT_levels, bpy.context).props_drawn()
    assert {"labels", "own_colour", "colour", "opacity"} <= drawn and "min_density" not in drawn


def test_a_config_names_its_labels_and_keeps_them_relative(tmp_path):
    from npr_anatomy_addon.look import config_files as config
    from npr_anatomy_addon.look.illustration import Illustration

    seg = str(tmp_path / "example_seg.nii.gz")  # beside the look file: written relative to it
    shutil.copy(SEG, seg)
    ill = Illustration(CT, ImportSettings(), label_look().validate(), labels=seg)
    path = config.save(ill, tmp_path / "abdomen.toml")
    text = open(path, encoding="utf-8").read()
    assert 'labels = "example_seg.nii.gz"' in text and 'labels = "vertebrae_*"' in text
    back = config.load(path)
    assert back.labels == seg and back.look.levels[0].labels == "liver"
    data = json.loads(json.dumps(back.look.to_dict()))
    assert Look.from_dict(data).levels[1].hatching.spacing == 8.0


def test_the_command_line_renders_a_label_look_in_eevee_with_a_layer_per_level(tmp_path, capsys):
    """``render --scan CT --labels SEG`` in EEVEE (headless, DRAFT, 64²: software GL is slow): the liver in
    the focus colour, and the EXR has a layer per level whose liver layer holds the liver.

    The colour's tolerance is the converged picture's: the liver's label edge is soft (its colour blends
    into the tissue's pale one over a voxel or two), and the finer a render samples depth, the fewer of the
    liver's pixels it draws in the pure focus green. This scene at 96² (docs/user/eevee.md): Cycles DRAFT
    87% of the liver layer's pixels, FINAL 77% (steps of 1.25 and 1 voxel skip part of the edge), Cycles at
    half a voxel's step (converged) 61%, EEVEE DRAFT 60%."""
    from npr_anatomy_addon.__main__ import main
    from npr_anatomy_addon.look import config_files as config
    from npr_anatomy_addon.look.illustration import Illustration
    from npr_anatomy_addon.outputs import exr_layers

    look_file = tmp_path / "look.toml"
    config.save(Illustration("", ImportSettings(), label_look(skin=0.0).validate()), look_file)
    out = tmp_path / "abdomen.png"
    args = [
        "render",
        str(look_file),
        "--scan",
        CT,
        "--labels",
        SEG,
        "--size",
        "64x64",
        "--quality",
        "DRAFT",
        "--engine",
        "EEVEE",
        "--exr",
        "--output",
        str(out),
        "--cache-dir",
        str(tmp_path / "c"),
    ]
    assert main(args) == 0, capsys.readouterr().err
    px = np.asarray(Image.open(out).convert("RGBA")).astype(int)
    green = (px[..., 1] - np.maximum(px[..., 0], px[..., 2])) > 40
    layers, _ = exr_layers.read_multilayer_exr(str(tmp_path / "abdomen.exr"))
    assert {"level_liver", "level_vertebrae", "level_bone", "level_skin"} <= set(layers)
    liver = layers["level_liver"][..., 3] > 0.5
    assert liver.sum() > 50 and green[liver].mean() > 0.5, f"the liver in its colour: {green[liver].mean():.0%}"
    near = layers["level_liver"][..., 3] >= 0.02
    near = near | np.roll(near, 1, 0) | np.roll(near, -1, 0) | np.roll(near, 1, 1) | np.roll(near, -1, 1)
    stray = green & ~near  # within a pixel: EEVEE's froxels blur edges differently in the two renders
    assert stray.sum() <= 0.02 * green.sum(), f"and nowhere else ({stray.sum()} of {green.sum()} green pixels)"
    from npr_anatomy_addon.core.png_metadata import CONFIG_KEY, read_text

    note = read_text(str(out))[CONFIG_KEY]
    assert 'labels = "example_seg.nii.gz"' in note and str(tmp_path) not in note, "file names, no folders"
    assert main(args[:4] + ["--labels", "a", "--labels", "b"] + args[6:]) == 1
    assert "each --labels belongs to the --scan" in capsys.readouterr().err


def test_a_batch_plan_renders_each_scan_with_its_own_segmentation(tmp_path):
    """``labels = "{dir}/../segs/{stem}_seg.nii.gz"`` finds each scan's label map; the content key covers it, so an
    edited segmentation renders again; a worker renders the label look."""
    from npr_anatomy_addon.batch import plan as batch_plan
    from npr_anatomy_addon.batch import session as batch_session
    from npr_anatomy_addon.look import config_files as config
    from npr_anatomy_addon.look.illustration import Illustration

    scans = tmp_path / "scans"
    scans.mkdir()
    shutil.copy(CT, scans / "abdomen.nii.gz")
    segs = tmp_path / "segs"
    segs.mkdir()
    shutil.copy(SEG, segs / "abdomen_seg.nii.gz")
    shutil.copy(NAMES, segs / "abdomen_seg_labels.json")
    look_file = tmp_path / "liver.toml"
    look = label_look(skin=0.0).validate()
    config.save(Illustration("", ImportSettings(), look), look_file)
    plan_file = tmp_path / "plan.toml"
    plan_file.write_text(
        "\n".join(
            [
                'scans = ["scans/*.nii.gz"]',
                'looks = ["liver.toml"]',
                'labels = "{dir}/../segs/{stem}_seg.nii.gz"',
                "size = [64, 64]",
                'quality = "DRAFT"',
                "[[jobs]]",
                'scan = "scans/abdomen.nii.gz"',
                'labels = "nowhere/{stem}.nii.gz"',
                'view = "LEFT"',
            ]
        )
        + "\n"
    )
    plan = batch_plan.load_plan(str(plan_file))
    assert [j.labels for j in plan.jobs] == [str(segs / "abdomen_seg.nii.gz"), str(tmp_path / "nowhere/abdomen.nii.gz")]
    job = plan.jobs[0]
    ill = batch_plan.illustration(job, plan.overrides())
    key = batch_plan.content_key(job, ill)
    seg_img = sitk.ReadImage(str(segs / "abdomen_seg.nii.gz"))
    seg_img[0, 0, 0] = 7  # an edited segmentation
    sitk.WriteImage(seg_img, str(segs / "abdomen_seg.nii.gz"))
    batch_plan._digests.clear()
    assert batch_plan.content_key(job, ill) != key, "the label map's bytes are in the key"
    result = batch_session.render_job(job, plan.overrides(), str(tmp_path / "cache"))
    assert result["status"] == "done", result["error"]
    failed = batch_session.render_job(plan.jobs[1], plan.overrides(), str(tmp_path / "cache"))
    assert failed["status"] == "failed" and "nowhere" in failed["error"]
    with pytest.raises(LookError, match="knows {dir} and {stem} only"):
        batch_plan._labels_for("{scan}_seg.nii.gz", str(scans / "abdomen.nii.gz"), str(tmp_path), "labels")


def test_the_import_dialog_takes_a_label_map_and_re_imports_keep_it(addon, cache_dir, monkeypatch, tmp_path):
    monkeypatch.setattr("npr_anatomy_addon.ui.prefs.cache_dir_for", lambda context: cache_dir)
    seg = SEG
    assert bpy.ops.npr_anatomy.import_scan(filepath=CT, label_map=seg) == {"FINISHED"}
    obj = bpy.context.active_object
    assert scan_object.scan_info(obj).label_names[5] == "liver"
    assert bpy.ops.npr_anatomy.reimport_scan("EXEC_DEFAULT", smoothing=2.0) == {"FINISHED"}
    obj = bpy.context.active_object
    meta = scan_object.scan_meta(obj)
    assert meta["settings"]["smoothing"] == 2.0 and meta["labels"]["path"] == seg, "the label map stays"
    obj.npr_anatomy.look.levels[0].labels = "liver"  # the panel makes the bone level a label level
    assert not props.error(obj) and any(g.name.startswith("labels_") for g in obj.data.grids)
    before = len(bpy.data.objects)
    with pytest.raises(RuntimeError, match="none.nii.gz: file not found"):
        bpy.ops.npr_anatomy.import_scan(filepath=CT, label_map=str(tmp_path / "none.nii.gz"))
    assert len(bpy.data.objects) == before, "nothing added"


def test_a_slicer_seg_nrrd_brings_its_names_and_colours(tmp_path, capsys):
    """A 3D Slicer labelmap ``.seg.nrrd`` (its segment names, values and colours in the header): a level
    with *Colour from segmentation* draws the liver in the segment's colour."""
    from npr_anatomy_addon.__main__ import main
    from npr_anatomy_addon.look import config_files as config
    from npr_anatomy_addon.look.illustration import Illustration

    seg = sitk.ReadImage(SEG)
    for k, (name, value, rgb) in enumerate((("Liver", 5, "0.1 0.8 0.2"), ("Spleen", 1, "0.9 0.5 0.1"))):
        seg.SetMetaData(f"Segment{k}_Name", name)
        seg.SetMetaData(f"Segment{k}_LabelValue", str(value))
        seg.SetMetaData(f"Segment{k}_Color", rgb)
    path = tmp_path / "abdomen.seg.nrrd"
    sitk.WriteImage(seg, str(path))
    lm = read_label_map(path, sitk.ReadImage(CT), CT)
    assert lm.names[5] == "Liver" and lm.names[1] == "Spleen" and lm.names[2] == "label 2"
    assert lm.colours == {5: (0.1, 0.8, 0.2), 1: (0.9, 0.5, 0.1)}
    look = Look.from_dict(
        {
            "levels": [
                {
                    "name": "liver",
                    "labels": "liver",
                    "label_colour": True,
                    "opacity": 1.0,
                    "shading": "NONE",
                    "contours": {"enabled": False},
                }
            ],
            "transfer_function": {"skin": {"opacity": 0.0}},
        }
    )
    look_file = tmp_path / "look.toml"
    config.save(Illustration("", ImportSettings(), look), look_file)
    out = tmp_path / "seg.png"
    assert (
        main(
            [
                "render",
                str(look_file),
                "--scan",
                CT,
                "--labels",
                str(path),
                "--size",
                "96x96",
                "--quality",
                "DRAFT",
                "--output",
                str(out),
                "--cache-dir",
                str(tmp_path / "c"),
            ]
        )
        == 0
    ), capsys.readouterr().err
    px = np.asarray(Image.open(out).convert("RGB")).astype(int)
    green = (px[..., 1] - np.maximum(px[..., 0], px[..., 2])) > 60
    assert green.sum() > 150, "the liver in the segment's green"


def test_the_shipped_label_look_applies_to_a_totalsegmentator_segmentation(tmp_path, capsys):
    """``sample_configs/ct_labels_liver_focus.toml`` names TotalSegmentator's labels: rendered with the
    abdomen and its segmentation it draws the liver in its own colour, on the patient's right."""
    from support.paths import ROOT

    from npr_anatomy_addon.__main__ import main

    look = os.path.join(ROOT, "sample_configs", "ct_labels_liver_focus.toml")
    out = tmp_path / "liver.png"
    assert (
        main(
            [
                "render",
                look,
                "--scan",
                CT,
                "--labels",
                SEG,
                "--size",
                "96x96",
                "--quality",
                "DRAFT",
                "--output",
                str(out),
                "--cache-dir",
                str(tmp_path / "c"),
            ]
        )
        == 0
    ), capsys.readouterr().err
    px = np.asarray(Image.open(out).convert("RGB")).astype(int)
    red = (px[..., 0] - np.maximum(px[..., 1], px[..., 2])) > 50
    ys, xs = np.nonzero(red)
    assert red.sum() > 100 and xs.mean() < 48 and ys.mean() < 48, "the liver, upper image left"


def test_line_art_of_a_label_level_has_a_sub_layer_per_label_where_it_is_drawn(abdomen, tmp_path):
    """A level of three organs: its SVG layer holds one sub-layer per organ (named by the segmentation),
    each filled where that organ shows alone in the raster (the label seen at each pixel's depth)."""
    import io
    import xml.etree.ElementTree as ET

    import cairosvg

    from npr_anatomy_addon.look.illustration import Illustration, Output
    from npr_anatomy_addon.outputs import line_art

    ink = "{http://www.inkscape.org/namespaces/inkscape}"
    look = Look.from_dict(
        {
            "levels": [
                {
                    "name": "organs",
                    "labels": "liver | spleen | kidney_*",
                    "own_colour": True,
                    "colour": [0.7, 0.3, 0.25],
                    "opacity": 1.0,
                    "shading": "PHONG",
                }
            ],
            "transfer_function": {"skin": {"opacity": 0.0}},
        }
    ).validate()
    st = Stage(abdomen, tmp_path, look)
    st.render(look)
    ill = Illustration("", look=look, output=Output(size=[128, 128], svg=True))
    svg = line_art.export_svg(st.scene, st.obj, ill, str(tmp_path / "organs.svg"))
    root = ET.parse(svg).getroot()
    organs = next(g for g in root if g.get(ink + "label") == "organs")
    subs = {g.get(ink + "label"): g for g in organs if g.get(ink + "groupmode") == "layer"}
    assert {"liver", "spleen"} <= set(subs) and any(n.startswith("kidney") for n in subs), sorted(subs)
    for name in ("liver", "spleen"):
        keep = ET.fromstring(ET.tostring(root))
        for other in [g for g in keep if g.get(ink + "label") not in (None, "organs")]:
            keep.remove(other)  # the skin level's layer (the skeleton, here) too
        layer = next(g for g in keep if g.get(ink + "label") == "organs")
        for child in [c for c in layer if c.get(ink + "label") != name]:  # the organ's sub-layer alone
            layer.remove(child)
        drawn = np.asarray(Image.open(io.BytesIO(cairosvg.svg2png(bytestring=ET.tostring(keep)))).convert("RGBA"))
        drawn = drawn[..., 3] > 128
        alone = st.render(only(look, name))[..., 3] > 128
        iou = (drawn & alone).sum() / max(1, (drawn | alone).sum())
        assert iou > 0.6, (name, iou)
