"""The exceptions of ddgame: the command line's two failures, with its messages.

The command line prints ``error: <message>`` and exits with status 2 for bad input or 1 for a
numerical failure; the same failure in Python raises :class:`InputError` or
:class:`NumericalError` whose ``str()`` is ``<message>``.
"""

from __future__ import annotations

__all__ = ["Error", "InputError", "NumericalError"]


class Error(Exception):
    """Every failure of ddgame. Raised as itself only for an internal error (a bug, which the
    message says); otherwise as :class:`InputError` or :class:`NumericalError`.

    ``str(e)`` is the message the command line prints after ``error:``, naming the field,
    option or stage at fault.
    """

    #: The command line's exit status for this failure.
    exit_status: int = 1
    #: ``"input"``, ``"numerical"`` or ``"internal"``, as in ``--error-format json``.
    kind: str = "internal"

    @property
    def message(self) -> str:
        """The message (the same as ``str(e)``)."""
        return str(self.args[0]) if self.args else ""

    def __str__(self) -> str:
        return self.message


class InputError(Error, ValueError):
    """A file, a field, an array or an option is wrong (the command line's exit status 2).

    The message names it: ``players[0].q: is not symmetric: …``, ``data[1].u: entry [4][0] is not
    a finite number``, ``--horizon 500: …``, ``t_maxx: no such option (options: …)``.
    """

    exit_status = 2
    kind = "input"


class NumericalError(Error, ArithmeticError):
    """The computation failed on valid input (the command line's exit status 1): a singular
    stage matrix, a game that is not convex, an iteration that did not converge."""

    exit_status = 1
    kind = "numerical"
