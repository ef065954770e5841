"""Render the media of the pattern scenarios: ``media/NAME.gif`` and ``media/NAME_curves.png``.

Usage (from anywhere): ``python scenarios/make_media.py [NAME ...] [--frames 70] [--fps 15]``

Every pattern scenario in this folder (all ``*.toml`` except ``default.toml``, or the names given) is
run into a temporary run directory, its animation rendered there (GIF only), and only the GIF and the
curves plot are copied into ``media/``. A GIF larger than 2 MB is an error (lower ``--frames``).
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import rodsim
from rodsim.render import render_animation

HERE = Path(__file__).resolve().parent
MEDIA = HERE.parent / "media"
NOT_PATTERN_SCENARIOS = {"default"}
MAX_GIF_BYTES = 2 * 1024 * 1024


def pattern_scenarios() -> list[str]:
    return sorted(p.stem for p in HERE.glob("*.toml") if p.stem not in NOT_PATTERN_SCENARIOS)


def make(name: str, frames: int, fps: float, media: Path = MEDIA) -> tuple[Path, Path]:
    scene = rodsim.load_scenario(HERE / f"{name}.toml")
    result = rodsim.simulate(scene, progress=False)
    with tempfile.TemporaryDirectory(prefix=f"rodsim-media-{name}-") as tmp:
        run_dir = result.write(Path(tmp) / name)
        render_animation(run_dir, frames=frames, fps=fps, gif=True, mp4=False, progress=False)
        gif = run_dir / "animation.gif"
        if gif.stat().st_size > MAX_GIF_BYTES:
            raise SystemExit(f"{name}: GIF is {gif.stat().st_size / 1e6:.2f} MB > 2 MB; use fewer --frames")
        media.mkdir(parents=True, exist_ok=True)
        gif_out, png_out = media / f"{name}.gif", media / f"{name}_curves.png"
        shutil.copyfile(gif, gif_out)
        shutil.copyfile(run_dir / "curves.png", png_out)
    return gif_out, png_out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="scenario names (default: every pattern scenario)")
    parser.add_argument("--frames", type=int, default=70)
    parser.add_argument("--fps", type=float, default=15.0)
    args = parser.parse_args(argv)
    names = args.names or pattern_scenarios()
    for name in names:
        t0 = time.perf_counter()
        gif, png = make(name, args.frames, args.fps)
        print(f"{name}: {gif.relative_to(MEDIA.parent)} ({gif.stat().st_size / 1e6:.2f} MB), "
              f"{png.relative_to(MEDIA.parent)} ({png.stat().st_size / 1e3:.0f} kB), "
              f"{time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
