"""Exceptions raised by rodsim, each naming what went wrong."""


class ScenarioError(ValueError):
    """Invalid scene or scenario file; the message names the parameter (``section.key``)."""


class RelaxationError(RuntimeError):
    """A load step whose relaxation diverged or did not converge (and the scene does not allow it)."""

    def __init__(self, message, step=None, method=None):
        super().__init__(message)
        self.step = step
        self.method = method


class ContinuationError(RuntimeError):
    """A continuation that could not start or go on (rodsim.continuation); the message says where."""
