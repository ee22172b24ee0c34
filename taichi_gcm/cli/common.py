"""What every command of the ``taichi-gcm`` command line shares: the parser that raises
InputError instead of exiting, the number types of flags, the check of ``--out``, the exit codes,
and the types of flags made from the run settings' record (labtests.settings)."""
from __future__ import annotations

import argparse
from pathlib import Path

from taichi_gcm.errors import InputError

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class Parser(argparse.ArgumentParser):
    """argparse that raises InputError instead of printing usage and exiting."""

    def error(self, message):
        raise InputError(f"{self.prog}: {message}")


def positive(kind, name):
    """A flag's type: a number (``kind`` int or float) > 0, ArgumentTypeError naming ``name`` otherwise."""
    def parse(text):
        value = parsed(kind, name)(text)
        if not value > 0 or value != value:
            raise argparse.ArgumentTypeError(f"{name} must be > 0, got {text}")
        return value
    return parse


def parsed(kind, name):
    """A flag's type: ``text`` read as ``kind`` (int or float), no range (the library checks it)."""
    def parse(text):
        try:
            return kind(text)
        except ValueError:
            what = "a whole number" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"{name} must be {what}, got {text!r}") from None
    return parse


def out_dir(text: str, flag: str = "--out") -> Path:
    """``--out`` as a path; InputError where it is empty."""
    if not text.strip():
        raise InputError(f"{flag} is empty: give a directory")
    return Path(text)


OWN = object()                # add_setting's default: the setting's own


def add_setting(parser, s, default=OWN, help_default: str | None = None) -> None:
    """The flag of the run setting ``s`` (labtests.settings.Setting): its type, choices, help with
    unit and default. ``default``: the flag's default (OWN: the setting's; None for ``resume``:
    the run's own); ``help_default``: the default in words instead of the setting's."""
    from taichi_gcm.labtests.settings import describe
    text = describe(s) if help_default is None else describe(s).rsplit("; default: ", 1)[0] + f"; default: {help_default}"
    text = text.replace("%", "%%")
    kw = dict(dest=s.name, help=text)
    if s.kind == "flag" and s.default is True:
        kw["help"] = text.replace("; default: on", " (this flag turns it off); default: on")
    if s.kind == "flag":
        parser.add_argument(s.flag, action="store_false" if s.default is True else "store_true", **kw)
        return
    if s.kind == "choice":
        kw["choices"] = s.choices
    elif s.kind in ("number", "count"):
        kw["type"] = parsed(float if s.kind == "number" else int, s.flag)
    if s.metavar or s.kind in ("number", "count"):
        kw["metavar"] = s.metavar or ("N" if s.kind == "count" else "X")
    parser.add_argument(s.flag, default=s.default if default is OWN else default, **kw)
