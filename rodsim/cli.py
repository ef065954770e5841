"""Command line: ``rodsim run SCENARIO --out DIR [--set k=v ...] [--animate]``, ``rodsim animate DIR`` and
``rodsim sweep SWEEP --out DIR [--workers N] [--scheduler ADDRESS]``."""
from __future__ import annotations

import argparse
import signal
import sys
import threading

from .errors import RelaxationError, ScenarioError


def _run(args) -> int:
    from .scenario import load_scenario
    from .solver import simulate

    scene = load_scenario(args.scenario, args.set)
    result = simulate(scene, progress=not args.quiet, stop=_STOP.is_set)
    _check_stop()
    out = result.write(args.out)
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


def _sweep(args) -> int:
    from .sweep import run_sweep

    info = run_sweep(args.sweep, args.out, workers=args.workers, scheduler=args.scheduler, progress=not args.quiet)
    print(f"{info['table']}: {info['points']} points ({info['ok']} ok, {info['failed']} failed), "
          f"{info['computed']} computed now, {info['skipped']} already done", file=sys.stderr)
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rodsim", description="Elastic rod pushed through a channel into a friction clamp.")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate a scenario and write its run directory")
    run.add_argument("scenario", help="scenario TOML file")
    run.add_argument("--out", required=True, help="output directory (written completely or not at all)")
    run.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override a scenario value (repeatable)")
    run.add_argument("--animate", action="store_true", help="also render animation.gif and animation.mp4")
    run.add_argument("--frames", type=int, default=None, help="animation frames (default: every step, at most 300)")
    run.add_argument("--fps", type=float, default=20.0, help="animation frames per second")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_run)
    anim = sub.add_parser("animate", help="render a saved run directory to animation.gif and animation.mp4")
    anim.add_argument("run_dir")
    anim.add_argument("--frames", type=int, default=None)
    anim.add_argument("--fps", type=float, default=20.0)
    anim.add_argument("--quiet", action="store_true")
    anim.set_defaults(func=_animate)
    sweep = sub.add_parser("sweep", help="run (or resume) a parameter sweep and write DIR/results.csv")
    sweep.add_argument("sweep", help="sweep TOML file (base, [grid], [[points]])")
    sweep.add_argument("--out", required=True, help="output directory (points/ kept as they finish; results.csv)")
    sweep.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on a Dask distributed scheduler (needs the 'cluster' extra)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(func=_sweep)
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
    return 130


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    _STOP.clear()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
        signal.signal(signal.SIGINT, _terminate)
    if getattr(args, "frames", None) is not None and args.frames < 1:
        print("rodsim: error: --frames must be >= 1", file=sys.stderr)
        return 2
    try:
        return args.func(args)
    except ScenarioError as exc:
        print(f"rodsim: scenario error: {exc}", file=sys.stderr)
        return 2
    except RelaxationError as exc:
        print(f"rodsim: relaxation failed: {exc}; nothing was written", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        return _interrupted()
    except SystemError:
        # a signal that lands while a Numba kernel returns surfaces as SystemError
        if _STOP.is_set():
            return _interrupted()
        raise
    except (FileNotFoundError, ValueError) as exc:
        print(f"rodsim: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
