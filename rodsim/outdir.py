"""Where a command may write: the one policy for run directories, sweep directories and animations.

A command never deletes or overwrites a file it did not create. Every directory rodsim writes holds a
marker, :data:`MARKER` (``.rodsim.json``: ``{"kind": "run" | "sweep" | "branches", "files": [names
rodsim wrote there]}``), and only a marked directory is treated as rodsim's own.

* Run directory (``rodsim run --out DIR``, :meth:`rodsim.Result.write`): written when DIR does not exist
  or is empty; replaced when it holds a previous run and nothing else (only the files its marker lists);
  any other existing path is refused, unless ``replace`` (``--replace``) is given for a directory. Never,
  even with ``replace``: a directory that holds an input of the run (the scenario file), or the current
  directory or one of its parents. The new run is built in a hidden staging directory beside DIR and
  renamed to DIR only when complete; the previous run is removed after that, file by file.
* Branches directory (``rodsim branches --out DIR``, :func:`rodsim.continuation.write_branches`): as a
  run directory, of its own kind (a run directory is not replaced by branches, nor the reverse).
* Sweep directory (``rodsim sweep --out DIR``): created (or an empty one taken) and marked; a marked
  sweep directory is reused, so a sweep resumes; any other non-empty path is refused.
* Animation (``rodsim animate DIR``): only into a marked run directory, and a file that exists there is
  overwritten only when the marker lists it (rodsim wrote it).
"""
from __future__ import annotations

import contextlib
import json
import os
import shutil
import uuid
from collections.abc import Iterable, Iterator
from pathlib import Path

MARKER = ".rodsim.json"
RUN, SWEEP, BRANCHES = "run", "sweep", "branches"


class OutputError(ValueError):
    """A path a command may not write (or cannot); ``path`` as the user gave it, ``reason`` says why and
    how to proceed."""

    def __init__(self, path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason = str(path), reason


def read_marker(directory) -> dict | None:
    """The marker of ``directory`` (``{"kind", "files"}``), or None if it has no readable one."""
    try:
        marker = json.loads((Path(directory) / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(marker, dict) or marker.get("kind") not in (RUN, SWEEP, BRANCHES):
        return None
    files = marker.get("files")
    marker["files"] = [f for f in files if isinstance(f, str)] if isinstance(files, list) else []
    return marker


def write_marker(directory, kind: str, files: Iterable[str]) -> None:
    """Mark ``directory`` as rodsim's (atomically: a temporary file renamed onto the marker)."""
    from . import __version__

    path = Path(directory) / MARKER
    tmp = path.with_name(f"{MARKER}.{uuid.uuid4().hex[:8]}.tmp")
    tmp.write_text(json.dumps({"kind": kind, "rodsim": __version__, "files": sorted(set(files))}) + "\n",
                   encoding="utf-8")
    os.replace(tmp, path)


def _foreign(directory: Path, marker: dict | None) -> list[str]:
    """Entries of ``directory`` that its marker does not list (all of them if it has no marker)."""
    own = set(marker["files"]) | {MARKER} if marker else set()
    return sorted(p.name for p in directory.iterdir() if p.name not in own)


def _holds(directory: Path, path: Path) -> bool:
    return path.is_relative_to(directory)


def check_run_dir(out, inputs: Iterable = (), replace: bool = False, kind: str = RUN) -> Path:
    """The resolved path a run (or a directory of another ``kind`` written as one, BRANCHES) may be
    written to, or :class:`OutputError` (see the module docstring).

    ``inputs``: the files the run reads (a directory holding one is never replaced)."""
    target = Path(os.path.abspath(out)).resolve()
    if _holds(target, Path.cwd().resolve()):
        raise OutputError(out, "is the current directory or one of its parents; give the path of a new directory")
    for path in inputs:
        if _holds(target, Path(os.path.abspath(path)).resolve()):
            raise OutputError(out, f"holds the input {path}, which a run never replaces; give another path")
    if not target.exists():
        return target
    if not target.is_dir():
        raise OutputError(out, "exists and is not a directory; give another path")
    marker = read_marker(target)
    is_own = marker is not None and marker["kind"] == kind
    foreign = _foreign(target, marker if is_own else None)
    if foreign and not replace:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        what = "holds files rodsim did not write" if is_own else f"is not a rodsim {kind} directory"
        raise OutputError(out, f"{what} ({shown}); give another path, or pass --replace to replace the directory "
                               "and everything in it")
    return target


def _stage(target: Path, out) -> Path:
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        stage = target.with_name(f".{target.name}.incomplete-{uuid.uuid4().hex[:12]}")
        stage.mkdir()                  # a fresh name (never an existing directory), the usual permissions
        return stage
    except OSError as exc:
        raise OutputError(out, f"cannot create the directory: {exc.strerror}") from None


def _remove_run(directory: Path, marker: dict | None) -> None:
    """Delete a run directory moved aside: its marked files one by one (everything when it is not only
    a run, which only ``replace`` lets through)."""
    if marker is None or _foreign(directory, marker):
        shutil.rmtree(directory)
        return
    for name in [*marker["files"], MARKER]:
        (directory / name).unlink(missing_ok=True)
    directory.rmdir()


@contextlib.contextmanager
def staged_run_dir(out, inputs: Iterable = (), replace: bool = False, kind: str = RUN) -> Iterator[Path]:
    """Yield an empty staging directory for a run (or a directory of another ``kind``); on success mark
    it (listing the files it holds) and rename it to ``out``, replacing a previous one of its kind there
    (see :func:`check_run_dir`). On any exception the staging directory is removed and ``out`` is
    untouched."""
    inputs = list(inputs)
    target = check_run_dir(out, inputs, replace, kind)
    stage = _stage(target, out)
    try:
        yield stage
        write_marker(stage, kind, (p.name for p in stage.iterdir()))
        target = check_run_dir(out, inputs, replace, kind)      # again: DIR may have changed meanwhile
        if not target.exists():
            os.replace(stage, target)
            return
        marker = read_marker(target)
        aside = target.with_name(f".{target.name}.old-{uuid.uuid4().hex[:8]}")
        os.replace(target, aside)
        try:
            os.replace(stage, target)
        except BaseException:
            os.replace(aside, target)                      # the previous run back in its place
            raise
        _remove_run(aside, marker if marker is not None and marker["kind"] == kind else None)
    except OSError as exc:
        shutil.rmtree(stage, ignore_errors=True)
        raise OutputError(out, f"cannot write the run directory: {exc.strerror}") from None
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise


def prepare_sweep_dir(out) -> Path:
    """Create (or take an empty) sweep directory and mark it, or reuse a marked one (resume); any other
    existing path is :class:`OutputError`. Returns the path."""
    target = Path(out)
    if target.exists() and not target.is_dir():
        raise OutputError(out, "exists and is not a directory; give another path")
    if target.is_dir():
        marker = read_marker(target)
        if marker is not None and marker["kind"] == SWEEP:
            return target
        if any(target.iterdir()):
            raise OutputError(out, "is a non-empty directory that is not a rodsim sweep directory "
                                   f"(no {MARKER} of kind sweep); give a new or empty directory")
    try:
        target.mkdir(parents=True, exist_ok=True)
        write_marker(target, SWEEP, ["points", "results.csv"])
    except OSError as exc:
        raise OutputError(out, f"cannot create the sweep directory: {exc.strerror}") from None
    return target


def claim_run_files(run_dir, names: Iterable[str]) -> None:
    """Allow rodsim to write ``names`` into the run directory ``run_dir``: it must be marked as a run,
    and each name that exists there must be listed in its marker. The names are added to the marker
    before anything is written (an interrupted write leaves a listed name that does not exist)."""
    run_dir = Path(run_dir)
    marker = read_marker(run_dir)
    if marker is None or marker["kind"] != RUN:
        raise OutputError(run_dir, f"is not a run directory written by rodsim (no {MARKER} of kind run); "
                                   "write one with rodsim run SCENARIO --out DIR")
    names = list(names)
    theirs = [n for n in names if (run_dir / n).exists() and n not in marker["files"]]
    if theirs:
        raise OutputError(run_dir, f"holds {', '.join(theirs)}, which rodsim did not write; move it away "
                                   "or animate another run directory")
    try:
        write_marker(run_dir, RUN, [*marker["files"], *names])
    except OSError as exc:
        raise OutputError(run_dir, f"cannot write there: {exc.strerror}") from None
