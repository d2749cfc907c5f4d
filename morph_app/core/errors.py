"""Exceptions raised by morph_app."""


class InputError(ValueError):
    """A user mistake: bad curve data, an out-of-range landmark, an unreadable file.

    The message says what is wrong in words a user can act on. The CLI turns it into
    one line on stderr and exit code 2; the app shows it in a dialog.
    """


class Cancelled(Exception):
    """A solve was stopped through its ``cancel`` event before it finished."""


class InternalError(RuntimeError):
    """A condition only a bug can reach (not the user's mistake).

    The CLI reports it in one line with exit code 1 (the traceback with ``--debug`` or
    ``MORPH_APP_DEBUG=1``); the app shows it as an internal error.
    """
