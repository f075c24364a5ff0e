"""The on-disk cache of finished results: where it is, its keys, atomic writes.

Layout: one directory (``--cache``, else ``$RINGVESICLE_CACHE``, else
``./.ringvesicle-cache``) holding JSON files.  A writer writes a temporary file
in the same directory and renames it into place (``os.replace``), so a reader
sees the old file or the whole new one and needs no lock; two writers of one
key leave one complete file.  A key is a hash of what was asked, the package
version and a digest of the code that computes it (``code_digest``): an edit
to the solver invalidates cached results even without a version bump.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import pathlib
import tempfile

from .version import __version__

CACHE_ENV = "RINGVESICLE_CACHE"
DEFAULT_CACHE = ".ringvesicle-cache"

_PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[2]
# The computing code: every module of these packages except these folders (the command
# line's text and the benchmark do not change a cached number).
_DIGESTED = ("numerics", "asymptotics")
_NOT_DIGESTED = ("numerics/cli", "numerics/tools/bench")


def root(cache_dir=None) -> pathlib.Path:
    """The cache directory: ``cache_dir``, else $RINGVESICLE_CACHE, else ./.ringvesicle-cache."""
    return pathlib.Path(cache_dir or os.environ.get(CACHE_ENV) or DEFAULT_CACHE)


def writable_dir(path) -> bool:
    """True if a file can be created in the directory ``path`` (a probe file, removed
    at once: permission bits do not tell, e.g. /proc is "writable" for root)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=path, prefix=".ringvesicle-probe.")
    except OSError:
        return False
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(tmp)
    return True


def prepare(path) -> pathlib.Path:
    """Create the directory ``path`` if needed and check that files can be written in it;
    ``PermissionError`` (an ``OSError``) if not.  Called before computing anything."""
    path = pathlib.Path(path)
    path.mkdir(parents=True, exist_ok=True)
    if not writable_dir(path):
        raise PermissionError(f"directory {str(path)!r} is not writable")
    return path


def atomic_write(path, text: str) -> None:
    """Write ``text`` to ``path`` so that a reader sees the old file or the whole new one."""
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def read_json(path):
    """The JSON stored at ``path``, or None when there is none (or it cannot be read)."""
    try:
        return json.loads(pathlib.Path(path).read_text())
    except (OSError, ValueError):
        return None


@functools.cache
def code_digest() -> str:
    """A digest of the computing code (the sources of ``numerics`` and ``asymptotics``
    but the command line and the benchmark)."""
    h = hashlib.sha256()
    for package in _DIGESTED:
        for f in sorted((_PACKAGE_ROOT / package).rglob("*.py")):
            rel = f.relative_to(_PACKAGE_ROOT).as_posix()
            if not any(rel.startswith(d + "/") for d in _NOT_DIGESTED):
                h.update(rel.encode())
                h.update(f.read_bytes())
    return h.hexdigest()[:16]


def source_digest(*files) -> str:
    """A digest of further source files (a script's own code, e.g. the figure code)."""
    h = hashlib.sha256()
    for f in files:
        h.update(pathlib.Path(f).read_bytes())
    return h.hexdigest()[:16]


def key(what: str, fields: dict, sources=(), length: int = 24) -> str:
    """The cache key of one result: ``what`` it is, the inputs ``fields`` (JSON-able; reals
    as text), the package version, the code digest and that of ``sources``."""
    blob = json.dumps({"what": what, "fields": fields, "v": __version__,
                       "code": code_digest(), "sources": source_digest(*sources)},
                      sort_keys=True, default=repr)
    return hashlib.sha256(blob.encode()).hexdigest()[:length]
