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
    """Newton failed after every allowed cut-back.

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


class DivergedError(RuntimeError):
    """One Newton solve failed (the driver then cuts the increment back).

    Raised by :meth:`fem_hopper.increments.Newton.solve`; a model's own
    preliminary solves (the 2D start detour) catch it too. ``mechanism`` is true
    when equilibrium was reached but the displacement correction would not
    settle (a kinematically free mode).
    """

    def __init__(self, message, mechanism=False):
        super().__init__(message)
        self.mechanism = mechanism
