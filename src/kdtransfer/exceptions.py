"""Exceptions raised by kdtransfer.

Everything the library raises on purpose derives from :class:`KdTransferError`, so a caller
can catch one type. Messages always say what was wrong and what would have been valid.
"""

from __future__ import annotations


class KdTransferError(Exception):
    """Base class of every error kdtransfer raises on purpose."""


class ParameterError(KdTransferError, ValueError):
    """A constructor or function argument is outside its valid range."""


class ShapeError(KdTransferError, ValueError):
    """An array has the wrong shape."""


class NonFiniteError(KdTransferError, ValueError):
    """An array holds NaN or infinity where finite values are required."""


class UnknownNameError(KdTransferError, KeyError):
    """A frame, joint, channel or stream name is unknown; the message lists the valid ones."""

    def __str__(self) -> str:  # KeyError quotes its message; show it plainly.
        return str(self.args[0]) if self.args else ""


class SessionFormatError(KdTransferError, ValueError):
    """A session file or folder is malformed; the message names file, column and row."""


class NotFittedError(KdTransferError, RuntimeError):
    """An estimator was used before ``fit``."""


class WorkspaceError(KdTransferError, ValueError):
    """A drawing would land outside the reachable drawing area."""


class SimulationError(KdTransferError, RuntimeError):
    """The MuJoCo simulation reported a warning or diverged."""


class RenderError(KdTransferError, RuntimeError):
    """Offscreen rendering (video) is impossible here: no OpenGL backend, or no video writer."""


class RetimingError(KdTransferError, RuntimeError):
    """A path could not be retimed within its limits (the message names the limit)."""


class UnsupportedScenarioError(KdTransferError, ValueError):
    """A scenario field the chosen simulation engine cannot honour (rather than ignore it)."""
