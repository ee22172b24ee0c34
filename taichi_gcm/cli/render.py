"""``taichi-gcm render``: crack maps, plots, animation and ParaView files of a run.

``main(argv)`` takes the arguments after ``render``::

    taichi-gcm render RUN_DIR [--views front,side,top,iso,cut] [--size 1200x900]
                      [--plots] [--animate] [--frames 30] [--vtk] [--failure] [--out DIR]

With none of --views/--plots/--animate/--vtk it writes all crack views and the plots.
Outputs go to ``--out`` (default RUN_DIR): ``crack_<view>.png``, ``stress_strain.png``
or ``load_displacement.png``, ``crack_counts.png``, ``crack_growth.gif`` (and
``crack_growth.mp4`` when imageio-ffmpeg is installed), ``vtk/crack_growth.pvd``.

Bad input raises an ``InputError`` (a bad run directory: ``taichi_gcm.errors.RunDirError``, from
the run directory's reader; a bad argument: ``render.errors.RenderInputError``; each also a
``FileNotFoundError`` or ``ValueError``) naming the file or argument; the main CLI maps it to
exit code 2. Every argument and every run file the requested outputs read is checked, and ``--out`` too,
before anything is drawn or any directory made. Argparse lives here and nowhere else in
``render``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from taichi_gcm.render.errors import RenderArgumentError
from taichi_gcm.labtests import LAB_TESTS
from taichi_gcm.rundir.reader import (list_snapshots, read_cracks, read_history, read_particles, read_result, read_snapshot,
                                      require_run_dir)
from taichi_gcm.render.views import VIEWS

SIZE_PX = (16, 8192)          # each side of an image, px
MAX_FRAMES = 1000             # animation frames (every frame is held in memory)


class _Parser(argparse.ArgumentParser):
    """argparse that raises RenderArgumentError (one line) instead of printing usage and exiting."""

    def error(self, message):
        raise RenderArgumentError(message)


def parse_size(text: str) -> tuple[int, int]:
    """``"WIDTHxHEIGHT"`` -> (width, height) px, each in SIZE_PX; ``RenderArgumentError`` otherwise."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise RenderArgumentError(f"--size must look like 1200x900, got {text!r}")
    width, height = int(parts[0]), int(parts[1])
    lo, hi = SIZE_PX
    if not (lo <= width <= hi and lo <= height <= hi):
        raise RenderArgumentError(f"--size {text}: width and height must be in [{lo}, {hi}] px")
    return width, height


def parse_frames(frames: int) -> int:
    """The animation frame count if it is in [2, MAX_FRAMES]; ``RenderArgumentError`` otherwise."""
    if not 2 <= frames <= MAX_FRAMES:
        raise RenderArgumentError(f"--frames must be in [2, {MAX_FRAMES}], got {frames}")
    return frames


def parse_until(text: str | None):
    """None, ``"peak"`` or a step number >= 0 (int); ``RenderArgumentError`` otherwise."""
    if text is None or text == "peak":
        return text
    if text.strip().isdigit():
        return int(text)
    raise RenderArgumentError(f"--until must be 'peak' or a step number >= 0, got {text!r}")


def check_out_dir(out_dir) -> Path:
    """``out_dir`` as a Path if a directory can be written there (taichi_gcm.rundir.paths)."""
    from taichi_gcm.rundir.paths import out_problem
    why = out_problem(out_dir, "dir")
    if why is not None:
        raise RenderArgumentError(f"--out {str(out_dir)!r}: {why}" if not str(out_dir).strip()
                                  else f"--out {out_dir}: {why}")
    return Path(out_dir)


def check_run_files(run_dir: Path, views, plots: bool, animate: bool, vtk: bool, until) -> None:
    """Read and check every run file the requested outputs need (a RunDirError
    naming the file otherwise), so nothing is drawn from a run that cannot be drawn."""
    read_result(run_dir, LAB_TESTS, geometry=True)
    if views or animate:
        read_cracks(run_dir)
    if plots or animate or (views and until == "peak"):
        read_history(run_dir)
    if vtk:
        final = read_particles(run_dir)
        for _, path in list_snapshots(run_dir):
            read_snapshot(path, n_bonds=final["bonds"].shape[0], n_particles=final["x"].shape[0])


def parse_views(text: str) -> list[str]:
    """``"front,cut"`` -> ["front", "cut"]; ``RenderArgumentError`` for an unknown view."""
    views = [v.strip() for v in text.split(",") if v.strip()]
    bad = [v for v in views if v not in VIEWS]
    if bad or not views:
        raise RenderArgumentError(
            f"--views: unknown view(s) {', '.join(bad) or '(none)'}; choose from {','.join(VIEWS)}")
    return views


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``taichi-gcm render``."""
    parser = _Parser(
        prog="taichi-gcm render",
        description="Render crack maps, plots, a crack-growth animation and ParaView files of a run "
                    "directory (off-screen). With no output flag: all crack views and the plots.")
    parser.add_argument("run_dir", metavar="RUN_DIR", help="run directory written by taichi-gcm")
    parser.add_argument("--views", help=f"comma-separated crack views out of {','.join(VIEWS)}")
    parser.add_argument("--size", default="1200x900", help="image size WIDTHxHEIGHT (default 1200x900)")
    parser.add_argument("--until", metavar="peak|STEP",
                        help="crack views of the cracks formed up to the peak or a step "
                             "(crack_<view>_peak.png / crack_<view>_step<STEP>.png)")
    parser.add_argument("--plots", action="store_true", help="stress-strain / load and crack-count plots")
    parser.add_argument("--animate", action="store_true", help="crack-growth GIF (and MP4 if imageio-ffmpeg)")
    parser.add_argument("--frames", type=int, default=30, help="animation frames (default 30)")
    parser.add_argument("--vtk", action="store_true", help="ParaView .vtp files and a .pvd series")
    parser.add_argument("--failure", action="store_true",
                        help="failure pictures and analytics (failure_*.png, failure.json; docs/failure.md)")
    parser.add_argument("--friction-angle", type=float, metavar="DEG",
                        help="with --failure: phi for the Mohr-Coulomb plane angle 45 + phi/2")
    parser.add_argument("--out", help="output directory (default RUN_DIR)")
    return parser


def main(argv: list[str]) -> int:
    """Run ``taichi-gcm render`` with ``argv`` (the arguments after ``render``); returns 0.

    Prints one line per written file.
    """
    args = build_parser().parse_args(argv)
    size = parse_size(args.size)
    views = parse_views(args.views) if args.views is not None else None
    until = parse_until(args.until)
    frames = parse_frames(args.frames)
    run_dir = require_run_dir(args.run_dir)
    nothing_chosen = views is None and not (args.plots or args.animate or args.vtk or args.failure)
    if nothing_chosen:
        views, args.plots = list(VIEWS), True
    check_run_files(run_dir, views, args.plots, args.animate, args.vtk, until)
    if args.failure:                      # the crack analytics read cracks, history and particles
        read_cracks(run_dir), read_history(run_dir), read_particles(run_dir)
    out_dir = check_out_dir(args.out if args.out is not None else run_dir)

    from taichi_gcm.render.animate import animate_cracks, mp4_available
    from taichi_gcm.render.crack_map import render_crack_views
    from taichi_gcm.render.plots import plot_run
    from taichi_gcm.render.vtk_out import write_vtk

    written: list[Path] = []
    if views:
        written += render_crack_views(run_dir, out_dir, views=views, size=size, until=until)
    if args.plots:
        written += plot_run(run_dir, out_dir)
    if args.animate:
        anim_size = (size[0], max(16, size[0] // 2))
        written.append(animate_cracks(run_dir, out_dir / "crack_growth.gif", frames=frames,
                                      size=anim_size))
        if mp4_available():
            written.append(animate_cracks(run_dir, out_dir / "crack_growth.mp4", frames=frames,
                                          size=anim_size))
    if args.vtk:
        written.append(write_vtk(run_dir, out_dir / "vtk"))
    if args.failure:
        from taichi_gcm.render.failure import render_failure
        written += render_failure(run_dir, out_dir, friction_angle=args.friction_angle, size=size)
    for path in written:
        print(path)
    return 0


def run_argv(argv: list[str]) -> int:
    """``taichi-gcm render ARGS``: ``main`` with bad input as the other commands have it (one
    line on stderr, exit 2)."""
    import sys

    from taichi_gcm.errors import InputError
    try:
        return main(argv)
    except InputError as exc:                # a run directory's or the renderer's: one line, exit 2
        print(f"taichi-gcm render: error: {exc}", file=sys.stderr)
        return 2
