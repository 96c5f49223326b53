"""Exceptions of the package; the command line turns the user-facing ones into
one-line messages (CaseError, TheoryInvalidError, SolverError)."""


class CaseError(ValueError):
    """A case file is unreadable or a value in it is out of range.

    The message is the whole user-facing line after ``error: ``, for example
    ``case.toml: [material] nu = 0.6 is outside (-1, 0.5)``.
    """


class TheoryInvalidError(ValueError):
    """The slice theory's assumptions do not hold for this case."""


class SolverError(RuntimeError):
    """A step failed at the smallest step size and every recovery failed too.

    Attributes
    ----------
    where : str
        The increment and load at which it stopped, for ``summary.json``.
    kind : str
        "mechanism" when the last attempt had reached equilibrium (residual
        within tolerance) but its displacement correction would not settle, the
        sign of a kinematically free (sliding) mode; "solver" otherwise.
    filling : bool
        True when the increment that failed was one of filling (the gravity ramp).
    """

    def __init__(self, message, where="", kind="solver", filling=False):
        super().__init__(message)
        self.where = where
        self.kind = kind
        self.filling = filling

