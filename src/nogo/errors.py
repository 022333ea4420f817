"""Errors that nogo raises for bad input; the CLI turns each into one line and exit code 2."""


class NogoError(Exception):
    """Base class of every error nogo raises for bad input or a bad file."""


class ScenarioError(NogoError, ValueError):
    """A scenario (or a start given with it) is invalid; ``field`` names the offending key."""

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"scenario field '{field}': {message}")
