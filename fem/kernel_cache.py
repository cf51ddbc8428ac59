"""Where numba keeps hullvib's compiled kernels: a folder named by a fingerprint of the sources.

numba's own cache is checked against the source file of each compiled function only (numba
documentation, "Cache invalidation"): a kernel that inlines a function from another file (the
fused shell assembly calls the MITC4 kernels of ``elements/mitc4.py``) is loaded stale after that
other file changes. So the cache goes to ``<cache>/hullvib/numba-<fingerprint>``, where the
fingerprint is a hash of every Python source of the package: any change to any source gives a
new, empty folder, filled again on first use (or by ``hullvib warmup``); numba's index already
tells numba and Python versions apart. ``<cache>`` is ``$NUMBA_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME`` or
``~/.cache``. The newest :data:`FOLDERS_KEPT` folders are kept, older ones removed. The folder also
holds what else depends on the sources: the ahead-of-time kernel library of :mod:`hullvib.compiled`
and the command line's memo of validated cases (:func:`hullvib.case.use_validation_memo`).

:func:`configure` only sets ``NUMBA_CACHE_DIR`` (and numba's config, when numba is already
imported); it does not import numba. :func:`load_cached_kernels_without_refresh` (the command
line's) changes how numba loads from that cache.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys

FOLDERS_KEPT = 4


def source_fingerprint(roots) -> str:
    """sha1 over the relative paths and contents of the ``.py`` files under ``roots`` (12 hex digits)."""
    h = hashlib.sha1()
    for root in roots:
        for folder, dirs, files in os.walk(root):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__" and not d.startswith("."))
            for name in sorted(f for f in files if f.endswith(".py")):
                path = os.path.join(folder, name)
                h.update(os.path.relpath(path, root).encode())
                with open(path, "rb") as fh:
                    h.update(fh.read())
    return h.hexdigest()[:12]


def package_identity(*names: str) -> str:
    """Path, size and modification time of each installed package's ``__init__`` (found without
    importing it): changes whenever a package is upgraded or reinstalled, for the keys of what the
    cache folder holds."""
    import importlib.util

    parts = []
    for name in names:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            spec = None
        origin = getattr(spec, "origin", None) if spec else None
        try:
            st = os.stat(origin) if origin else None
        except OSError:
            st = None
        parts.append(f"{name}={origin}:{st.st_size}:{st.st_mtime_ns}" if st else f"{name}=absent")
    return "|".join(parts)


def cpu_identity() -> str:
    """The processor's model and instruction-set flags (``/proc/cpuinfo`` on Linux; elsewhere only
    the architecture, ``os.uname().machine``), for machine code compiled for the host processor.
    (``platform.processor()`` is not used: it runs ``uname -p`` in a child process.)"""
    import hashlib

    wanted = ("model name", "flags", "features", "cpu model", "isa")
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            lines = [ln.strip() for ln in fh.read().split("\n\n")[0].splitlines()
                     if ln.split(":")[0].strip().lower() in wanted]
    except OSError:
        lines = []
    text = "\n".join([os.uname().machine if hasattr(os, "uname") else os.name] + lines)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def keep_newest(paths, count: int, remove, keep: str | None = None) -> None:
    """Remove with ``remove`` all but the ``count`` most recently modified of ``paths`` (never
    ``keep``); paths that vanish meanwhile or cannot be removed are skipped."""
    dated = []
    for path in paths:
        try:
            dated.append((os.path.getmtime(path), path))
        except OSError:
            pass
    dated.sort(reverse=True)
    for _, old in dated[count:]:
        if old != keep:
            try:
                remove(old)
            except OSError:
                pass


def _prune(parent: str, keep: str) -> None:
    """Remove all but the newest FOLDERS_KEPT ``numba-*`` folders of ``parent`` (never ``keep``)."""
    try:
        found = [os.path.join(parent, d) for d in os.listdir(parent) if d.startswith("numba-")]
    except OSError:
        return
    keep_newest(found, FOLDERS_KEPT, lambda path: shutil.rmtree(path, ignore_errors=True), keep)


def configure(roots) -> str | None:
    """Point numba's cache at the fingerprinted folder for the sources under ``roots``; returns
    the folder, or None where no cache folder can be written (numba's default then applies)."""
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "hullvib")
    if os.path.basename(os.path.normpath(base)).startswith("numba-"):
        return base  # already configured (e.g. inherited by a child process)
    try:
        folder = os.path.join(base, "numba-" + source_fingerprint(roots))
        fresh = not os.path.isdir(folder)
        os.makedirs(folder, exist_ok=True)
        if not os.access(folder, os.W_OK):
            return None
    except OSError:
        return None
    if fresh:
        _prune(base, folder)
    os.environ["NUMBA_CACHE_DIR"] = folder
    numba = sys.modules.get("numba")
    if numba is not None:
        numba.config.CACHE_DIR = folder
    return folder


def folder() -> str | None:
    """The folder :func:`configure` chose (``NUMBA_CACHE_DIR``), or None."""
    return os.environ.get("NUMBA_CACHE_DIR") or None


def load_cached_kernels_without_refresh() -> bool:
    """Load cached kernels without first loading numba's whole compiler registry.

    numba's ``Cache.load_overload`` calls ``target_context.refresh()`` before it looks in the cache:
    that imports and installs the lowering implementations of every supported Python and numpy
    feature (``CPUContext.load_additional_registries``), 0.15-0.2 s once a process on this
    project's 2-core machine, which a kernel loaded from the cache never uses. The cached machine
    code needs numba's runtime (NRT) and the C helpers: the helpers are installed when the target
    context is made, NRT by ``rtsys.initialize``, done here, and parallel kernels bring their
    thread launch in the cache entry (``reload_init``). A miss refreshes the context as before,
    and compiling refreshes it again (numba's ``CompilerBase``).

    Applied by the command line only, for the numba releases whose ``load_overload`` has that
    shape (0.59-0.69: checked through the names its code uses); returns whether it was applied.
    """
    try:
        import numba
        from numba.core import caching
        from numba.core.runtime import rtsys
    except ImportError:
        return False
    version = tuple(int(p) for p in numba.__version__.split(".")[:2] if p.isdigit())
    original = caching.Cache.load_overload
    if getattr(original, "_hullvib_without_refresh", False):
        return True                       # applied already (a second run in the same process)
    names = getattr(getattr(original, "__code__", None), "co_names", ())
    if not ((0, 59) <= version < (0, 70) and {"refresh", "_guard_against_spurious_io_errors",
                                                 "_load_overload"} <= set(names)):
        return False

    def load_overload(self, sig, target_context):
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            loaded = self._load_overload(sig, target_context)
            if loaded is not None:
                return loaded
        target_context.refresh()  # a miss: the state numba's own path leaves before compiling
        return None

    load_overload.__doc__ = original.__doc__
    load_overload._hullvib_without_refresh = True
    caching.Cache.load_overload = load_overload
    return True
