"""Errors: bad input (the CLIs print it as one line and exit with status 2), and SIGTERM."""


class InputError(ValueError):
    """A scenario, schedule or option that cannot be used; the message names file and field."""


class Terminated(BaseException):
    """SIGTERM, raised where the program is, as Ctrl-C raises KeyboardInterrupt: the same
    clean-up runs (the staging folder is removed) and nothing is left half-written."""
