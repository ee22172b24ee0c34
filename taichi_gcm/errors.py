"""Exceptions of taichi-gcm.

Every error a user can cause (bad input, an unstable setting) is a ``GcmError`` with a
message that names what is wrong, where, and what to change. The CLI turns
``InputError`` into exit code 2 with a one-line message; other ``GcmError`` are run
failures (exit code 1).
"""


class GcmError(Exception):
    """Base class of every error taichi-gcm raises on purpose."""


class InputError(GcmError):
    """Bad input: a malformed file, an impossible value, a wrong argument."""


class BlowUpError(GcmError):
    """The integration went unstable (NaN/Inf or runaway motion)."""


class CapacityError(GcmError):
    """A fixed-capacity container could not be grown enough."""


class Interrupted(GcmError):
    """The run was stopped by the user (SIGINT/SIGTERM); its history is on disk (exit 130)."""


class RunDirError(InputError):
    """A run directory, or one of its files, that cannot be read as taichi-gcm wrote it. The
    message names the file and what is wrong with it (missing, garbled, cut mid-row, wrong
    columns). Raised by ``taichi_gcm.rundir.reader``, the one reader of run directories."""


class RunDirNotFoundError(RunDirError, FileNotFoundError):
    """The run directory does not exist or is not a directory."""


class RunFileNotFoundError(RunDirError, FileNotFoundError):
    """A file the caller needs is missing from the run directory."""


class RunFileError(RunDirError, ValueError):
    """A run file exists but is garbled: bad JSON/CSV/NPZ, a missing column or key, a row cut
    short, a wrong shape or an impossible value."""


class SettingError(InputError):
    """Bad input about one or more run settings (``labtests.settings``): the message names each
    by its Python name (``max_steps``); ``spelled`` names them otherwise (the CLI: its flags).
    ``template`` holds ``{0}``, ``{1}``... where the names go."""

    def __init__(self, template: str, *names: str):
        self.template, self.names = template, tuple(names)
        super().__init__(template.format(*names))

    def spelled(self, spell) -> str:
        """The message with each setting named ``spell(name)``."""
        return self.template.format(*map(spell, self.names))

    def prefixed(self, prefix: str) -> "SettingError":
        """The same error after ``prefix`` (text, no setting in it)."""
        return SettingError(prefix.replace("{", "{{").replace("}", "}}") + self.template, *self.names)
