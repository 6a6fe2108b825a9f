"""Where Numba caches the compiled kernels: one directory per package version and kernel source.

Numba keys the on-disk cache of a function by its own file's time stamp and
size only. The cache of a function is therefore not refreshed when a
function it calls from *another* file changes: ``bondclip._kernel``'s cached
``advance`` holds the compiled ``diameter._kernel._relax_range`` and the 2D
``line_band`` overload, and would keep running the old ones after
``diameter._kernel.py`` is edited. Importing this module, which every kernel module
does before any ``@njit(cache=True)`` decoration, points
``numba.config.CACHE_DIR`` at ::

    <root>/sandspin/numba-<version>-<hash>

``root``: ``$NUMBA_CACHE_DIR`` if the user set it, else ``$XDG_CACHE_HOME``,
else ``~/.cache``; ``version``: ``sandspin.__version__``; ``hash``: 12 hex
digits of SHA-256 over the bytes of every file in :data:`KERNEL_FILES`. Any
edit to a kernel file, or another version, gives another directory and so a
fresh compilation. Old directories are never read again and may be deleted
(``<root>/sandspin``).

Only the kernel files are hashed. ``sandspin/kinks.py`` also has a cached
function, but it is imported before the kernels (so it is decorated before
this module sets the directory and Numba keeps its cache beside the source,
in ``__pycache__``) and it calls nothing from another file, so Numba's own
stamp of that file is enough for it.

The setting is process-wide: any function decorated with ``cache=True``
after the first import of a kernel, in any package, caches under this
directory too (harmless: each keeps its own index, keyed by its own source).
Numba reads ``CACHE_DIR`` when a function is decorated, so functions already
decorated are not moved.

:data:`CACHE_DIR` is the directory in use, or ``None`` where it could not be
made writable (a read-only home, no home at all): then Numba's default is
left alone (``$NUMBA_CACHE_DIR`` if set, else ``__pycache__`` beside the
sources, else ``~/.cache/numba``), where the stale-cache hazard above
remains; delete the ``*.nbi``/``*.nbc`` files there after editing a kernel.
"""

import hashlib
import os
import re
import tempfile
from pathlib import Path

import numba

from ._version import __version__

#: The files whose compiled functions may hold one another's code (hashed into the directory's name).
KERNEL_FILES = tuple(
    Path(__file__).parent / "models" / path
    for path in (
        "diameter/_kernel.py",
        "surface/bondclip/_kernel.py",
        "surface/projection/_kernel_sweep.py",
        "surface/projection/_kernel_dual.py",
    )
)


def cache_key(version, sources):
    """``numba-<version>-<hash>``: the name of the cache directory of these source texts (bytes).

    Each source enters with its length, so moving text from one file to the
    next changes the hash too; characters of ``version`` that are unsafe in
    a file name become ``_``.
    """
    digest = hashlib.sha256()
    for source in sources:
        digest.update(len(source).to_bytes(8, "little"))
        digest.update(source)
    safe_version = re.sub(r"[^A-Za-z0-9.+-]", "_", str(version))
    return f"numba-{safe_version}-{digest.hexdigest()[:12]}"


def cache_root(environ=None):
    """The directory under which ``sandspin/numba-…`` lives (see the module's docstring), or ``None``."""
    environ = os.environ if environ is None else environ
    if environ.get("NUMBA_CACHE_DIR"):
        return Path(environ["NUMBA_CACHE_DIR"])
    if environ.get("XDG_CACHE_HOME"):
        return Path(environ["XDG_CACHE_HOME"])
    home = environ.get("HOME") or os.path.expanduser("~")
    return None if home.startswith("~") else Path(home) / ".cache"  # "~": no home directory known


def cache_dir(environ=None, sources=None):
    """The writable cache directory of this version and these kernel sources, made if missing; ``None`` if it
    cannot be made or written (then the caller leaves Numba's default alone).

    ``sources`` defaults to the bytes of :data:`KERNEL_FILES`; ``environ`` to ``os.environ``.
    """
    root = cache_root(environ)
    if root is None:
        return None
    try:
        if sources is None:
            sources = [path.read_bytes() for path in KERNEL_FILES]
        path = root / "sandspin" / cache_key(__version__, sources)
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()  # writable? (as Numba checks its own locations)
    except OSError:
        return None
    return str(path)


#: The directory Numba caches the kernels in, or ``None`` where Numba's default was left alone.
CACHE_DIR = cache_dir()
if CACHE_DIR is not None:
    numba.config.CACHE_DIR = CACHE_DIR
