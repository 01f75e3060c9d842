#!/usr/bin/python3
"""Write a DICOM tree as it comes off a scanner or a CD, for the tests of volclip's DICOM scan.

    make_dicom_tree.py OUTDIR                 a DICOMDIR and PT*/ST*/SE*/IM* files (pydicom's FileSet)
    make_dicom_tree.py OUTDIR --no-dicomdir   the same images in nested folders, no DICOMDIR
    make_dicom_tree.py OUTDIR --missing       a DICOMDIR naming a file that was deleted afterwards
    make_dicom_tree.py OUTDIR --bench N       N slices of 64x64 in 10 series of 2 patients

The tree (what the tests expect of it, in volclip's listing order):

    number  patient            study                        series (SeriesNumber)   columns x rows x slices
    1       DOE^JANE  12345    20240301 "Brain MRI"          "localizer" (1)         32x32, 3 slices: axial, sagittal, coronal
    2       DOE^JANE  12345    20240301 "Brain MRI"          "T1 axial" (2)          16x16x6
    3       DOE^JANE  12345    20240415 "Follow-up"          "T2 axial" (1)          24x20x5
    4       ROE^RICHARD 67890  20230110 "Knee"               "PD sag" (3)            32x32x4
    5       ROE^RICHARD 67890  20230110 "Knee"               "PD cor" (none)         20x24x7, PixelSpacing 1\\2

Voxel (x, y) of the slice at place z along the slice normal of series `number` holds
100 * number + z, plus 50 where x >= columns / 2. The patients, studies and series are written
in another order than the listing's, and the UIDs sort against it (the Follow-up study's UID is
below Brain MRI's, T1's below the localizer's), so that only the documented order gives the
listing. Slices are added in a shuffled order: file names do not follow the slice order.
"""

import argparse
import os
import random
import struct
import sys

import pydicom
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.fileset import FileSet
from pydicom.uid import ExplicitVRLittleEndian

MR_STORAGE = "1.2.840.10008.5.1.4.1.1.4"
ROOT = "1.2.826.0.1.3680043.9.7433.20"

AXIAL = (1, 0, 0, 0, 1, 0)
SAGITTAL = (0, 1, 0, 0, 0, -1)
CORONAL = (1, 0, 0, 0, 0, -1)


def study(uid, date, description, study_id):
    return {"uid": uid, "date": date, "description": description, "id": study_id}


JANE = ("DOE^JANE", "12345")
RICHARD = ("ROE^RICHARD", "67890")
BRAIN = study(ROOT + ".2.2", "20240301", "Brain MRI", "1")
FOLLOW_UP = study(ROOT + ".2.1", "20240415", "Follow-up", "2")
KNEE = study(ROOT + ".2.3", "20230110", "Knee", "3")

# (number in volclip's listing, patient, study, SeriesNumber or None, description, columns, rows,
# slices, or None: the localizer, PixelSpacing (rows, columns))
SERIES = [
    (5, RICHARD, KNEE, None, "PD cor", 20, 24, 7, (1.0, 2.0)),
    (3, JANE, FOLLOW_UP, 1, "T2 axial", 24, 20, 5, (1.0, 1.0)),
    (4, RICHARD, KNEE, 3, "PD sag", 32, 32, 4, (0.8, 0.8)),
    (2, JANE, BRAIN, 2, "T1 axial", 16, 16, 6, (1.5, 1.5)),
    (1, JANE, BRAIN, 1, "localizer", 32, 32, None, (2.0, 2.0)),
]


def series_uid(number):
    # T1 (2) gets a UID below the localizer's (1).
    return ROOT + ".3." + {1: "9", 2: "8", 3: "7", 4: "6", 5: "5"}.get(number, str(100 + number))


def slice_dataset(patient, stdy, series_number, description, uid, columns, rows, spacing,
                  orientation, position, pixels, instance, series_date):
    ds = Dataset()
    ds.file_meta = FileMetaDataset()
    ds.file_meta.MediaStorageSOPClassUID = MR_STORAGE
    ds.file_meta.TransferSyntaxUID = ExplicitVRLittleEndian
    sop_uid = uid + "." + str(instance)
    ds.file_meta.MediaStorageSOPInstanceUID = sop_uid
    ds.is_little_endian = True
    ds.is_implicit_VR = False
    ds.SOPClassUID = MR_STORAGE
    ds.SOPInstanceUID = sop_uid
    ds.PatientName = patient[0]
    ds.PatientID = patient[1]
    ds.StudyInstanceUID = stdy["uid"]
    ds.StudyDate = stdy["date"]
    ds.StudyTime = "101500"
    ds.StudyID = stdy["id"]
    ds.StudyDescription = stdy["description"]
    ds.SeriesInstanceUID = uid
    # pydicom's FileSet needs a SeriesNumber; a series meant without one loses it afterwards.
    ds.SeriesNumber = series_number if series_number is not None else 99
    ds.SeriesDescription = description
    ds.SeriesDate = series_date
    ds.Modality = "MR"
    ds.InstanceNumber = instance
    ds.ImagePositionPatient = [float(v) for v in position]
    ds.ImageOrientationPatient = [float(v) for v in orientation]
    ds.PixelSpacing = [spacing[0], spacing[1]]
    ds.SliceThickness = 2.0
    ds.Rows = rows
    ds.Columns = columns
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.BitsAllocated = 16
    ds.BitsStored = 16
    ds.HighBit = 15
    ds.PixelRepresentation = 0
    ds.PixelData = pixels
    return ds


def slice_pixels(columns, rows, value):
    """Little-endian 16-bit values, rows top to bottom: `value`, plus 50 in the right half."""
    row = [value + (50 if x >= columns // 2 else 0) for x in range(columns)]
    return struct.pack("<%dH" % (columns * rows), *(row * rows))


def series_slices(number, patient, stdy, series_number, description, columns, rows, slices,
                  spacing, series_date):
    """The datasets of one series, in slice order along its normal."""
    uid = series_uid(number)
    out = []
    if slices is None:  # the localizer: three orthogonal slices through one point
        for z, orientation in enumerate((AXIAL, SAGITTAL, CORONAL)):
            out.append(slice_dataset(patient, stdy, series_number, description, uid, columns,
                                     rows, spacing, orientation, (-32.0, -32.0, 0.0),
                                     slice_pixels(columns, rows, 100 * number + z), z + 1,
                                     series_date))
        return out
    for z in range(slices):
        # Axial slices, 2 mm apart; instance numbers run against the slice order.
        out.append(slice_dataset(patient, stdy, series_number, description, uid, columns, rows,
                                 spacing, AXIAL, (-10.0, -12.0, -20.0 + 2.0 * z),
                                 slice_pixels(columns, rows, 100 * number + z), slices - z,
                                 series_date))
    return out


def all_slices(bench):
    """(datasets, UIDs of the series that lose their SeriesNumber)."""
    datasets, without_number = [], set()
    if bench:
        per = [bench // 10 + (1 if k < bench % 10 else 0) for k in range(10)]
        for k in range(10):
            patient = JANE if k < 5 else RICHARD
            stdy = BRAIN if k < 5 else KNEE
            datasets += series_slices(100 + k, patient, stdy, k + 1, "bench %d" % k, 64, 64,
                                      per[k], (1.0, 1.0), stdy["date"])
        return datasets, without_number
    for number, patient, stdy, series_number, description, columns, rows, slices, spacing in SERIES:
        datasets += series_slices(number, patient, stdy, series_number, description, columns, rows,
                                  slices, spacing, stdy["date"])
        if series_number is None:
            without_number.add(series_uid(number))
    return datasets, without_number


def drop_series_numbers(paths, without_number):
    for path in paths:
        ds = pydicom.dcmread(path)
        if ds.SeriesInstanceUID in without_number:
            del ds.SeriesNumber
            ds.save_as(path, write_like_original=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("outdir")
    parser.add_argument("--no-dicomdir", action="store_true")
    parser.add_argument("--missing", action="store_true")
    parser.add_argument("--bench", type=int, default=0)
    args = parser.parse_args()
    os.makedirs(args.outdir, exist_ok=True)
    datasets, without_number = all_slices(args.bench)
    random.Random(20).shuffle(datasets)

    written = []
    if args.no_dicomdir:
        # Nested folders of their own names; files with and without an extension, and a file
        # that is no DICOM.
        for i, ds in enumerate(datasets):
            folder = os.path.join(args.outdir, "patient-" + str(ds.PatientID),
                                  "study-" + str(ds.StudyID), "series-" + ds.SeriesInstanceUID[-3:])
            os.makedirs(folder, exist_ok=True)
            path = os.path.join(folder, ("IM%04d" if i % 2 else "img%04d.dcm") % i)
            ds.save_as(path, write_like_original=False)
            written.append(path)
        with open(os.path.join(args.outdir, "README.txt"), "w") as notes:
            notes.write("not DICOM\n")
    else:
        fileset = FileSet()
        for ds in datasets:
            fileset.add(ds)
        fileset.write(args.outdir)
        for instance in fileset:
            written.append(instance.path)
    drop_series_numbers(written, without_number)
    if args.missing:
        missing = sorted(written)[len(written) // 2]
        os.remove(missing)
        print(os.path.relpath(missing, args.outdir))
    return 0


if __name__ == "__main__":
    sys.exit(main())
