"""Errors the render layer raises on purpose.

The errors of a bad run directory (``RunDirNotFoundError``, ``RunFileNotFoundError``,
``RunFileError``) belong to the run directory's reader and live in ``taichi_gcm.errors``;
they are re-exported here so that ``from taichi_gcm.render import RunFileError`` keeps
working. The renderer's own errors (a bad argument, a missing optional dependency) are
``RenderInputError``. All of them are ``taichi_gcm.errors.InputError`` (exit code 2 in the
CLI) and subclass the built-in ``FileNotFoundError`` / ``ValueError`` / ``RuntimeError``.
"""

from __future__ import annotations

from taichi_gcm.errors import InputError, RunDirError, RunDirNotFoundError, RunFileError, RunFileNotFoundError

__all__ = ["RenderInputError", "RenderArgumentError", "RenderDependencyError", "RunDirError",
           "RunDirNotFoundError", "RunFileNotFoundError", "RunFileError"]


class RenderInputError(InputError):
    """Base of the renderer's own bad-input errors (its arguments, its optional dependencies);
    the run directory's errors are ``taichi_gcm.errors.RunDirError``."""


class RenderArgumentError(RenderInputError, ValueError):
    """A bad argument to a render function (unknown view, bad size, frame count...)."""


class RenderDependencyError(RenderInputError, RuntimeError):
    """An optional dependency for the requested output is not installed
    (e.g. ``imageio-ffmpeg`` for MP4)."""
