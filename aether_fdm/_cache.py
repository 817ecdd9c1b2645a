"""Where numba caches the compiled kernels."""

import hashlib
import os


def source_digest(version):
    """A digest of the package's own Python sources: numba's cache checks a kernel's own file
    but not the functions it calls from other modules, so the cache folder is keyed by all
    of them and an edit anywhere compiles afresh (about a millisecond to compute)."""
    h = hashlib.sha256(version.encode())
    root = os.path.dirname(__file__)
    for folder, dirs, files in sorted(os.walk(root)):
        dirs.sort()
        for name in sorted(files):
            if name.endswith(".py"):
                with open(os.path.join(folder, name), "rb") as f:
                    h.update(f.read())
    return h.hexdigest()[:12]


def numba_cache_dir(version):
    """``$XDG_CACHE_HOME/aether_fdm/numba-<version>-<source digest>`` (default ~/.cache)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")
    return os.path.join(base, "aether_fdm", f"numba-{version}-{source_digest(version)}")
