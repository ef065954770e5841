"""Atomic file writes: write to a temporary file beside the target, then ``os.replace``.

An interrupted or failing write therefore never leaves a half-written target (an existing
target stays untouched) and never leaves the temporary file behind.
"""
from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike) -> Iterator[Path]:
    """Yield a fresh temporary path in ``target``'s directory, renamed onto ``target`` on success.

    The temporary name is hidden (leading dot) and keeps ``target``'s suffix, so writers that
    pick the format from the extension (matplotlib, imageio, ffmpeg) still work; the writer
    creates the file, with the usual permissions. On any exception, including KeyboardInterrupt,
    the temporary file is removed and the exception re-raised.
    """
    target = Path(target)
    tmp = target.with_name(f".{target.stem}-{uuid.uuid4().hex[:12]}{target.suffix}")
    try:
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
