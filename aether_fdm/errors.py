"""Errors raised for bad input: the CLIs print them as one line and exit with status 2."""


class InputError(ValueError):
    """A scenario, schedule or option that cannot be used; the message names file and field."""
