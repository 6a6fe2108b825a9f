"""Where Numba caches the kernels (``sandspin._numba_cache``): one directory per version and kernel source."""

import os
import re
import subprocess
import sys
from pathlib import Path

import numba
import pytest

from sandspin.models.diameter import _kernel as _kernel1d


def _twice(x):
    return 2 * x


def test_kernels_cache_in_a_directory_of_this_version_and_of_the_kernel_sources():
    """Numba's cache of every kernel, and of any function decorated after them, lives in
    ``<root>/sandspin/numba-<version>-<hash of the kernel files>``: an edit to any of them is a new directory."""
    from sandspin import _numba_cache
    from sandspin._version import __version__
    from sandspin.models.surface.bondclip import _kernel as _kernel2d
    from sandspin.models.surface.projection import _kernel_dual, _kernel_sweep

    if _numba_cache.CACHE_DIR is None:
        pytest.skip("no writable cache directory here: Numba's default is in use")
    root = Path(_numba_cache.__file__).parent / "models"
    assert [p.relative_to(root).as_posix() for p in _numba_cache.KERNEL_FILES] == [
        "diameter/_kernel.py",
        "surface/bondclip/_kernel.py",
        "surface/projection/_kernel_sweep.py",
        "surface/projection/_kernel_dual.py",
    ]
    # Every kernel file of the package is listed: a kernel left out would keep stale code of the others.
    assert set(_numba_cache.KERNEL_FILES) == set(root.rglob("_kernel*.py"))
    sources = [p.read_bytes() for p in _numba_cache.KERNEL_FILES]
    assert Path(_numba_cache.CACHE_DIR).name == _numba_cache.cache_key(__version__, sources)
    kernels = (
        _kernel1d.advance,
        _kernel1d.band_steps,
        _kernel2d.advance,
        _kernel2d.relax,
        _kernel2d.cone_band,
        _kernel_sweep.advance,
        _kernel_dual.project,
    )
    for kernel in kernels:
        assert Path(kernel._cache._cache_path).is_relative_to(_numba_cache.CACHE_DIR)
    assert Path(numba.njit(cache=True)(_twice)._cache._cache_path).is_relative_to(_numba_cache.CACHE_DIR)


def test_cache_key_changes_with_any_kernel_source_and_with_the_version():
    from sandspin._numba_cache import cache_key

    sources = [b"def f(x):\n    return x\n", b"y = 1\n"]
    key = cache_key("0.1.0", sources)
    assert re.fullmatch(r"numba-0\.1\.0-[0-9a-f]{12}", key)
    assert key == cache_key("0.1.0", list(sources))
    assert key != cache_key("0.1.0", [sources[0], b"y = 2\n"])
    assert key != cache_key("0.1.0", [sources[0] + sources[1], b""])  # the same text, moved to the other file
    assert key != cache_key("0.1.1", sources)
    assert cache_key("1.0.dev3+g12/ab", sources).startswith("numba-1.0.dev3+g12_ab-")


def test_cache_directory_follows_numba_cache_dir_then_xdg_then_home_and_is_none_where_unwritable(tmp_path):
    from sandspin._numba_cache import cache_dir, cache_key
    from sandspin._version import __version__

    name = cache_key(__version__, [b"x"])
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "n"), "XDG_CACHE_HOME": str(tmp_path / "x"), "HOME": str(tmp_path / "h")}
    assert cache_dir(env, [b"x"]) == str(tmp_path / "n" / "sandspin" / name)
    del env["NUMBA_CACHE_DIR"]
    assert cache_dir(env, [b"x"]) == str(tmp_path / "x" / "sandspin" / name)
    del env["XDG_CACHE_HOME"]
    assert cache_dir(env, [b"x"]) == str(tmp_path / "h" / ".cache" / "sandspin" / name)
    assert (tmp_path / "h" / ".cache" / "sandspin" / name).is_dir()
    (tmp_path / "file").write_text("")  # a file where the home should be: nothing can be made under it, even by root
    assert cache_dir({"HOME": str(tmp_path / "file")}, [b"x"]) is None
    read_only = tmp_path / "read-only"
    read_only.mkdir(mode=0o500)
    if not os.access(read_only, os.W_OK):  # (root may write anyway)
        assert cache_dir({"HOME": str(read_only)}, [b"x"]) is None


def test_an_unwritable_home_leaves_numba_default_cache_and_the_kernels_still_import(tmp_path):
    (tmp_path / "home").write_text("")  # not a directory: no cache can be made under it
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env["HOME"] = str(tmp_path / "home")
    code = (
        "import numba; before = numba.config.CACHE_DIR\n"
        "from sandspin import _numba_cache\n"
        "from sandspin.models.diameter import _kernel\n"
        "from sandspin.models.surface.bondclip import _kernel as _bondclip\n"
        "print(_numba_cache.CACHE_DIR, numba.config.CACHE_DIR == before)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["None", "True"]
