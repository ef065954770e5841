"""Command line: ``rodsim run SCENARIO --out DIR [--set k=v ...] [--animate] [--replace]``,
``rodsim animate DIR``, ``rodsim sweep SWEEP --out DIR [--workers N] [--scheduler ADDRESS]`` and
``rodsim branches SCENARIO --out DIR [--set k=v ...] [--replace]``.

Output directories follow rodsim.outdir: a run replaces only a previous run directory (``--replace``
for any other directory, never one holding the scenario), a sweep resumes only a sweep directory,
an animation goes only into a run directory.

Exit status: 0 done; 2 bad input (an option, a scenario or sweep file, an output path that may not be
written); 3 ``run``: a relaxation failed, or ``branches``: the continuation failed, nothing written;
4 ``sweep``: some points failed (their rows in results.csv say why, the others are complete);
5 ``sweep``: every point failed; 130 interrupted (SIGINT, SIGTERM), nothing half-written.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import signal
import sys
import threading
from pathlib import Path

from .errors import ContinuationError, RelaxationError, ScenarioError
from .outdir import OutputError
from .render.animation import MAX_DEFAULT_FRAMES, MAX_FPS, MAX_FRAMES, MIN_FPS

EXIT_INPUT, EXIT_RELAXATION, EXIT_SOME_FAILED, EXIT_ALL_FAILED, EXIT_INTERRUPTED = 2, 3, 4, 5, 130


def _run(args) -> int:
    from .outdir import check_run_dir
    from .scenario import load_scenario
    from .solver import simulate

    scene = load_scenario(args.scenario, args.set)
    check_run_dir(args.out, [args.scenario], args.replace)       # refused now, not after the run
    result = simulate(scene, progress=not args.quiet, stop=_STOP.is_set)
    _check_stop()
    result = dataclasses.replace(result, name=Path(args.scenario).stem)
    out = result.write(args.out, inputs=[args.scenario], replace=args.replace)
    stats, times = result.solver_stats, result.timings
    print(f"{out}: {stats['load_steps']} load steps, {stats['iterations_per_step']:.0f} iterations/step, "
          f"compile {times['compile_s']:.2f} s, solve {times['solve_s']:.2f} s", file=sys.stderr)
    if args.animate:
        _check_stop()
        _animate(argparse.Namespace(run_dir=out, frames=args.frames, fps=args.fps, quiet=args.quiet))
    return 0


def _animate(args) -> int:
    from .render import render_animation

    paths = render_animation(args.run_dir, frames=args.frames, fps=args.fps, progress=not args.quiet)
    for p in paths:
        print(p, file=sys.stderr)
    return 0


def _branches(args) -> int:
    from .continuation import trace_branches, write_branches
    from .outdir import BRANCHES, check_run_dir
    from .scenario import load_scenario

    scene = load_scenario(args.scenario, args.set)
    check_run_dir(args.out, [args.scenario], args.replace, BRANCHES)       # refused now, not after tracing
    res = trace_branches(scene)
    _check_stop()
    out = write_branches(res, args.out, inputs=[args.scenario], replace=args.replace)
    stable = int(sum(bool(s) for s in res.stable))
    print(f"{out}: {len(res.branches)} branches, {res.branch.size} points ({stable} stable), "
          f"to Delta_lA = {scene.loading.feed:g}", file=sys.stderr)
    return 0


def _sweep(args) -> int:
    from .sweep import run_sweep

    info = run_sweep(args.sweep, args.out, workers=args.workers, scheduler=args.scheduler, progress=not args.quiet)
    print(f"{info['table']}: {info['points']} points ({info['ok']} ok, {info['failed']} failed), "
          f"{info['computed']} computed now, {info['skipped']} already done", file=sys.stderr)
    if info["failed"] == 0:
        return 0
    if info["ok"] == 0:
        print(f"rodsim: every point of the sweep failed; the error of each is in {info['table']}", file=sys.stderr)
        return EXIT_ALL_FAILED
    print(f"rodsim: {info['failed']} of {info['points']} points failed; their errors are in {info['table']}",
          file=sys.stderr)
    return EXIT_SOME_FAILED


def _bounded(convert, low, high, what: str):
    """An argparse type: ``convert(text)`` within [low, high] (nan is not); the message says which
    values are allowed (argparse prefixes the option's name)."""
    def parse(text):
        try:
            value = convert(text)
        except (ValueError, OverflowError):
            value = None
        if value is None or not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return value
    return parse


_FRAMES = _bounded(int, 1, MAX_FRAMES, f"a whole number of frames from 1 to {MAX_FRAMES}")
_FPS = _bounded(float, MIN_FPS, MAX_FPS, f"frames per second, a number from {MIN_FPS:g} to {MAX_FPS:g}")
_WORKERS = _bounded(int, 1, math.inf, "a whole number of worker processes >= 1")


def _add_animation_options(parser, frames_help: str):
    parser.add_argument("--frames", type=_FRAMES, default=None, help=f"{frames_help}; 1 to {MAX_FRAMES}")
    parser.add_argument("--fps", type=_FPS, default=20.0,
                        help=f"animation frames per second, {MIN_FPS:g} to {MAX_FPS:g} (default: 20)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(prog="rodsim", description="Elastic rod pushed through a channel into a friction clamp.")
    parser.add_argument("--version", action="version", version=f"rodsim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate a scenario and write its run directory")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", required=True, metavar="DIR",
                     help="run directory to write (completely or not at all); an existing one is replaced "
                          "only if it holds a previous run and nothing else")
    run.add_argument("--replace", action="store_true",
                     help="replace DIR even if it is not a previous run directory (never one holding the scenario)")
    run.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override a scenario value (repeatable)")
    run.add_argument("--animate", action="store_true", help="also render animation.gif and animation.mp4")
    _add_animation_options(run, f"animation frames (default: every step, at most {MAX_DEFAULT_FRAMES})")
    run.set_defaults(func=_run, path_option="--out")
    anim = sub.add_parser("animate", help="render a saved run directory to animation.gif and animation.mp4",
                          description="Render a run directory written by 'rodsim run' to animation.gif and "
                                      "animation.mp4 in it (the rod in its channel above, the curves below).")
    anim.add_argument("run_dir", metavar="RUN_DIR", help="run directory written by 'rodsim run'")
    _add_animation_options(anim, f"frames, load steps sampled evenly (default: every step, at most {MAX_DEFAULT_FRAMES})")
    anim.set_defaults(func=_animate, path_option="RUN_DIR")
    sweep = sub.add_parser("sweep", help="run (or resume) a parameter sweep and write DIR/results.csv")
    sweep.add_argument("sweep", help="sweep TOML file (base, [grid], [[points]])")
    sweep.add_argument("--out", required=True, metavar="DIR",
                       help="sweep directory: new, empty, or a previous sweep's (resumed: its finished points are kept)")
    sweep.add_argument("--workers", type=_WORKERS, default=None, help="local worker processes, >= 1 (default: all cores)")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on a Dask distributed scheduler (needs the 'cluster' extra)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(func=_sweep, path_option="--out")
    branches = sub.add_parser("branches", help="trace every equilibrium branch, stable or not, and write DIR",
                              description="Trace every equilibrium branch reachable from the straight rod up to "
                                          "loading.feed (frictionless walls; B not slipping) by continuation, and "
                                          "write branches.csv, branches.npz, summary.json and bifurcation.png to DIR.")
    branches.add_argument("scenario", help="scenario TOML file")
    branches.add_argument("--out", required=True, metavar="DIR",
                          help="directory to write (completely or not at all); an existing one is replaced only "
                               "if it holds previous branches and nothing else")
    branches.add_argument("--replace", action="store_true",
                          help="replace DIR even if it is not a previous branches directory (never one holding "
                               "the scenario)")
    branches.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                          help="override a scenario value (repeatable)")
    branches.set_defaults(func=_branches, path_option="--out")
    return parser


_STOP = threading.Event()


def _terminate(signum, frame):
    """SIGINT and SIGTERM end a run like Ctrl-C, with nothing half-written. The request is also
    remembered: Python swallows a KeyboardInterrupt raised inside a finalizer, so the load loop and
    the steps after it check the flag too."""
    _STOP.set()
    raise KeyboardInterrupt


def _check_stop():
    if _STOP.is_set():
        raise KeyboardInterrupt


def _interrupted() -> int:
    print("\nrodsim: interrupted; no output written", file=sys.stderr)
    return EXIT_INTERRUPTED


def _error(text: str) -> int:
    print(f"rodsim: error: {text}", file=sys.stderr)
    return EXIT_INPUT


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    _STOP.clear()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
        signal.signal(signal.SIGINT, _terminate)
    try:
        return args.func(args)
    except ScenarioError as exc:
        print(f"rodsim: scenario error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except RelaxationError as exc:
        print(f"rodsim: relaxation failed: {exc}; nothing was written", file=sys.stderr)
        return EXIT_RELAXATION
    except ContinuationError as exc:
        print(f"rodsim: {exc}; nothing was written", file=sys.stderr)
        return EXIT_RELAXATION
    except KeyboardInterrupt:
        return _interrupted()
    except SystemError:
        # a signal that lands while a Numba kernel returns surfaces as SystemError
        if _STOP.is_set():
            return _interrupted()
        raise
    except OutputError as exc:
        return _error(f"{args.path_option} {exc}")
    except OSError as exc:
        return _error(f"{exc.filename}: {exc.strerror}" if exc.filename else str(exc))
    except ValueError as exc:
        return _error(str(exc))


if __name__ == "__main__":
    sys.exit(main())
