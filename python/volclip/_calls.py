"""How volclip's functions take their arguments, in front of the C++ extension.

Each entry point of the package is a Python function with the signature of its documentation
(so inspect.signature and help() show the parameter names and defaults) that, before the C++
function is called:

- takes the American spellings beside the British ones (color=, colors=, center=; giving both
  is a TypeError);
- checks the type of each argument that the C++ side converts by itself (numbers, ints, bools,
  strs, paths): a wrong one is a one-line TypeError naming the call, the argument and the types
  it takes, not pybind11's dump of every overload.

The values themselves (ranges, names, shapes) are checked by the C++ side, as for the command
line.
"""

import functools
import inspect
import numbers
import os
import sys
import warnings

import numpy as np


_PACKAGE = os.path.dirname(os.path.abspath(__file__)) + os.sep


def warn(message, category=UserWarning):
    """Issue a warning at the first frame outside the volclip package: the user's call, however
    many of the package's functions (or the extension, called from them) it went through."""
    level = 2
    frame = sys._getframe(1)
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(_PACKAGE):
        frame = frame.f_back
        level += 1
    warnings.warn(message, category, stacklevel=level)


class Kind:
    """What an argument may be: a test and the words that name it in a TypeError."""

    def __init__(self, words, accepts):
        self.words = [words] if isinstance(words, str) else list(words)
        self.accepts = accepts

    def __or__(self, other):
        return Kind(self.words + other.words,
                    lambda value: self.accepts(value) or other.accepts(value))

    def __str__(self):
        if len(self.words) == 1:
            return self.words[0]
        return ", ".join(self.words[:-1]) + " or " + self.words[-1]


def _is_bool(value):
    return isinstance(value, (bool, np.bool_))


def _is_int(value):
    # numpy's integers are Integral; a bool is an int to Python, but never meant as a count.
    return isinstance(value, numbers.Integral) and not _is_bool(value)


def _is_number(value):
    if _is_bool(value) or isinstance(value, (str, bytes, complex)):
        return False
    # A 0-d numpy array takes float() as the C++ side does.
    return isinstance(value, numbers.Real) or (
        isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iuf")


def is_path(value):
    return isinstance(value, (str, os.PathLike))


def is_image(value):
    """A nibabel spatial image, or anything shaped like one (.affine and .dataobj or
    .get_fdata())."""
    return hasattr(value, "affine") and (hasattr(value, "dataobj") or hasattr(value, "get_fdata"))


NONE = Kind("None", lambda value: value is None)
INT = Kind("an int", _is_int)
NUMBER = Kind("a number", _is_number)
BOOL = Kind("True or False", _is_bool)
STR = Kind("a str", lambda value: isinstance(value, str))
PATH = Kind("a path (str or os.PathLike)", is_path)
CALLABLE = Kind("a callable", callable)


def instance_of(cls, words):
    return Kind(words, lambda value: isinstance(value, cls))


def image_kind(words):
    return Kind(words, is_image)


def _described(value):
    """'float (2.5)': the type of a wrong argument, and a short repr of it."""
    text = " ".join(repr(value).split())  # one line, whatever the repr
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{type(value).__name__} ({text})"


def british(name):
    """The keyword volclip spells `name` with: color -> colour, center -> centre."""
    return name.replace("color", "colour").replace("center", "centre")


def native_doc(native):
    """The docstring of a pybind11 function without the signature line pybind11 puts first."""
    doc = native.__doc__ or ""
    name = getattr(native, "__name__", "")
    lines = doc.lstrip("\n").split("\n")
    if name and lines and lines[0].startswith(name + "("):
        lines = lines[1:]
    return "\n".join(lines).strip("\n")


def entry_point(what, checks=None, doc=None, hidden=()):
    """Make `declared` the entry point `what` ("Scene.render"): its signature is the one shown
    (less the catch-all keyword parameters named in `hidden`); the American spellings of its
    keywords are taken; `checks` {parameter: Kind} are checked before it runs."""
    checks = checks or {}

    def decorate(declared):
        signature = inspect.signature(declared)
        parameters = signature.parameters

        @functools.wraps(declared)
        def call(*args, **kwargs):
            for name in list(kwargs):
                spelt = british(name)
                if spelt != name and spelt in parameters and name not in parameters:
                    if spelt in kwargs:
                        raise TypeError(f"{what}: got both {spelt}= and {name}=; give one")
                    kwargs[spelt] = kwargs.pop(name)
            try:
                bound = signature.bind(*args, **kwargs)
            except TypeError as e:
                raise TypeError(f"{what}: {e}") from None
            for name, value in bound.arguments.items():
                kind = checks.get(name)
                if kind is not None and not kind.accepts(value):
                    raise TypeError(f"{what}: {name}: expected {kind}, got {_described(value)}")
            return declared(*bound.args, **bound.kwargs)

        shown = [p for name, p in parameters.items() if name not in hidden]
        call.__signature__ = signature.replace(parameters=shown)
        del call.__wrapped__  # inspect.signature would follow it past __signature__
        if doc is not None:
            call.__doc__ = doc
        return call

    return decorate


def check_property(cls, name, kind):
    """Give the settable property cls.name a one-line TypeError for a value that is not `kind`."""
    native = getattr(cls, name)

    def set_checked(self, value):
        if not kind.accepts(value):
            raise TypeError(f"{cls.__name__}.{name}: expected {kind}, got {_described(value)}")
        native.fset(self, value)

    setattr(cls, name, property(native.fget, set_checked, doc=native.__doc__))
