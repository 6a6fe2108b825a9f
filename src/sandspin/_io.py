"""Writing files so that each one is complete or absent, and reading back the small JSON ones."""

import contextlib
import glob
import json
import os
import pathlib
import tempfile


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success it becomes ``path``, on failure it is removed.

    The file is flushed to disk (``os.fsync``) before it is renamed into place, and the folder after,
    so that a result that exists survives a crash of the machine too: whoever deletes what the result
    replaces (a checkpoint) may do so once this returns. A missing folder is an error, not a typo made
    real: a command makes its output folder itself.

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
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".", suffix=".part", dir=folder)
    os.close(fd)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes files private; results are ordinary files
        _fsync(tmp)
        os.replace(tmp, path)
        _fsync(folder)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def remove_stale_parts(folder, name=None):
    """Remove from ``folder`` what killed writers left: ``atomic_path``'s ``<name>.*.part`` of the file
    ``name``, or every ``.part`` file (``name`` None). Only a writer that owns the file, or the folder,
    calls it: a kill -9 cannot tidy up after itself.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "run.nc.x1y2.part").write_text("half")
    >>> remove_stale_parts(folder, "other.nc"); sorted(p.name for p in folder.iterdir())
    ['run.nc.x1y2.part']
    >>> remove_stale_parts(folder, "run.nc"); sorted(p.name for p in folder.iterdir())
    []
    """
    pattern = "*.part" if name is None else glob.escape(name) + ".*.part"
    for stale in pathlib.Path(folder).glob(pattern):
        with contextlib.suppress(FileNotFoundError):
            stale.unlink()


def _fsync(path):
    """Flush ``path`` (a file or a folder) to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def remove_after(path, result):
    """Remove ``path`` (a checkpoint) now that ``result`` (the file it became) is written whole.

    Refuses to remove anything while ``result`` is missing: a checkpoint is the only copy of the work
    until its result is on disk.
    """
    if path is None or not os.path.exists(path):
        return
    if not os.path.isfile(result):
        raise RuntimeError(f"{result!r} is missing: the checkpoint {os.fspath(path)!r} is kept")
    os.remove(path)
    _fsync(os.path.dirname(os.path.abspath(path)))


def check_output(name, path, kind="file", value=None, what="it"):
    """Refuse ``path`` before any work unless a ``kind`` (``"file"`` or ``"folder"``) can be written there.

    A file's folder must exist and take a new file, and the path must not be a folder or anything but an
    ordinary file (a device such as ``/dev/full``). A folder may exist (and take a new file) or not yet
    (its nearest existing parent must take a new folder). Writing is tried, not inferred from permission
    bits, so read-only file systems and ``/proc`` are found too (and root's bypass of permission bits is
    no false yes). The refusal, a :class:`~sandspin._validate.ParameterError`, names ``name = value``
    (default: the path) and calls the path ``what``.

    Examples
    --------
    >>> check_output("out", "/proc/run.nc")
    Traceback (most recent call last):
    ...
    sandspin._validate.ParameterError: out = '/proc/run.nc' is not allowed: the folder '/proc' cannot be written to
    >>> import tempfile
    >>> check_output("folder", tempfile.gettempdir(), value="results", what="its index.html")
    Traceback (most recent call last):
    ...
    sandspin._validate.ParameterError: folder = 'results' is not allowed: its index.html is a folder
    """
    from ._validate import ParameterError

    if path is None:
        return
    shown = os.fspath(path) if value is None else os.fspath(value)
    allowed = (
        "a new or ordinary file in a folder that can be written to"
        if kind == "file"
        else ("a folder that can be written to, or a new one in such a folder")
    )

    def refuse(why):
        raise ParameterError(f"{name} = {shown!r} is not allowed: {why}", name, shown, allowed)

    full = os.path.abspath(os.fspath(path))
    if kind == "file":
        if os.path.isdir(full):
            refuse(f"{what} is a folder")
        if os.path.lexists(full) and not os.path.isfile(full):
            refuse(f"{what} exists and is not an ordinary file")
        folder = os.path.dirname(full)
        if not os.path.isdir(folder):
            refuse(f"the folder {folder!r} does not exist")
    else:
        if os.path.lexists(full) and not os.path.isdir(full):
            refuse(f"{what} exists and is not a folder")
        folder = full
        while not os.path.isdir(folder):
            folder = os.path.dirname(folder)
    if not _writable(folder):
        refuse(f"{what} cannot be written to" if folder == full else f"the folder {folder!r} cannot be written to")


def _writable(folder):
    """True when a file can be made in ``folder`` (tried, then removed)."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".sandspin-probe.", dir=folder)
    except OSError:
        return False
    os.close(fd)
    os.remove(probe)
    return True


def free_space(path):
    """The room left on the disk of ``path``'s folder, in words (``'64 KiB'``), or ``'unknown'``."""
    from .budget import human

    try:
        stat = os.statvfs(os.path.dirname(os.path.abspath(os.fspath(path))))
    except OSError:
        return "unknown"
    return human(stat.f_bavail * stat.f_frsize)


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
