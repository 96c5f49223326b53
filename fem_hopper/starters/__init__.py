"""The starter case files that ``fem-hopper init DIR`` writes.

Lives here: the TOML files, package data so that they come with a wheel: the seed
paper's hopper (1D), a 2D wedge on a generated mesh, a three-model comparison and a
slice-theory chart sweep. They are the cases of the repository's ``examples/``
(tested), the 2D one without its mesh file.

May import: nothing of fem_hopper (text files only).
"""

from importlib.resources import files

NAMES = ("seed.toml", "wedge2d.toml", "compare.toml", "sweep.toml")


def text(name: str) -> str:
    """The starter file ``name``'s text."""
    return files(__name__).joinpath(name).read_text()
