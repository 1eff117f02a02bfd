"""An output folder that appears whole or not at all.

``with atomic_directory(out) as tmp:`` writes into a hidden sibling folder; only when the block
finishes without an exception does it replace ``out`` (an earlier result is moved aside first
and deleted after the swap). A failure leaves ``out`` exactly as it was and no partial files.

Deprecated: it replaces whatever ``out`` is (a user's folder, the current directory). New code
uses ``exotraj.export.output_folder`` (``prepare_output`` before computing, then
``target.write()``), which replaces only exotraj's own unmodified outputs; callers move to it.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_directory"]


@contextmanager
def atomic_directory(out_dir: str | os.PathLike[str]) -> Iterator[Path]:
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    tmp.chmod(0o755)
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
        old.rmdir()
        os.replace(out, old)
    try:
        os.replace(tmp, out)
    except BaseException:
        if old is not None:
            os.replace(old, out)
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
