"""The one exception type for a user's mistake.

Anything the user can fix (a bad file, a bad flag, a missing system library) raises
:class:`DermisError` with a one-line message that names the file or parameter and
says what to do. The CLI prints that line and exits with status 2; any other
exception is a bug in dermis and keeps its traceback.
"""


MAX_MESSAGE = 400  # characters: a message is read at a glance; a 5,000-character path is cut in its middle


def _one_line(message: str) -> str:
    text = " ".join(str(message).split())
    if len(text) <= MAX_MESSAGE:
        return text
    keep = (MAX_MESSAGE - 3) // 2
    return text[:keep] + "..." + text[-keep:]


def short_repr(value, limit: int = 60) -> str:
    """A user's value for an error line: short and safe for anything (a list nested a thousand deep, a
    5,000-digit integer), through reprlib's depth and size limits."""
    import reprlib

    shortener = reprlib.Repr()
    shortener.maxlevel, shortener.maxstring, shortener.maxother, shortener.maxlong = 3, limit, limit, 40
    shortener.maxlist = shortener.maxtuple = shortener.maxdict = 4
    try:
        text = shortener.repr(value)
    except Exception:  # a repr that itself fails
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


class DermisError(Exception):
    """A user-facing error: ``str(err)`` is a complete, one-line explanation (folded onto one line and
    cut to ``MAX_MESSAGE`` characters here, whatever the caller passed: paths and values are the user's)."""

    def __init__(self, message: str = "", *args):
        super().__init__(_one_line(message), *args)


class ShaderError(DermisError):
    """A shader of dermis' own failed to load, compile or link: a broken install or a driver dermis cannot
    use. ``str(err)`` is one line; ``log`` keeps the compiler's full text (the viewer shows it)."""

    def __init__(self, message: str, log: str = ""):
        super().__init__(message)
        self.log = log
