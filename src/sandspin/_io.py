"""Writing files so that each one is complete or absent, and reading back the small JSON ones."""

import contextlib
import json
import os
import tempfile


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success it becomes ``path``, on failure it is removed.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(folder / "a.txt") as tmp:
    ...     _ = pathlib.Path(tmp).write_text("done")
    >>> sorted(p.name for p in folder.iterdir())
    ['a.txt']
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".", suffix=".part", dir=folder)
    os.close(fd)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes files private; results are ordinary files
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def check_folder(name, path):
    """Refuse ``path`` (a file to write) when its folder does not exist, before any work is done.

    Examples
    --------
    >>> check_folder("out", "/no/such/folder/run.nc")
    Traceback (most recent call last):
    ...
    ValueError: out = '/no/such/folder/run.nc' is not allowed: its folder '/no/such/folder' does not exist
    """
    if path is None:
        return
    folder = os.path.dirname(os.path.abspath(os.fspath(path)))
    if not os.path.isdir(folder):
        raise ValueError(f"{name} = {os.fspath(path)!r} is not allowed: its folder {folder!r} does not exist")


def read_json(path):
    """The JSON document at ``path``, or ``{}`` where there is none yet (a record a resumed run adds to).

    Examples
    --------
    >>> read_json("/no/such/record.json")
    {}
    """
    if not os.path.exists(path):
        return {}
    with open(path) as f:
        return json.load(f)
