"""A figure of the two hippocampi probed out of Colin27, seen from the left and from above.

The clip object is the smoothed surface of the AAL atlas' labels 37 and 38 (Hippocampus_L and
Hippocampus_R), clipped exactly (depth-peel) in probe mode: only the volume inside the surface
is shown, the left hippocampus tagged orange and the right one blue. The two views are laid
out with matplotlib (Agg, no display needed) and saved as one PNG.

Run from the repository root after the README's set-up:

    PYTHONPATH=build/python /usr/bin/python3 examples/python/hippocampi_figure.py [OUT_DIR] [--size N]

Writes OUT_DIR/hippocampi-figure.png (OUT_DIR default `out/`). The data are those of Debian's
mricron-data package (/usr/share/mricron/templates).
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import volclip  # noqa: E402

TEMPLATES = "/usr/share/mricron/templates"
HIPPOCAMPI = [37, 38]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default="out", help="output folder (default out/)")
    parser.add_argument("--size", type=int, default=512, help="pixels of each view, square (default 512)")
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)

    volume = volclip.load_volume(os.path.join(TEMPLATES, "ch2.nii.gz"))
    labels = volclip.load_labels(os.path.join(TEMPLATES, "aal.nii.gz"))
    scene = volclip.Scene(
        volume,
        labels=labels,
        clips=[volclip.Clip.labels(HIPPOCAMPI, technique="depth-peel", mode="probe")],
        tags=volclip.Tags(labels=HIPPOCAMPI, colours={37: (1.0, 0.55, 0.15), 38: (0.25, 0.6, 1.0)}),
    )
    size = (args.size, args.size)
    # Azimuth 90 turns the camera towards the patient's left; elevation 90 looks down from above.
    views = {
        "left": scene.render(size=size, azimuth=90, elevation=0, zoom=2.5),
        "superior": scene.render(size=size, azimuth=0, elevation=90, zoom=2.5),
    }
    scene.close()

    figure, axes = plt.subplots(1, 2, figsize=(8, 4.4), facecolor="black")
    for axis, (name, rgba) in zip(axes, views.items()):
        axis.imshow(rgba[..., :3])
        axis.set_title(name, color="white")
        axis.set_axis_off()
    figure.suptitle(f"{labels.names[37]} and {labels.names[38]} probed out of Colin27", color="white")
    path = os.path.join(args.out, "hippocampi-figure.png")
    figure.savefig(path, dpi=100, facecolor=figure.get_facecolor())
    plt.close(figure)
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
