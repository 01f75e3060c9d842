"""A turntable of a scene saved as PNGs: the camera circles the head in equal azimuth steps.

The scene is a preset (by default the shipped `left-hemisphere-cut`: Colin27 with the left half
of the head cut away by a box, the deep grey matter of the AAL atlas tagged and kept).
`Scene.render_turntable` uploads the scene once and renders every frame; frame k is the view
at azimuth k * 360 / N.

Run from the repository root after the README's set-up:

    PYTHONPATH=build/python /usr/bin/python3 examples/python/turntable.py [OUT_DIR] \
        [--frames N] [--size N] [--elevation DEG] [--preset NAME_OR_FILE]

Writes OUT_DIR/frame-000.png, frame-001.png, ... (OUT_DIR default `out/`). To make a video of
them: `ffmpeg -framerate 24 -i out/frame-%03d.png turntable.mp4`.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402

import volclip  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default="out", help="output folder (default out/)")
    parser.add_argument("--frames", type=int, default=36, help="number of frames (default 36, 10 degrees apart)")
    parser.add_argument("--size", type=int, default=512, help="pixels, square (default 512)")
    parser.add_argument("--elevation", type=float, default=20.0, help="camera elevation, degrees (default 20)")
    parser.add_argument("--preset", default="left-hemisphere-cut", help="a shipped preset's name or a preset file")
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)

    scene = volclip.Scene.from_preset(args.preset)
    frames = scene.render_turntable(args.frames, size=(args.size, args.size), elevation=args.elevation)
    scene.close()
    for k, rgba in enumerate(frames):
        path = os.path.join(args.out, f"frame-{k:03d}.png")
        matplotlib.image.imsave(path, rgba[..., :3])
    print(f"{len(frames)} frames in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
