"""One exception hierarchy for d2a-bench.

Every error a user can cause derives from :class:`D2AError`; its message says
what went wrong and what to do about it. The command line prints the message
and exits with status 2 instead of showing a traceback.
"""

from __future__ import annotations


class D2AError(Exception):
    """Base class of every error d2a-bench raises on purpose."""


class ConfigError(D2AError, ValueError):
    """An env YAML file is malformed or inconsistent."""


class UnknownEnvError(D2AError, KeyError):
    """An env id is not among the registered ones."""

    def __str__(self) -> str:  # KeyError would quote the whole message.
        return str(self.args[0]) if self.args else ""


class InvalidArgumentError(D2AError, ValueError):
    """A count, seed or path given by the user is not acceptable."""


class DatasetError(D2AError):
    """A dataset folder is missing, foreign, or broken."""


class SimulationError(D2AError, RuntimeError):
    """The simulator or the expert could not do what was asked."""


class ExecutorError(D2AError, RuntimeError):
    """An executor could not run the work: a cluster that does not answer, a shard lost for good."""


class MissingExtraError(D2AError, ImportError):
    """A feature needs an optional extra that is not installed; the message names it."""


class CheckpointError(D2AError):
    """A checkpoint is missing, unreadable, unsafe to load, or from another version."""


class MethodError(D2AError):
    """A method failed on a case, or returned something that is not a valid video for it."""
