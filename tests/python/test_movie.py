"""Movies from Python: render_movie writes the frames `volclip movie` writes, frames() yields
them, a progress callback (or Ctrl-C) stops a movie and leaves no file, show_movie shows one
inline; and the command line's movie stops on SIGINT without leaving a file."""

import os
import signal
import subprocess

import pytest

from conftest import HIPPOCAMPI, assert_rgb_close, psnr, read_png, run_cli

SIZE = (96, 96)


def frame_files(folder):
    return sorted(p for p in os.listdir(folder) if p.startswith("frame-"))


@pytest.fixture
def hippocampi_scene(volclip, ch2_volume, aal_labels):
    clip = volclip.Clip.labels(HIPPOCAMPI, mode="probe")
    with volclip.Scene(ch2_volume, aal_labels, clips=[clip],
                       tags=volclip.Tags(HIPPOCAMPI)) as scene:
        yield scene


def test_render_movie_writes_what_volclip_movie_writes(volclip, volclip_binary, ch2, aal,
                                                      hippocampi_scene, tmp_path):
    keyframes = [{"t": 0, "camera": {"azimuth": 0, "elevation": 0}},
                 {"t": 0.3, "camera": {"azimuth": 120, "elevation": 30}, "tag_opacity": 0.2}]
    before = hippocampi_scene.render(size=SIZE, azimuth=120, elevation=30)
    movie = hippocampi_scene.render_movie(str(tmp_path / "py") + "/", size=SIZE, fps=10,
                                          keyframes=keyframes, interpolation="linear",
                                          sweep_clip_translate=(10, 0, 0))
    assert isinstance(movie, volclip.Movie)
    assert movie.frames == 4 and movie.fps == 10
    (tmp_path / "keys.json").write_text(__import__("json").dumps(keyframes))
    run_cli(volclip_binary, "movie", "--volume", ch2, "--labels", aal, "--clip-labels", "37,38",
            "--clip-mode", "probe", "--tags", "on", "--tag-labels", "37,38", "--size", "96x96",
            "--fps", "10", "--keyframes", tmp_path / "keys.json", "--interpolation", "linear",
            "--sweep-clip-translate", "10,0,0", "--quiet", "--output", str(tmp_path / "cli") + "/")
    names = frame_files(tmp_path / "py")
    assert names == frame_files(tmp_path / "cli") == [f"frame-{k:05d}.png" for k in range(4)]
    for name in names:
        assert_rgb_close(read_png(tmp_path / "py" / name), read_png(tmp_path / "cli" / name),
                         min_psnr=60.0, what=name)
    # frames() yields the same pictures, one at a time.
    frames = hippocampi_scene.frames(size=SIZE, fps=10, keyframes=keyframes,
                                     interpolation="linear", sweep_clip_translate=(10, 0, 0))
    assert len(frames) == 4
    arrays = list(frames)
    assert len(arrays) == 4
    for k, rgba in enumerate(arrays):
        assert rgba.shape == (96, 96, 4) and rgba.dtype.name == "uint8"
        assert (rgba[..., 3] == 255).all(), "opaque, as the PNG frames"
        assert_rgb_close(rgba, read_png(tmp_path / "cli" / names[k]), min_psnr=60.0,
                         what=f"frames()[{k}]")
    # A render after the movie shows the scene (its tags at their own opacity, the clip objects
    # where they were), not the movie's last frame at the same camera.
    after = hippocampi_scene.render(size=SIZE, azimuth=120, elevation=30)
    assert_rgb_close(after, before, min_psnr=60.0, what="render() after the movie")
    last = read_png(tmp_path / "cli" / names[-1])
    assert psnr(last[..., :3], before[..., :3]) < 40.0, "the movie's last frame differs"


def test_a_stopped_movie_leaves_no_file(volclip, ch2_volume, tmp_path):
    calls = []

    def stop_at_three(done, frames):
        calls.append((done, frames))
        if done == 3:
            raise RuntimeError("enough")

    with volclip.Scene(ch2_volume) as scene:
        with pytest.raises(RuntimeError, match="enough"):
            scene.render_movie(tmp_path / "stopped.mp4", size=SIZE, duration=1, fps=10,
                               progress=stop_at_three)
        assert calls == [(1, 10), (2, 10), (3, 10)]
        assert os.listdir(tmp_path) == [], "no movie and no temporary"
        with pytest.raises(RuntimeError):
            scene.render_movie(str(tmp_path / "frames") + "/", size=SIZE, duration=1, fps=10,
                               progress=stop_at_three)
        assert os.listdir(tmp_path) == []
        # The scene renders on after a stopped movie.
        movie = scene.render_movie(tmp_path / "whole.avi", size=SIZE, duration=0.2, fps=10)
        assert os.path.getsize(movie.path) > 0


def test_ctrl_c_during_render_movie_stops_it_and_leaves_no_file(volclip, ch2_volume, tmp_path):
    def interrupt_at_two(done, frames):
        if done == 2:
            signal.raise_signal(signal.SIGINT)

    with volclip.Scene(ch2_volume) as scene:
        with pytest.raises(KeyboardInterrupt):
            scene.render_movie(tmp_path / "m.mp4", size=SIZE, duration=1, fps=10,
                               progress=interrupt_at_two)
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("kwargs, words", [
    (dict(fps=0), "fps: 0: must be 1 .. 240"),
    (dict(duration=0), "duration: 0 s: must be above 0"),
    (dict(sweep_clip_plane=(0, 0, 0, 1, 0, 0), sweep_range=(5, 5)), "sweep_range: from 5 to 5 mm"),
    (dict(sweep_clip_plane=(0, 0, 0, 1, 0, 0)), "sweep_clip_plane: needs sweep_range"),
    (dict(keyframes=[{"t": 1}, {"t": 0}]), "keyframes: keyframes[1].t: 0 s: keyframe times must"),
    (dict(keyframes=[{"t": 0, "camera": {"zoom": float("nan")}}]), "keyframes hold NaN"),
    (dict(fade_in_tags=True), "fade_in_tags: the scene has no tags"),
    (dict(interpolation="cubic"), "interpolation"),
    (dict(size=(33, 32)), "H.264 needs an even width and height"),
])
def test_bad_movie_arguments_name_the_argument(volclip, ch2_volume, tmp_path, kwargs, words):
    with volclip.Scene(ch2_volume) as scene:
        arguments = dict(size=SIZE, duration=0.1)
        arguments.update(kwargs)
        with pytest.raises(volclip.Error, match=None) as raised:
            scene.render_movie(tmp_path / "m.mp4", **arguments)
        assert words in str(raised.value)
        assert "\n" not in str(raised.value)
    assert os.listdir(tmp_path) == []


def test_show_movie_embeds_an_mp4_and_shows_a_folders_first_frame(volclip, ch2_volume, tmp_path):
    with volclip.Scene(ch2_volume) as scene:
        movie = scene.render_movie(tmp_path / "turn.mp4", size=SIZE, duration=0.2, fps=10)
        scene.render_movie(str(tmp_path / "turn") + "/", size=SIZE, duration=0.2, fps=10)
    html = movie._repr_html_()
    assert html.startswith("<video") and "data:video/mp4;base64," in html
    assert html == volclip.show_movie(tmp_path / "turn.mp4")._repr_html_()
    assert "data:image/png;base64," in volclip.show_movie(tmp_path / "turn")._repr_html_()
    with pytest.raises(FileNotFoundError):
        volclip.show_movie(tmp_path / "absent.mp4")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_ctrl_c_stops_volclip_movie_and_leaves_no_file(volclip_binary, tmp_path, sig, code):
    # A long movie, interrupted once it has begun to write frames.
    process = subprocess.Popen(
        [str(volclip_binary), "movie", "--size", "128x128", "--duration", "60", "--fps", "30",
         "--output", "long.mp4"], cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    try:
        line = process.stderr.readline()
        assert line.startswith("movie: "), line
        process.send_signal(sig)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == code, err
    assert "interrupted; no movie written" in err
    assert os.listdir(tmp_path) == [], "no movie and no temporary"
