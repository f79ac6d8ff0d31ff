"""The input errors the package raises; each message is one line that names the problem."""

from pathlib import Path


def cut(text: str, most: int = 80) -> str:
    """``text`` cut to ``most`` characters (an error message never prints more of a user's input)."""
    return text if len(text) <= most else text[:most - 3] + "..."


def shown(value, most: int = 40) -> str:
    """A user's value as an error message shows it: its repr, cut to ``most`` characters."""
    return cut(repr(value), most)


class MapError(ValueError):
    """A map file that cannot be used; the message names the file and the problem."""

    def __init__(self, path: str | Path, problem: str):
        super().__init__(f"{path}: {problem}")
        self.path = str(path)
        self.problem = problem


class EndpointError(ValueError):
    """A start or goal that is off the map or not in free space."""


class ScenarioError(ValueError):
    """A dynamic scenario file that cannot be run; the message names the file and the field."""
