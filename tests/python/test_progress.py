"""Progress callbacks of long builds (labels -> mesh -> distance field).

The callback is given as `progress=` and called with the fraction done (0..1) and the stage's
name (a str); the order of the two arguments is not assumed. An exception raised in it ends the
build: it propagates out of the call, and the callback is not called again.
"""

import numpy as np
import pytest

from conftest import HIPPOCAMPI


class Recorder:
    def __init__(self, raise_after=None):
        self.events = []
        self.calls_after_raise = 0
        self.raise_after = raise_after
        self.raised = False

    def __call__(self, *args, **kwargs):
        if self.raised:
            self.calls_after_raise += 1
        values = list(args) + list(kwargs.values())
        fractions = [float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
        stages = [v for v in values if isinstance(v, str)]
        assert len(fractions) == 1 and len(stages) == 1, f"progress called with {args!r} {kwargs!r}"
        self.events.append((fractions[0], stages[0]))
        if self.raise_after is not None and len(self.events) >= self.raise_after and not self.raised:
            self.raised = True
            raise RuntimeError("stop the build")


def check_events(events):
    assert events, "the progress callback was never called"
    fractions = [f for f, _ in events]
    assert all(0.0 <= f <= 1.0 for f in fractions), f"fractions outside 0..1: {fractions}"
    assert all(b >= a for a, b in zip(fractions, fractions[1:])), f"fractions go back: {fractions}"
    assert fractions[-1] == pytest.approx(1.0), f"the last fraction is {fractions[-1]}, not 1"
    stages = [s for _, s in events]
    assert all(s.strip() for s in stages), f"empty stage names: {stages}"
    return stages


BUILDS = {
    "voxelize": lambda vc, vol, labels, progress: vc.voxelize(labels, HIPPOCAMPI, like=vol, kind="distance",
                                                              progress=progress),
    "mesh": lambda vc, vol, labels, progress: vc.mesh(labels, HIPPOCAMPI, progress=progress),
    "scene": lambda vc, vol, labels, progress: vc.Scene(
        vol, labels=labels, clips=[vc.Clip.labels(HIPPOCAMPI, technique="voxel-distance", mode="probe")],
        fade=vc.Fade(labels=HIPPOCAMPI), progress=progress).render(size=(32, 32)),
}


@pytest.mark.parametrize("build", list(BUILDS))
def test_progress_increases_to_one_with_stage_names(build, volclip, ch2_volume, aal_labels):
    recorder = Recorder()
    BUILDS[build](volclip, ch2_volume, aal_labels, recorder)
    stages = check_events(recorder.events)
    assert len(recorder.events) >= 2, f"only {recorder.events}"
    if build == "scene":
        # labels -> mesh -> distance field: more than one stage is named.
        assert len(set(stages)) >= 2, f"one stage only: {set(stages)}"


@pytest.mark.parametrize("build", list(BUILDS))
def test_an_exception_in_the_callback_propagates_and_cancels(build, volclip, ch2_volume, aal_labels):
    recorder = Recorder(raise_after=1)
    with pytest.raises(RuntimeError, match="stop the build"):
        BUILDS[build](volclip, ch2_volume, aal_labels, recorder)
    assert recorder.raised
    assert recorder.calls_after_raise == 0, f"called {recorder.calls_after_raise} times after it raised"
    # The module is fine afterwards: the same build runs to the end.
    again = Recorder()
    BUILDS[build](volclip, ch2_volume, aal_labels, again)
    check_events(again.events)


def test_a_callback_that_is_not_callable_is_a_type_error(volclip, ch2_volume, aal_labels):
    with pytest.raises(TypeError):
        volclip.mesh(aal_labels, HIPPOCAMPI, progress=42)


def test_progress_does_not_change_the_result(volclip, ch2_volume, aal_labels):
    with_progress = volclip.voxelize(aal_labels, HIPPOCAMPI, like=ch2_volume, kind="distance",
                                     progress=lambda *a: None)
    without = volclip.voxelize(aal_labels, HIPPOCAMPI, like=ch2_volume, kind="distance")
    assert np.array_equal(np.asarray(with_progress.array()), np.asarray(without.array()))
