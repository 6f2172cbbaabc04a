"""The one exception preprocessing raises for bad input."""


class PreprocessError(Exception):
    """Bad input to preprocessing: one clear message naming the object at fault.

    ``obj`` is the name of the geometry, operation or file the message is about (``None``
    when the message concerns the scene as a whole). The CLI prints ``str(err)`` and exits
    with status 2; nothing is written.
    """

    def __init__(self, message: str, obj: str | None = None):
        self.obj = obj
        super().__init__(f"{obj}: {message}" if obj else message)


def fmt(v, digits: int = 6) -> str:
    """A point or vector for a message: ``(1.5, 0, 0.25)``, plain numbers, no numpy reprs."""
    import numpy as np

    a = np.atleast_1d(np.asarray(v, dtype=float))
    return "(" + ", ".join(f"{x:.{digits}g}" for x in a) + ")"


def where_file(path) -> str:
    """A file name for a message: ``'weir.stl'``, and the folder it was looked for in when
    the name is relative (scene.py runs in its study folder; a script may run elsewhere)."""
    import os

    path = os.fspath(path)
    if os.path.isabs(path):
        return repr(path)
    return f"{path!r} (looked for in {os.getcwd()})"
