# SPDX-License-Identifier: GPL-3.0-or-later
"""A generated corpus of bad input: damaged and lying scans in every format, DICOM folders with holes,
hostile configs and output paths. Nothing is stored: every case is built from a small synthetic volume
by the functions here (``python tests/bad_corpus.py FOLDER`` writes them all for a look).

A case is ``Case(name, build, words, kind)``: ``build(folder)`` makes the files and returns the command-
line arguments after the command (``kind`` "scan": ``import``; "render": ``render``); ``words`` must all
be in the one error line. ``words=None`` marks input that must be *accepted* (a wrong refusal before),
``warns`` the words of the warning such input must give (one ``warning:`` line naming the file).
"""

from __future__ import annotations

import bz2
import gzip
import os
import struct
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import SimpleITK as sitk

SIZE = (16, 16, 12)  # x, y, z


@dataclass
class Case:
    name: str
    build: Callable
    words: tuple | None
    kind: str = "scan"
    expect_name: bool = True  # the message names the file it was given
    warns: tuple = ()  # accepted input (words None): the words of the one warning line it gives


def volume(dtype=np.int16) -> sitk.Image:
    """A sphere of dense tissue in air, -1000..1000 (Hounsfield-like), 16x16x12 voxels."""
    z, y, x = np.mgrid[: SIZE[2], : SIZE[1], : SIZE[0]]
    r = np.sqrt((x - 7.5) ** 2 + (y - 7.5) ** 2 + ((z - 5.5) * 1.3) ** 2)
    noise = np.random.default_rng(7).integers(-60, 60, r.shape)  # texture: compressed data is not tiny
    arr = (np.where(r < 5, 1000, -1000) + noise).astype(dtype)
    img = sitk.GetImageFromArray(arr)
    img.SetSpacing((1.0, 1.0, 1.5))
    return img


def _write(img: sitk.Image, path: Path, compress: bool = False) -> Path:
    sitk.WriteImage(img, str(path), useCompression=compress)
    return path


def _edit(path: Path, old: str, new: str) -> Path:
    text = path.read_text("latin-1")
    assert old in text, (old, text)
    path.write_text(text.replace(old, new, 1), "latin-1")
    return path


def _cut(path: Path, fraction: float) -> Path:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * fraction)])
    return path


def _flip_bytes(path: Path, start_fraction: float = 0.75, count: int = 16) -> Path:
    data = bytearray(path.read_bytes())
    start = int(len(data) * start_fraction)
    for i in range(start, min(len(data), start + count)):
        data[i] ^= 0x5A
    path.write_bytes(bytes(data))
    return path


# --------------------------------------------------------------------------------------------
# MetaImage
# --------------------------------------------------------------------------------------------


def mhd(folder: Path, name: str = "scan") -> Path:
    return _write(volume(), folder / f"{name}.mhd")


def mhd_edit(old: str, new: str) -> Callable:
    return lambda f: [str(_edit(mhd(f), old, new))]


def _mhd_truncated(f):
    p = mhd(f)
    with open(f / "scan.raw", "r+b") as fh:
        fh.truncate(1000)
    return [str(p)]


def _mhd_missing_data(f):
    p = mhd(f)
    os.remove(f / "scan.raw")
    return [str(p)]


def _mhd_data_is_folder(f):
    p = mhd(f)
    os.remove(f / "scan.raw")
    os.mkdir(f / "scan.raw")
    return [str(p)]


def _mhd_unicode_data(f):
    p = mhd(f)
    os.rename(f / "scan.raw", f / "dätä_µ.raw")
    text = p.read_bytes().replace(b"scan.raw", "dätä_µ.raw".encode("utf-8"))
    p.write_bytes(text)
    return [str(p)]


def _mhd_larger_data(f):
    p = mhd(f)
    data = (f / "scan.raw").read_bytes()
    (f / "scan.raw").write_bytes(data * 2)  # twice what the header needs
    return [str(p)]


def _mhd_gigabytes_over_80kb(f):
    p = mhd(f)
    (f / "scan.raw").write_bytes(bytes(80_000))
    _edit(p, "DimSize = 16 16 12", "DimSize = 4000 4000 3600")  # 115 GB of MET_SHORT
    return [str(p)]


def _mhd_slice_list(f, missing: bool = True):
    """``ElementDataFile = LIST``: one raw file per slice, named on the lines after it; one missing."""
    arr = sitk.GetArrayFromImage(volume()).astype("<i2")
    names = [f"slice_{k:02d}.raw" for k in range(arr.shape[0])]
    for k, name in enumerate(names):
        if not (missing and k == 5):
            (f / name).write_bytes(arr[k].tobytes())
    p = f / "scan.mhd"
    p.write_text(
        "ObjectType = Image\nNDims = 3\nDimSize = 16 16 12\nElementSpacing = 1 1 1.5\n"
        "ElementType = MET_SHORT\nElementByteOrderMSB = False\nElementDataFile = LIST 2D\n" + "\n".join(names) + "\n"
    )
    return [str(p)]


def _mhd_binary(f):
    p = f / "scan.mhd"
    p.write_bytes(bytes(range(256)) * 8)
    return [str(p)]


def _mha(compress: bool, damage: Callable | None = None) -> Callable:
    def build(f):
        p = _write(volume(), f / "scan.mha", compress)
        if damage:
            damage(p)
        return [str(p)]

    return build


def _mha_claims_more(f):
    p = _write(volume(), f / "scan.mha", True)
    data = p.read_bytes().replace(b"DimSize = 16 16 12", b"DimSize = 16 16 48", 1)
    p.write_bytes(data)
    return [str(p)]


def _mha_image(img: sitk.Image, name: str = "scan.mha") -> Callable:
    return lambda f: [str(_write(img, f / name))]


def _vector_image():
    v = volume()
    return sitk.Compose(v, v, v)


def _float_image(scale: float, dtype) -> sitk.Image:
    base = sitk.GetArrayFromImage(volume()).astype(np.float64) / 1000.0  # -1 .. 1
    img = sitk.GetImageFromArray((base * scale).astype(dtype))
    img.SetSpacing((1.0, 1.0, 1.5))
    return img


def _nan_image():
    arr = np.full(SIZE[::-1], np.nan, np.float32)
    return sitk.GetImageFromArray(arr)


def _thin(n: int) -> sitk.Image:
    return volume()[:, :, :n]


def _named_dcm(f):
    p = _write(volume(), f / "scan.mha")
    os.rename(p, f / "scan.dcm")
    return [str(f / "scan.dcm")]


# --------------------------------------------------------------------------------------------
# NRRD (attached and detached, every encoding)
# --------------------------------------------------------------------------------------------

NRRD_HEAD = "NRRD0004\ntype: short\ndimension: 3\nsizes: 16 16 12\nspacings: 1 1 1.5\nencoding: {enc}\nendian: little\n"


def _raw_bytes() -> bytes:
    return sitk.GetArrayFromImage(volume()).astype("<i2").tobytes()


def _nrrd(enc: str, payload: Callable, header_extra: str = "", head: str = NRRD_HEAD) -> Callable:
    def build(f):
        p = f / "scan.nrrd"
        p.write_bytes((head.format(enc=enc) + header_extra + "\n").encode() + payload(_raw_bytes()))
        return [str(p)]

    return build


def _nhdr(data: Callable | None, header_extra: str = "") -> Callable:
    def build(f):
        p = f / "scan.nhdr"
        p.write_text(NRRD_HEAD.format(enc="raw") + "data file: scan.raw\n" + header_extra)
        if data is not None:
            (f / "scan.raw").write_bytes(data(_raw_bytes()))
        return [str(p)]

    return build


def _nrrd_compressed(f):
    return [str(_write(volume(), f / "scan.nrrd", True))]


def _ascii_values(raw: bytes) -> bytes:
    values = np.frombuffer(raw, "<i2")
    return " ".join(map(str, values[: len(values) // 2])).encode()


# --------------------------------------------------------------------------------------------
# NIfTI
# --------------------------------------------------------------------------------------------


def _nii(f, name="scan.nii") -> Path:
    return _write(volume(), f / name)


def _nii_header(edit: Callable, gz: bool = True, keep_data: bool = True) -> Callable:
    """A NIfTI-1 file whose 348-byte header ``edit`` changes (dim, pixdim...), gzipped or not."""

    def build(f):
        raw = bytearray(_nii(f).read_bytes())
        os.remove(f / "scan.nii")
        edit(raw)
        data = bytes(raw) if keep_data else bytes(raw[:352])
        p = f / ("scan.nii.gz" if gz else "scan.nii")
        p.write_bytes(gzip.compress(data) if gz else data)
        return [str(p)]

    return build


def _dims(*dims: int) -> Callable:
    def edit(raw):
        struct.pack_into("<8h", raw, 40, len(dims), *dims, *([1] * (7 - len(dims))))

    return edit


def _pixdim(i: int, value: float) -> Callable:
    def edit(raw):
        struct.pack_into("<f", raw, 76 + 4 * i, value)

    return edit


def _pixdim_only(i: int, value: float) -> Callable:
    """pixdim[i] = value in a header whose qform and sform are off (so pixdim is the spacing)."""

    def edit(raw):
        struct.pack_into("<f", raw, 76 + 4 * i, value)
        struct.pack_into("<hh", raw, 252, 0, 0)

    return edit


def _nii_gz(damage: Callable) -> Callable:
    def build(f):
        p = _write(volume(), f / "scan.nii.gz")
        damage(p)
        return [str(p)]

    return build


# --------------------------------------------------------------------------------------------
# DICOM folders (a synthetic CT series, 8 slices of 16x16)
# --------------------------------------------------------------------------------------------


def dicom_series(
    folder: Path, n: int = 8, z: Callable = lambda i: 2.0 * i, iop: Callable = lambda i: "1\\0\\0\\0\\1\\0"
) -> Path:
    folder.mkdir(exist_ok=True)
    vol = sitk.Cast(sitk.Tile([volume()[:, :, :1]] * max(n, 1), (1, 1, max(n, 1))), sitk.sitkInt16)
    uid = "1.2.826.0.1.3680043.2.1125.77"
    for i in range(n):
        sl = vol[:, :, i]
        tags = {
            "0008|0060": "CT",
            "0020|000d": uid,
            "0020|000e": uid + ".1",
            "0020|0013": str(i + 1),
            "0020|0032": f"0\\0\\{z(i)}",
            "0020|0037": iop(i),
            "0008|0016": "1.2.840.10008.5.1.4.1.1.2",
            "0008|0018": f"{uid}.1.{i + 1}",
            "0028|0030": "1\\1",
            "0018|0050": "2",
        }
        for k, v in tags.items():
            sl.SetMetaData(k, v)
        w = sitk.ImageFileWriter()
        w.KeepOriginalImageUIDOn()
        w.SetFileName(str(folder / f"slice{i:03d}.dcm"))
        w.Execute(sl)
    return folder


def _dicom(damage: Callable | None = None, **kw) -> Callable:
    def build(f):
        d = dicom_series(f / "series", **kw)
        if damage:
            damage(d)
        return [str(d)]

    return build


def _dicom_truncate_one(d):
    _cut(d / "slice004.dcm", 0.4)


def _dicom_copy_one(d):
    (d / "copy_of_slice3").write_bytes((d / "slice003.dcm").read_bytes())


# --------------------------------------------------------------------------------------------
# Paths that are not files
# --------------------------------------------------------------------------------------------


def _missing(f):
    return [str(f / "nothing.mha")]


def _broken_link(f):
    os.symlink(f / "gone.mha", f / "link.mha")
    return [str(f / "link.mha")]


def _link_loop(f):
    os.symlink(f / "b.mha", f / "a.mha")
    os.symlink(f / "a.mha", f / "b.mha")
    return [str(f / "a.mha")]


def _fifo(f):
    os.mkfifo(f / "pipe.mha")
    return [str(f / "pipe.mha")]


def _text_file(f):
    (f / "notes.txt").write_text("not a scan")
    return [str(f / "notes.txt")]


def _text_folder(f):
    (f / "folder").mkdir()
    (f / "folder" / "readme.txt").write_text("no DICOM here")
    return [str(f / "folder")]


def _empty(name: str) -> Callable:
    def build(f):
        (f / name).write_bytes(b"")
        return [str(f / name)]

    return build


def _memory_limit(f):
    return [str(_write(volume(), f / "scan.mha")), "--memory-limit", "0.0001"]


# --------------------------------------------------------------------------------------------
# Configs, looks and outputs (run through ``render``)
# --------------------------------------------------------------------------------------------


def _render(config_text: str | bytes | None, *extra: str, name: str = "look.toml") -> Callable:
    def build(f):
        scan = _write(volume(), f / "scan.mha")
        cfg = f / name
        if isinstance(config_text, bytes):
            cfg.write_bytes(config_text)
        elif config_text is not None:
            cfg.write_text(config_text)
        return [
            str(cfg),
            "--scan",
            str(scan),
            "--size",
            "16x16",
            "--output",
            str(f / "out.png"),
            *[e.format(f=f) for e in extra],
        ]

    return build


def _folder_config(f):
    (f / "look.toml").mkdir()
    return _render(None)(f)


def _texture(target: str, make: Callable | None = None) -> Callable:
    def build(f):
        if make:
            make(f)
        text = f'[[look.levels]]\nname = "bone"\nshading = "XTOON"\n[look.levels.xtoon]\ntexture = "{target}"\n'
        return _render(text)(f)

    return build


def _text_png(f):
    (f / "tone.png").write_text("this is text, not an image")


def _wide_png(f):
    from PIL import Image

    Image.new("RGB", (20000, 1)).save(f / "wide.png")


def _output_folder(f):
    args = _render("")(f)
    (f / "out.png").mkdir()
    return args


def _output_under_file(f):
    args = _render("")(f)
    (f / "afile").write_text("x")
    args[args.index("--output") + 1] = str(f / "afile" / "out.png")
    return args


TOO_MANY_POINTS = "".join(f"[[look.transfer_function.extra_points]]\ndensity = {0.05 * i:.2f}\n" for i in range(17))

CASES = [
    # MetaImage, detached data
    Case("mhd_truncated_data", _mhd_truncated, ("truncated", "scan.raw")),
    Case("mhd_missing_data", _mhd_missing_data, ("missing", "scan.raw")),
    Case("mhd_data_is_a_folder", _mhd_data_is_folder, ("not a file",)),
    Case("mhd_dimsize_lies", mhd_edit("DimSize = 16 16 12", "DimSize = 32 16 12"), ("truncated", "32x16x12")),
    Case("mhd_type_lies", mhd_edit("MET_SHORT", "MET_DOUBLE"), ("truncated", "MET_DOUBLE")),
    Case("mhd_dimsize_not_numeric", mhd_edit("DimSize = 16 16 12", "DimSize = 16 x 12"), ("DimSize", "whole numbers")),
    Case("mhd_dimsize_count", mhd_edit("DimSize = 16 16 12", "DimSize = 16 16"), ("DimSize", "3 expected")),
    Case("mhd_dimsize_zero", mhd_edit("DimSize = 16 16 12", "DimSize = 16 0 12"), ("below 1",)),
    Case(
        "mhd_dimsize_overflows_64_bits",
        mhd_edit("DimSize = 16 16 12", "DimSize = 99999999999 99999999999 99999999999"),
        ("too short for its header",),
    ),
    Case(
        "mhd_spacing_not_numeric",
        mhd_edit("ElementSpacing = 1 1 1.5", "ElementSpacing = a b c"),
        ("ElementSpacing", "not a list of numbers"),
    ),
    Case(
        "mhd_spacing_nan",
        mhd_edit("ElementSpacing = 1 1 1.5", "ElementSpacing = nan 1 1.5"),
        ("ElementSpacing", "not a finite number"),
    ),
    Case("mhd_spacing_zero", mhd_edit("ElementSpacing = 1 1 1.5", "ElementSpacing = 0 1 1.5"), ("no usable",)),
    Case("mhd_spacing_negative", mhd_edit("ElementSpacing = 1 1 1.5", "ElementSpacing = -1 1 1.5"), ("negative",)),
    Case("mhd_spacing_absurd", mhd_edit("ElementSpacing = 1 1 1.5", "ElementSpacing = 1e30 1 1.5"), ("implausible",)),
    Case(
        "mhd_sheared_direction",
        mhd_edit("TransformMatrix = 1 0 0 0 1 0 0 0 1", "TransformMatrix = 1 0 0 0.5 1 0 0 0 1"),
        ("sheared",),
    ),
    Case(
        "mhd_matrix_not_numeric",
        mhd_edit("TransformMatrix = 1 0 0 0 1 0 0 0 1", "TransformMatrix = 1 0 0 0 one 0 0 0 1"),
        ("TransformMatrix",),
    ),
    Case("mhd_offset_inf", mhd_edit("Offset = 0 0 0", "Offset = inf 0 0"), ("Offset", "finite")),
    Case("mhd_unknown_type", mhd_edit("MET_SHORT", "MET_COMPLEX"), ("ElementType",)),
    Case("mhd_no_dimsize", mhd_edit("DimSize = 16 16 12", "Dim = 16 16 12"), ("no DimSize",)),
    Case("mhd_binary", _mhd_binary, ("binary",)),
    Case("mhd_empty", _empty("scan.mhd"), ("not a valid MetaImage",)),
    Case("mhd_unicode_data_name", _mhd_unicode_data, None),
    Case("mhd_data_twice_the_header", _mhd_larger_data, None, warns=("scan.raw", "more than", "the first 6144")),
    Case("mhd_gigabytes_over_80kb", _mhd_gigabytes_over_80kb, ("scan.raw", "too short for its header", "80000")),
    Case("mhd_slice_list_missing", _mhd_slice_list, ("slice file slice_05.raw", "missing")),
    Case("mhd_slice_list_complete", lambda f: _mhd_slice_list(f, missing=False), None),
    # MetaImage, one file (compressed or not)
    Case("mha_compressed_cut", _mha(True, lambda p: _cut(p, 0.7)), ("ends early",)),
    Case("mha_compressed_corrupt", _mha(True, lambda p: _flip_bytes(p)), ("damaged",)),
    Case("mha_compressed_claims_more", _mha_claims_more, ("damaged", "needs")),
    Case("mha_raw_cut", _mha(False, lambda p: _cut(p, 0.5)), ("truncated",)),
    Case("mha_empty", _empty("scan.mha"), ("not a valid MetaImage",)),
    Case("mha_2d", _mha_image(volume()[:, :, 3]), ("2D image",)),
    Case("mha_one_slice", _mha_image(volume()[:, :, 3:4]), ("2D image",)),
    Case("mha_two_slices", _mha_image(_thin(2)), ("voxels thick", "at least 4")),
    Case("mha_three_slices", _mha_image(_thin(3)), ("voxels thick",)),
    Case("mha_4d", _mha_image(sitk.JoinSeries([volume()] * 3)), ("4D series",)),
    Case("mha_vector", _mha_image(_vector_image()), ("values per voxel",)),
    Case("mha_constant", _mha_image(sitk.Image(16, 16, 12, sitk.sitkInt16) + 5), ("same value",)),
    Case("mha_all_nan", _mha_image(_nan_image()), ("only NaN",)),
    Case(
        "mha_float32_near_max",
        _mha_image(_float_image(3e38, np.float32)),
        None,
        warns=("near the float32 limit", "window"),
    ),
    Case(
        "mha_float64_1e300",
        _mha_image(_float_image(1e300, np.float64)),
        None,
        warns=("beyond the float32 limit", "window"),
    ),
    Case("mha_memory_limit", _memory_limit, ("too large", "--memory-limit")),
    Case("dcm_named_metaimage", _named_dcm, None),
    # NRRD
    Case("nrrd_gzip_cut", _nrrd("gzip", lambda b: gzip.compress(b)[: len(gzip.compress(b)) // 2]), ("ends early",)),
    Case("nrrd_gzip_corrupt", lambda f: [str(_flip_bytes(Path(_nrrd_compressed(f)[0])))], ("damaged",)),
    Case("nrrd_gzip_short", _nrrd("gzip", lambda b: gzip.compress(b[: len(b) // 3])), ("decodes to",)),
    Case("nrrd_bzip2_cut", _nrrd("bzip2", lambda b: bz2.compress(b)[: len(bz2.compress(b)) // 2]), ("ends early",)),
    Case("nrrd_raw_cut", _nrrd("raw", lambda b: b[: len(b) // 2]), ("truncated",)),
    Case("nrrd_ascii_short", _nrrd("ascii", _ascii_values), ("decodes to", "values")),
    Case("nrrd_no_blank_line", lambda f: [str(_nrrd_no_end(f))], ("never ends",)),
    Case(
        "nrrd_sizes_not_numeric",
        _nrrd("raw", lambda b: b, head=NRRD_HEAD.replace("16 16 12", "16 sixteen 12")),
        ("sizes", "whole numbers"),
    ),
    Case(
        "nrrd_spacing_negative", _nrrd("raw", lambda b: b, head=NRRD_HEAD.replace("1 1 1.5", "1 -1 1.5")), ("negative",)
    ),
    Case("nrrd_unknown_type", _nrrd("raw", lambda b: b, head=NRRD_HEAD.replace("short", "quaternion")), ("type",)),
    Case("nrrd_unknown_encoding", _nrrd("zstd", lambda b: b), ("encoding",)),
    Case(
        "nrrd_directions_not_numeric",
        _nrrd(
            "raw",
            lambda b: b,
            header_extra="space: left-posterior-superior\nspace directions: (1,0,0) (0,x,0) (0,0,1.5)\n",
        ),
        ("space directions",),
    ),
    Case("nrrd_not_nrrd", lambda f: [_text_as(f, "scan.nrrd")], ("NRRD",)),
    # headers only ITK rejects: its own reason, not its first line
    Case(
        "nrrd_no_dimension",
        _nrrd("raw", lambda b: b, head=NRRD_HEAD.replace("dimension: 3\n", "")),
        ("valid dimension",),
    ),
    Case(
        "nrrd_dimension_mismatch",
        _nrrd("raw", lambda b: b, head=NRRD_HEAD.replace("dimension: 3", "dimension: 4")),
        ("dimension is 4",),
    ),
    Case("nrrd_bad_endian", _nrrd("raw", lambda b: b, head=NRRD_HEAD.replace("little", "middle")), ("endian",)),
    Case("nrrd_kinds_short", _nrrd("raw", lambda b: b, header_extra="kinds: domain domain\n"), ("kind 3 of 3",)),
    Case("nhdr_missing_data", _nhdr(None), ("missing", "scan.raw")),
    Case("nhdr_truncated_data", _nhdr(lambda b: b[:100]), ("truncated",)),
    # NIfTI
    Case("nii_gz_cut", _nii_gz(lambda p: _cut(p, 0.6)), ("ends early",)),
    Case("nii_gz_corrupt", _nii_gz(lambda p: _flip_bytes(p)), ("damaged",)),
    Case("nii_gz_claims_300_cubed", _nii_header(_dims(300, 300, 300)), ("too short for its header", "needs")),
    Case(
        "nii_gz_claims_1000_cubed", _nii_header(_dims(1000, 1000, 1000), keep_data=False), ("too short for its header",)
    ),
    Case("nii_claims_1000_cubed", _nii_header(_dims(1000, 1000, 1000), gz=False), ("too short for its header",)),
    Case(
        "nii_pixdim_zero", _nii_header(_pixdim(1, 0.0), gz=False), None, warns=("pixel size 0 along x", "read as 1 mm")
    ),
    Case("nii_data_twice_the_header", lambda f: [str(_doubled(_nii(f)))], None, warns=("more than",)),
    Case("nii_cut", lambda f: [str(_cut(_nii(f), 0.5))], ("truncated",)),
    Case("nii_spacing_nan", _nii_header(_pixdim_only(1, float("nan")), gz=False), ("spacing",)),
    Case("nii_spacing_absurd", _nii_header(_pixdim(2, 1e30), gz=False), ("implausible",)),
    Case("nii_gz_not_gzip", lambda f: [_text_as(f, "scan.nii.gz")], ("could not be read",)),
    Case("nii_empty", _empty("scan.nii"), ("could not be read",)),
    # DICOM
    Case("dicom_truncated_slice", _dicom(_dicom_truncate_one), ("could not be read", "slice004.dcm")),
    Case("dicom_missing_slice", _dicom(lambda d: os.remove(d / "slice004.dcm")), ("not evenly spaced",)),
    Case("dicom_duplicate_slice", _dicom(_dicom_copy_one), ("share a position",)),
    Case("dicom_all_at_one_position", _dicom(z=lambda i: 0.0), ("share a position",)),
    Case("dicom_uneven_spacing", _dicom(z=lambda i: [0, 2, 4, 6, 9, 11, 13, 15][i]), ("not evenly spaced",)),
    Case(
        "dicom_tilted_slice",
        _dicom(iop=lambda i: "1\\0\\0\\0\\0.8\\0.6" if i == 5 else "1\\0\\0\\0\\1\\0"),
        ("tilted",),
        expect_name=False,
    ),
    Case("dicom_one_slice", _dicom(n=1), ("only 1 slice",)),
    Case("dicom_empty_folder", lambda f: [str(_mkdir(f / "series"))], ("no DICOM series",)),
    Case("dicom_text_folder", _text_folder, ("no DICOM series",)),
    # paths that are not scans
    Case("missing_file", _missing, ("file not found",)),
    Case("broken_symlink", _broken_link, ("broken symbolic link",)),
    Case("symlink_loop", _link_loop, ("symbolic link loop",)),
    Case("fifo", _fifo, ("not a regular file",)),
    Case("device", lambda f: ["/dev/null"], ("not a regular file",), expect_name=False),
    Case("text_file", _text_file, ("not a scan format",)),
    # configs, looks and outputs
    Case("config_binary", _render(bytes(range(256)) * 4), ("not a text file",), "render"),
    Case("config_folder", _folder_config, ("is a folder",), "render"),
    Case("config_missing", _render(None), ("not found",), "render"),
    Case("config_nested_deep", _render("a = " + "[" * 5000 + "]" * 5000), ("nested",), "render"),
    Case("config_not_toml", _render("[look\nopacity = "), ("not valid TOML",), "render"),
    Case("config_unknown_key", _render("[look]\nopacty = 1\n"), ("opacty",), "render"),
    Case("config_bad_value", _render('[look.transfer_function.skin]\nopacity = "lots"\n'), ("opacity",), "render"),
    Case("config_too_large", _render("# x\n" * 300_000), ("over",), "render"),
    Case("config_too_many_points", _render(TOO_MANY_POINTS), ("extra_points",), "render"),
    Case("look_no_levels", _render("[look]\nlevels = []\n"), ("levels", "empty list"), "render"),
    Case(
        "look_one_level_not_from_0",
        _render('[[look.levels]]\nname = "bone"\nenabled = false\n[[look.levels]]\nname = "skin"\nmin_density = 0.5\n'),
        ("must start at 0",),
        "render",
    ),
    Case(
        "look_levels_listed_upwards",
        _render(
            '[[look.levels]]\nname = "skin"\nmin_density = 0.0\n[[look.levels]]\n'
            'name = "bone"\nmin_density = 0.46\n[[look.levels]]\nname = "enamel"\n'
            "min_density = 0.9\n"
        ),
        None,
        "render",
    ),  # sorted densest first
    Case(
        "config_missing_light",
        _render('[look.lighting]\nmode = "OBJECT"\nlight = "Key"\n'),
        ("no light object named 'Key'",),
        "render",
    ),
    Case("look_image_outside", _texture("/etc/hostname"), ("outside its own folder",), "render"),
    Case("look_image_outside_relative", _texture("../../secret.png"), ("outside its own folder",), "render"),
    Case("look_image_not_an_image", _texture("tone.png", _text_png), ("not an image",), "render"),
    Case("look_image_missing", _texture("nope.png"), ("not found",), "render"),
    Case("look_image_too_wide", _texture("wide.png", _wide_png), ("20000x1",), "render"),
    # (these name the output path, not the config)
    Case("output_is_a_folder", _output_folder, ("out.png", "existing folder"), "render", expect_name=False),
    Case("output_under_a_file", _output_under_file, ("afile", "is a file, not a folder"), "render", expect_name=False),
    Case("size_not_a_size", _render("", "--size", "big"), ("--size",), "render", expect_name=False),
]


def _doubled(p: Path) -> Path:
    p.write_bytes(p.read_bytes() * 2)
    return p


def _nrrd_no_end(f: Path) -> Path:
    p = f / "scan.nrrd"
    p.write_bytes(NRRD_HEAD.format(enc="raw").encode())  # no blank line, no data
    return p


def _text_as(f: Path, name: str) -> str:
    (f / name).write_text("hello, this is not a scan\n" * 20)
    return str(f / name)


def _mkdir(p: Path) -> Path:
    p.mkdir()
    return p


def main(out: str) -> None:
    for case in CASES:
        folder = Path(out) / case.name
        folder.mkdir(parents=True, exist_ok=True)
        print(case.name, *case.build(folder))


if __name__ == "__main__":
    main(sys.argv[1])
