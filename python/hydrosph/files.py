"""File helpers shared by the sub-packages."""

from __future__ import annotations

import os


def give_plain_mode(path: str | os.PathLike, directory: bool = False) -> None:
    """Gives ``path`` the mode a plain open() or mkdir() would have made (0666 or 0777
    less the umask). Files are written under a temporary name and renamed into place, and
    tempfile's mkstemp and mkdtemp make them 0600 and 0700, which the rename keeps: case
    files, XDMF indexes, metrics and reports are read by colleagues and by other accounts'
    jobs too."""
    umask = os.umask(0)  # the only way to read it: set, then put back at once
    os.umask(umask)
    os.chmod(path, (0o777 if directory else 0o666) & ~umask)
