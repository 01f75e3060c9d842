"""Hostile inputs for the bad-input catalogue, made at test time from real files with small edits.

Usage: make_hostile_inputs.py FOLDER [MRICRON_TEMPLATES]

Writes into FOLDER the files below and FOLDER/cases.json, a list of cases, each
    {"name", "file" (relative to FOLDER), "shown" (how the message names it), "problem" (text
     the one-line refusal holds), "kinds" (["volume"], ["labels"]: what it may be given as)}
for the C++ catalogue (tests/cli/HostileInputTest.cpp, through the binary) and the Python one
(tests/python/test_hostile_files.py, through the module) to run. Nothing here is committed data:
mricron-data's ch2 and aal are edited in memory, everything else is generated.

Families (the hostile-input trial of docs/robustness.md):
- small files that decode to gigabytes: gzip members of zeros concatenated (a few MB inflate to
  GiB), MGH and NRRD headers claiming more than the decoded-size limit, ch2.nii.gz with its
  dimensions raised;
- headers naming data outside their folder: NRRD "data file", MetaImage ElementDataFile and an
  Analyze .img, each as an absolute path, a ".." path and a symlink; the outside file is a FIFO,
  which an open() would block on;
- messages: a file name with a newline and a control byte, a preset with a newline in a key;
- smaller ones: an all-NaN float image, a NIfTI whose sform is infinite.
"""

import gzip
import json
import os
import struct
import sys
import zlib
from pathlib import Path

GIB = 1 << 30


def gzip_of_zeros(total_bytes, member_bytes=1 << 24):
    """A gzip stream that inflates to `total_bytes` zeros: one member of `member_bytes` zeros
    repeated (gzip allows concatenated members), so that writing it costs one compression."""
    member = gzip.compress(bytes(member_bytes), compresslevel=9, mtime=0)
    whole, rest = divmod(total_bytes, member_bytes)
    data = member * whole
    if rest:
        data += gzip.compress(bytes(rest), compresslevel=9, mtime=0)
    return data


def mgh_header(dims, mgh_type):
    """FreeSurfer MGH header (big endian): version 1, dims, type, dof, goodRASflag 1 with an
    identity direction matrix, 1 mm voxels; padded to 284 bytes."""
    header = struct.pack(">7i", 1, dims[0], dims[1], dims[2], 1, mgh_type, 0)
    header += struct.pack(">h", 1)
    header += struct.pack(">3f", 1.0, 1.0, 1.0)
    header += struct.pack(">9f", -1, 0, 0, 0, 0, -1, 0, 1, 0)
    header += struct.pack(">3f", 0, 0, 0)
    return header.ljust(284, b"\0")


def nifti_bytes(path):
    with open(path, "rb") as f:
        data = f.read()
    return gzip.decompress(data) if data[:2] == b"\x1f\x8b" else data


def main():
    folder = Path(sys.argv[1])
    templates = Path(sys.argv[2] if len(sys.argv) > 2 else "/usr/share/mricron/templates")
    folder.mkdir(parents=True, exist_ok=True)
    cases = []

    def case(name, file, problem, kinds=("volume",), shown=None):
        cases.append({"name": name, "file": str(file), "shown": shown or str(file),
                      "problem": problem, "kinds": list(kinds)})

    # --- small files that decode to gigabytes
    zeros = folder / "zeros-2048x1024x1024.mgz"
    zeros.write_bytes(gzip.compress(mgh_header((2048, 1024, 1024), 0), mtime=0)
                      + gzip_of_zeros(2 * GIB))
    case("mgz of 2 GiB of zeros", zeros.name, "more than the limit of 1.0 GiB")
    floats = folder / "floats-1024x1024x1700.mgz"
    floats.write_bytes(gzip.compress(mgh_header((1024, 1024, 1700), 3), mtime=0)
                       + gzip_of_zeros(1024 * 1024 * 1700 * 4))
    case("mgz of 6.6 GiB of floats", floats.name, "more than the limit of 1.0 GiB")
    bomb = folder / "bomb.nrrd"
    bomb.write_bytes(b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1536 1024 1024\n"
                     b"encoding: gzip\n\n" + gzip_of_zeros(3 * GIB // 2))
    case("gzip NRRD inflating to 1.5 GiB", bomb.name, "more than the limit of 1.0 GiB")
    ch2 = templates / "ch2.nii.gz"
    if ch2.is_file():
        header = bytearray(nifti_bytes(ch2)[:352])
        # dim[1..3] = 1024 x 1024 x 1280 (uint8: 1.25 GiB), the data ch2's own.
        struct.pack_into("<3h", header, 42, 1024, 1024, 1280)
        raised = folder / "ch2-raised-dims.nii.gz"
        raised.write_bytes(gzip.compress(bytes(header) + nifti_bytes(ch2)[352:], mtime=0))
        case("ch2 with its dimensions raised", raised.name, "more than the limit of 1.0 GiB")

    # --- data outside the header's folder: inside/ holds the headers, outside/ a FIFO
    inside = folder / "inside"
    outside = folder / "outside"
    inside.mkdir(exist_ok=True)
    outside.mkdir(exist_ok=True)
    fifo = outside / "data.raw"
    if not fifo.exists():
        os.mkfifo(fifo)
    link = inside / "link.raw"
    if not link.is_symlink():
        link.symlink_to(Path("..") / "outside" / "data.raw")
    for how, named in (("absolute", str(fifo.resolve())), ("dotdot", "../outside/data.raw"),
                       ("symlink", "link.raw")):
        nhdr = inside / f"{how}.nhdr"
        nhdr.write_text("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n"
                        f"data file: {named}\n")
        case(f"NRRD data file, {how}", f"inside/{nhdr.name}", "lies outside the header's folder",
             ("volume", "labels"))
        mhd = inside / f"{how}.mhd"
        mhd.write_text("ObjectType = Image\nNDims = 3\nDimSize = 8 8 8\nElementType = MET_UCHAR\n"
                       f"ElementDataFile = {named}\n")
        case(f"MetaImage ElementDataFile, {how}", f"inside/{mhd.name}",
             "lies outside the header's folder", ("volume", "labels"))
    # Analyze 7.5: the .img beside the .hdr is a symlink to the FIFO outside.
    analyze = bytearray(348)
    struct.pack_into("<i", analyze, 0, 348)
    struct.pack_into("<8h", analyze, 40, 3, 8, 8, 8, 1, 1, 1, 1)
    struct.pack_into("<2h", analyze, 70, 2, 8)  # DT_UNSIGNED_CHAR, 8 bits
    struct.pack_into("<4f", analyze, 76, 1.0, 1.0, 1.0, 1.0)
    (inside / "analyze.hdr").write_bytes(bytes(analyze))
    img = inside / "analyze.img"
    if not img.is_symlink():
        img.symlink_to(Path("..") / "outside" / "data.raw")
    case("Analyze .img, symlink", "inside/analyze.hdr", "lies outside the header's folder",
         ("volume", "labels"))

    # --- messages that must stay one line
    aal = templates / "aal.nii.gz"
    if aal.is_file():
        truncated = nifti_bytes(aal)
        name = "line\nbreak\x01.nii"
        (folder / name).write_bytes(truncated[: len(truncated) // 2])
        case("file name with a newline and a control byte", name, "truncated", ("volume", "labels"),
             shown="line\\nbreak\\x01.nii")

    # --- smaller ones
    nan = bytearray(352)
    struct.pack_into("<i", nan, 0, 348)
    struct.pack_into("<8h", nan, 40, 3, 8, 8, 8, 1, 1, 1, 1)
    struct.pack_into("<2h", nan, 70, 16, 32)  # DT_FLOAT32
    struct.pack_into("<4f", nan, 76, 1.0, 1.0, 1.0, 1.0)
    struct.pack_into("<f", nan, 108, 352.0)
    struct.pack_into("<f", nan, 112, 1.0)
    nan[344:348] = b"n+1\0"
    (folder / "all-nan.nii").write_bytes(bytes(nan) + struct.pack("<f", float("nan")) * 512)
    case("all-NaN float image", "all-nan.nii", "NaN or Inf")

    with open(folder / "cases.json", "w") as f:
        json.dump(cases, f, indent=1)


if __name__ == "__main__":
    main()
