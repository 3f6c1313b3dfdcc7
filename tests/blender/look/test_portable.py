# SPDX-License-Identifier: GPL-3.0-or-later
"""Any scan, any look: one look file renders the same anatomy the same way whatever axes its file
uses; the first render in a scene with other objects shows the scan; the user's device is kept."""

from __future__ import annotations

import os

import bpy
import numpy as np
import pytest
import SimpleITK as sitk
from PIL import Image
from support.paths import HEAD_SMALL, ROOT

from npr_anatomy_addon.__main__ import main
from npr_anatomy_addon.core.png_metadata import CONFIG_KEY
from npr_anatomy_addon.render import engine as render
from npr_anatomy_addon.ui import props

LOOK = os.path.join(ROOT, "sample_configs", "two_tone_head.toml")


def _oblique(img: sitk.Image, degrees: float) -> sitk.Image:
    """The same anatomy on a grid turned by ``degrees`` about the body axis and 10 degrees about
    left-right: the file's direction matrix is oblique, the patient-space content is the image's."""
    rot = sitk.Euler3DTransform()
    rot.SetRotation(np.radians(10.0), 0.0, np.radians(degrees))
    direction = np.array(rot.GetMatrix()).reshape(3, 3) @ np.array(img.GetDirection()).reshape(3, 3)
    lo_hi = [
        img.TransformContinuousIndexToPhysicalPoint([c * (s - 1) for c, s in zip(corner, img.GetSize())])
        for corner in np.ndindex(2, 2, 2)
    ]
    spacing = np.array(img.GetSpacing())
    pts = np.array(lo_hi) @ direction  # physical corners in the new index axes (x spacing)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    size = [int(np.ceil((h - low) / s)) + 1 for low, h, s in zip(lo, hi, spacing)]
    ref = sitk.Image(size, img.GetPixelID())
    ref.SetSpacing(tuple(spacing))
    ref.SetDirection(tuple(direction.ravel()))
    ref.SetOrigin(tuple(direction @ lo))
    return sitk.Resample(img, ref, sitk.Transform(), sitk.sitkLinear, float(np.min(sitk.GetArrayViewFromImage(img))))


def _mark(img: sitk.Image) -> sitk.Image:
    """The head with a bone-dense block by the patient's left temple (this file's index x runs to
    the left and z downwards), so a mirrored picture of the nearly symmetric head is told apart."""
    arr = sitk.GetArrayFromImage(img)
    arr[18:26, 26:36, 50:58] = np.percentile(arr, 98.0)  # bone, inside the intensity window
    marked = sitk.GetImageFromArray(arr)
    marked.CopyInformation(img)
    return marked


@pytest.fixture(scope="module")
def variants(tmp_path_factory):
    """The bundled small head (its file: L, P, I axes) as files with plain LPS, RAS, RPS and oblique
    direction matrices, each with the marker and without; all hold the same anatomy in patient space.
    name -> (marked file, unmarked file)."""
    d = tmp_path_factory.mktemp("variants")
    plain = sitk.ReadImage(HEAD_SMALL)
    files = {}
    for name in ("file", "LPS", "RAS", "RPS", "oblique"):
        pair = []
        for tag, img in (("marked", _mark(plain)), ("plain", plain)):
            if name == "oblique":
                img, ext = _oblique(img, 25.0), "nrrd"
            elif name != "file":
                img, ext = sitk.DICOMOrient(img, name), "nii.gz"  # exact: axes permuted and flipped
            else:
                ext = "mha"
            path = str(d / f"head_{name}_{tag}.{ext}")
            sitk.WriteImage(img, path)
            pair.append(path)
        files[name] = tuple(pair)
    return files


def _box_framed_look(tmp_path) -> str:
    """The shipped look with the scan's box framed (`[camera] fill = 0`): framed on what it shows, the
    marked and the unmarked files would be framed apart (the marker is visible), and the marker's place
    in the picture, which these tests compare, would move with the frame."""
    path = tmp_path / "two_tone_head_box.toml"
    if not path.exists():
        with open(LOOK) as f:
            path.write_text(f.read() + "\n[camera]\nfill = 0.0\n")
    return str(path)


def _render(tmp_path, scan, name, *extra):
    out = tmp_path / f"{name}.png"
    assert (
        main(
            [
                "render",
                _box_framed_look(tmp_path),
                "--scan",
                scan,
                "--size",
                "72x72",
                "--quality",
                "DRAFT",
                "--output",
                str(out),
                "--cache-dir",
                str(tmp_path / "cache"),
                *extra,
            ]
        )
        == 0
    )
    return np.asarray(Image.open(out)).astype(np.float64) / 255.0


def test_files_declare_their_axes(variants):
    codes = {name: sitk.ReadImage(pair[0]).GetDirection() for name, pair in variants.items()}
    assert codes["LPS"] == (1, 0, 0, 0, 1, 0, 0, 0, 1) and codes["file"] == (1, 0, 0, 0, 1, 0, 0, 0, -1)
    assert sitk.ReadImage(HEAD_SMALL).GetDirection() == codes["file"]  # the bundled file says L, P, I
    assert codes["RAS"] == (-1, 0, 0, 0, -1, 0, 0, 0, 1) and codes["RPS"] == (-1, 0, 0, 0, 1, 0, 0, 0, 1)
    assert min(abs(v) for v in codes["oblique"] if abs(v) > 1e-6) < 0.95


def _difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(silhouette IoU, mean difference of the 5x5-averaged premultiplied images): a picture-level
    comparison. Two renders of one anatomy from differently ordered voxel grids differ pixel by
    pixel in their sampling noise (DRAFT), not in what they show."""

    def pre(x):
        rgba = np.concatenate([x[..., :3] * x[..., 3:], x[..., 3:]], axis=-1)
        k = 5
        pad = np.pad(rgba, ((k // 2, k // 2), (k // 2, k // 2), (0, 0)), mode="edge")
        return sum(pad[i : i + x.shape[0], j : j + x.shape[1]] for i in range(k) for j in range(k)) / k**2

    sa, sb = a[..., 3] > 0.5, b[..., 3] > 0.5
    return float((sa & sb).sum() / (sa | sb).sum()), float(np.abs(pre(a) - pre(b)).mean())


def _marker(img: np.ndarray, unmarked: np.ndarray) -> np.ndarray:
    """(row, column) centroid of where the picture shows the marker block."""

    def pre(x):  # premultiplied: faint pixels' colours (noisy once denoised) count as faintly as they show
        return np.concatenate([x[..., :3] * x[..., 3:], x[..., 3:]], axis=-1)

    ys, xs = np.nonzero(np.abs(pre(img) - pre(unmarked)).sum(-1) > 0.6)
    return np.array([ys.mean(), xs.mean()])


def test_one_look_gives_the_same_picture_whatever_the_file_axes(variants, tmp_path):
    """A shipped look with --scan on files with identity (LPS), flipped (RAS, RPS), L/P/I and
    oblique direction matrices: the same picture as the same anatomy on plain LPS axes, and the
    marker by the patient's left temple where the LPS file shows it."""
    ref = _render(tmp_path, variants["LPS"][0], "LPS")
    plain = _render(tmp_path, variants["LPS"][1], "LPS_plain")
    where = _marker(ref, plain)
    # seen from the front, the patient's left is on the image's right; the temple is in the upper half
    assert where[1] > 36 + 8 and where[0] < 36, where
    rows = np.nonzero(ref[..., 3].max(axis=1) > 0.5)[0]
    assert rows[0] < 72 - rows[-1] + 8  # the top of the skull at the top
    assert np.linalg.norm(_marker(ref[:, ::-1], plain) - where) > 10  # a mirror image would be caught
    for name in ("file", "RAS", "RPS", "oblique"):
        img = _render(tmp_path, variants[name][0], name)
        img_plain = _render(tmp_path, variants[name][1], name + "_plain")
        iou, diff = _difference(img, ref)
        # the oblique file was resampled (linear interpolation blurs the thin skin shell a little)
        least, most = (0.88, 0.03) if name == "oblique" else (0.93, 0.015)
        assert iou >= least and diff <= most, (name, iou, diff)
        assert np.linalg.norm(_marker(img, img_plain) - where) <= 3.0, (name, _marker(img, img_plain), where)


def test_an_override_that_contradicts_the_file_warns(variants, tmp_path, capsys):
    assert main(["import", variants["RAS"][0], "--orientation", "LPI", "--cache-dir", str(tmp_path / "c")]) == 0
    err = capsys.readouterr().err
    assert "orientation override LPI replaces the file's own axes (RAS)" in err
    assert main(["import", HEAD_SMALL, "--orientation", "LPI", "--cache-dir", str(tmp_path / "c")]) == 0
    assert "override" not in capsys.readouterr().err  # the file says LPI itself: no warning


def test_command_line_engine_and_quality_are_recorded(tmp_path):
    _render(tmp_path, HEAD_SMALL, "eevee", "--engine", "EEVEE")
    note = Image.open(tmp_path / "eevee.png").text[CONFIG_KEY]
    assert 'engine = "EEVEE"' in note and 'quality = "DRAFT"' in note


def test_first_render_in_a_scene_with_a_cube_camera_and_gpu_setting(addon, cache_dir, monkeypatch, tmp_path):
    """As Blender's startup file: a 2 m cube at the origin and a camera. Import makes and activates
    its own framing camera (the user's stays); Render Illustration shows the scan, not the cube, and
    leaves the cube as it was; the user's Cycles device is kept."""
    monkeypatch.setattr("npr_anatomy_addon.ui.prefs.cache_dir_for", lambda context: cache_dir)
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_cube_add(size=2.0)
    cube = bpy.context.active_object
    user_cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    sc.collection.objects.link(user_cam)
    sc.camera = user_cam
    sc.cycles.device = "GPU"
    assert bpy.ops.npr_anatomy.import_scan(filepath=HEAD_SMALL) == {"FINISHED"}
    scan = bpy.context.active_object
    assert sc.camera.name == "NPR Anatomy Camera" and "Camera" in bpy.data.objects
    assert sc.cycles.device == "GPU"
    sc.cycles.device = "CPU"  # no GPU on this machine to render with
    p = scan.npr_anatomy
    p.look.render.quality = "DRAFT"
    p.output.size = (48, 48)
    p.output_path = str(tmp_path / "with_cube.png")
    assert bpy.ops.npr_anatomy.render_illustration() == {"FINISHED"}
    assert not cube.hide_render
    bpy.data.objects.remove(cube)
    p.output_path = str(tmp_path / "alone.png")
    assert bpy.ops.npr_anatomy.render_illustration() == {"FINISHED"}
    a = np.asarray(Image.open(tmp_path / "with_cube.png")).astype(int)
    b = np.asarray(Image.open(tmp_path / "alone.png")).astype(int)
    assert b[..., 3].mean() > 20 and np.abs(a - b).max() <= 2


def test_isolate_and_frame(addon, cache_dir, monkeypatch):
    monkeypatch.setattr("npr_anatomy_addon.ui.prefs.cache_dir_for", lambda context: cache_dir)
    bpy.ops.mesh.primitive_cube_add(size=2.0)
    cube = bpy.context.active_object
    assert bpy.ops.npr_anatomy.import_scan(filepath=HEAD_SMALL) == {"FINISHED"}
    assert bpy.ops.npr_anatomy.isolate_scan() == {"FINISHED"}
    assert not cube.visible_get() and bpy.context.active_object.visible_get()
    assert bpy.ops.npr_anatomy.isolate_scan() == {"FINISHED"}
    assert cube.visible_get()
    bpy.context.scene.camera = None
    assert bpy.ops.npr_anatomy.frame_scan() == {"FINISHED"}
    assert bpy.context.scene.camera.name == "NPR Anatomy Camera"
    assert props.error(bpy.context.active_object) == ""


def test_gpu_device_without_a_gpu_is_a_clear_error(fresh):
    from npr_anatomy_addon.core.errors import NprAnatomyError

    with pytest.raises(NprAnatomyError, match="no GPU"):
        render.use_device(bpy.context.scene, "GPU")


def test_scale_bar_is_real_millimetres_and_the_marker_points_the_right_way(fresh, tmp_path):
    """The phantom's two spheres sit 62 mm apart: their distance in the picture is 62 mm of the
    bar's scale; seen from the front, the patient's left points right and superior up."""
    from support.phantom import BONE_CENTRE, SOFT_CENTRE, write_phantom

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.look.illustration import Illustration
    from npr_anatomy_addon.outputs import marks
    from npr_anatomy_addon.outputs import render_outputs as outputs
    from npr_anatomy_addon.scene import scan_object
    from npr_anatomy_addon.volume import pipeline

    scan = write_phantom(tmp_path / "ph.mha")
    obj = scan_object.create_scan_object(pipeline.prepare_volume(scan, ImportSettings(), str(tmp_path / "c")))
    ill = Illustration(scan)
    ill.look.render.quality = "DRAFT"
    ill.look.transfer_function.skin.opacity = 0.3
    ill.output.size = [240, 160]
    sc = bpy.context.scene
    outputs.render_outputs(sc, obj, ill, str(tmp_path / "plain.png"))
    ill.output.scale_bar = ill.output.orientation_marker = True
    outputs.render_outputs(sc, obj, ill, str(tmp_path / "marked.png"))
    planned = marks.plan(sc, obj, ill.output)
    # the spheres' centres, from the alpha-weighted centroids of the plain picture's halves
    alpha = np.asarray(Image.open(tmp_path / "plain.png")).astype(float)[..., 3]
    xs = np.arange(240)
    cl = (alpha[:, :120].sum(axis=0) * xs[:120]).sum() / alpha[:, :120].sum()
    cr = (alpha[:, 120:].sum(axis=0) * xs[120:]).sum() / alpha[:, 120:].sum()
    img = np.asarray(Image.open(tmp_path / "marked.png")).astype(float)
    alpha = img[..., 3]
    apart_mm = abs(SOFT_CENTRE[2] - BONE_CENTRE[2])
    assert abs((cr - cl) - apart_mm * planned.px_per_mm) <= 0.05 * apart_mm * planned.px_per_mm
    # the bar: its drawn length is its millimetres at that scale
    ink = (np.abs(img[..., :3] - 20).max(axis=-1) <= 2) & (alpha == 255)
    rows = [r for r in range(120, 160) if ink[r, :120].sum() > 10]
    assert rows, "no scale bar drawn"
    cols = np.nonzero(ink[rows[len(rows) // 2], :120])[0]
    assert abs((cols[-1] - cols[0]) - planned.bar_mm * planned.px_per_mm) <= 2.0
    assert 0.1 * 240 <= planned.bar_mm * planned.px_per_mm <= 0.4 * 240
    # the marker, seen from the front
    dx, dy, share, _ = planned.axes["L"]
    assert dx > 0.99 and share > 0.99
    assert planned.axes["S"][1] > 0.99 and planned.axes["P"][2] < 0.1 and planned.axes["P"][3] < 0
    assert marks.words(planned.axes) == ["patient's left: right", "posterior: away from you", "superior: up"]
    assert ink[100:, 170:].sum() > 20  # drawn in the bottom right corner
    assert Image.open(tmp_path / "marked.png").text[CONFIG_KEY]  # the note is still there


def test_panel_says_where_the_patient_directions_point(panel_scan):
    from support import layout_check

    from npr_anatomy_addon.ui import panels

    texts = layout_check.draw(panels.NPR_ANATOMY_PT_main, bpy.context).texts()
    assert any("patient's left: right" in t for t in texts), texts
    assert any("superior: up" in t for t in texts)


def test_a_level_placed_on_a_class_follows_each_scan(fresh, tmp_path):
    """One look, two MRIs: the focus level starts at class 3 of 4 of each scan's own histogram (not
    at one density); a CT class asked of an MRI is refused, naming the scan, and nothing is left."""
    from support.paths import shared
    from support.scene import scene_counts

    from npr_anatomy_addon.core.errors import LookError
    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.look.model import Look
    from npr_anatomy_addon.scene import scan_object
    from npr_anatomy_addon.volume import pipeline
    from shader_nodes.handle import NprMaterial

    look = Look.from_dict({"levels": [{"name": "bone", "at": "class 3 of 4"}]})
    for path in (shared("mri_head", "MR.nii.gz"), shared("mri_brain", "T2.nii.gz")):
        prepared = pipeline.prepare_volume(path, ImportSettings(), str(tmp_path / "c"))
        obj = scan_object.create_scan_object(prepared, look=look)
        start = prepared.meta["classes"]["density"][1]
        w = NprMaterial(obj.data.materials[0]).weight(0)
        assert w.inputs["From Min"].default_value == pytest.approx(start - look.level_blend / 2, abs=1e-6)
        assert abs(start - Look().levels[0].min_density) > 0.05  # not the look's fixed density
    before = scene_counts()
    ct_look = Look.from_dict({"levels": [{"name": "bone", "at": "bone"}]})
    with pytest.raises(LookError, match=r"MR: the look does not fit this scan: 'bone' is a CT class"):
        scan_object.create_scan_object(prepared_mri(tmp_path), look=ct_look)
    assert scene_counts() == before


def prepared_mri(tmp_path):
    from support.paths import shared

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.volume import pipeline

    return pipeline.prepare_volume(shared("mri_head", "MR.nii.gz"), ImportSettings(), str(tmp_path / "c"))


def test_a_look_made_for_mri_applies_to_a_scan_of_unknown_kind_with_a_note(tmp_path, capsys):
    """A look marked for MRI on a scan whose file does not say what it is: applied, with one line saying so;
    refused with one line naming the scan when the scan is said to be another kind (--modality), silent when
    it is said to be an MRI."""
    look = tmp_path / "mri.toml"
    look.write_text('[look]\nmodality = "MRI"\n')
    args = [
        "render",
        str(look),
        "--scan",
        HEAD_SMALL,
        "--size",
        "32x32",
        "--quality",
        "DRAFT",
        "--output",
        str(tmp_path / "m.png"),
        "--cache-dir",
        str(tmp_path / "c"),
    ]
    assert main(args) == 0
    assert (
        "note: " + HEAD_SMALL + ": the look is made for MRI scans and this scan's kind is not known"
        in capsys.readouterr().err
    )
    os.remove(tmp_path / "m.png")
    assert main(args + ["--modality", "CT"]) == 1
    assert "headsq: the look is made for MRI scans, this one is CT" in capsys.readouterr().err
    assert not (tmp_path / "m.png").exists()
    assert main(args + ["--modality", "MRI_T1"]) == 0
    assert "note:" not in capsys.readouterr().err
    assert 'modality = "MRI_T1"' in Image.open(tmp_path / "m.png").text[CONFIG_KEY]
