"""The one exception type for a user's mistake.

Anything the user can fix (a bad file, a bad flag, a missing system library) raises
:class:`DermisError` with a one-line message that names the file or parameter and
says what to do. The CLI prints that line and exits with status 2; any other
exception is a bug in dermis and keeps its traceback.
"""


class DermisError(Exception):
    """A user-facing error: ``str(err)`` is a complete, one-line explanation."""


class ShaderError(DermisError):
    """A shader of dermis' own failed to load, compile or link: a broken install or a driver dermis cannot
    use. ``str(err)`` is one line; ``log`` keeps the compiler's full text (the viewer shows it)."""

    def __init__(self, message: str, log: str = ""):
        super().__init__(message)
        self.log = log
