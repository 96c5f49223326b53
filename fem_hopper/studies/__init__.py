"""Studies built on runs: the three-model comparison and the parameter charts.

Lives here: ``fem-hopper compare`` (:mod:`.compare`: theory, 1D and 2D wall
pressures of one case side by side; its report in :mod:`.compare_report`, the 2D
mesh check of ``--check-mesh`` in :mod:`.compare_mesh`), ``fem-hopper chart`` (:mod:`.chart`: key
results over a grid, with the 1D FE's chart points in :mod:`.chart_fe` and the
grid's cases in :mod:`.grid`). Normalised units, compression positive.

May import: everything below it (:mod:`fem_hopper.run`, the models, the
theory, :mod:`fem_hopper.output`, :mod:`fem_hopper.plots`); never the
verification or the command line.
"""

from .chart import load_sweep, run_chart, write_chart
from .compare import check_compare, run_compare

__all__ = ["check_compare", "load_sweep", "run_chart", "run_compare", "write_chart"]
