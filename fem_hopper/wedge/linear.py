"""The wedge's linear solves: the reduced tangent P K T on a fixed pattern, and
the sparse direct solvers that factorise it.

:class:`Reduction` forms P K T with the values of K only. The wall rows are
folded into K on K's own pattern (:meth:`WedgeWalls._fold`), and P and T are
fixed by the mesh and the contact set, so every entry of P K T is a fixed linear
combination of K's entries: one sparse matrix-vector product per Newton
iteration, on a pattern that keeps its explicit zeros. SciPy's P @ K @ T drops
the entries that cancel, so its nnz changed by a few tens between iterations,
and a solver could not keep its analysis of the pattern.

Two solvers (``[solver] linear_solver``):

- ``superlu``: SciPy's SuperLU, the default, always there.
- ``pardiso``: MKL Pardiso through PyPardiso, the optional ``fast`` extra
  (``pip install 'fem-hopper[fast]'``). Its symbolic analysis (ordering, and
  the matching and scaling computed from the values it sees then) is done
  once per pattern and reused; each Newton iteration pays the numerical
  factorisation and the solve. The residual of every solve is checked; one
  above ``RESIDUAL_BAR`` is solved again after a fresh analysis, and then by
  SuperLU if it is still above it.
- ``auto`` (default): ``pardiso`` where it is installed and the reduced system
  has at least ``AUTO_PARDISO_UNKNOWNS`` unknowns, ``superlu`` otherwise.

The reduced system's pattern is fixed for a mesh (the wall contact holds its
nodes by rows of the identity on that pattern, :mod:`.contact`), so one solver
and one Pardiso analysis serve the whole run.

Example
-------
>>> import numpy as np, scipy.sparse as sp
>>> K = sp.csr_matrix(np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 2.0]]))
>>> T = sp.csr_matrix(np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]))
>>> red = Reduction(T.T.tocsr(), T, K)
>>> red(K).toarray()
array([[4., 0.],
       [0., 2.]])
>>> x = SuperLUSolver().solve(red(K), np.array([4.0, 2.0]))
>>> np.allclose(x, [1.0, 1.0])
True
"""

from __future__ import annotations

import ctypes
import math
import weakref

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import CaseError
from .pardiso import PARDISO_MISSING, pardiso_available, pardiso_library

# relative residual ||Kr x - b|| / ||b|| above which a Pardiso solve is not
# trusted: SuperLU reaches ~1e-12 on the discharge tangents (1.6e-12 with 756
# plastic points, 8k triangles), and Newton's own tolerance is 1e-10 on the
# nonlinear residual, which a linear error of 1e-8 would not reach quadratically
RESIDUAL_BAR = 1e-8
# from this many reduced unknowns ``auto`` takes Pardiso where it is installed:
# with its analysis reused its factorisation and solve took 2-3x less than
# SuperLU's from 1137 to 32869 unknowns (benchmarks/bench_2d.py --solvers: 1.97
# against 5.92 ms at 1137, 31 against 58 ms at 8371, 152 against 339 ms at 32869)
AUTO_PARDISO_UNKNOWNS = 1000

def _expand(starts, counts):
    """(owner, position) for each of the ``counts[k]`` positions from ``starts[k]``."""
    owner = np.repeat(np.arange(counts.size), counts)
    first = np.cumsum(counts) - counts
    return owner, starts[owner] + np.arange(owner.size) - first[owner]


class Reduction:
    """P K T, in CSC, for any K on the CSR pattern of ``pattern``.

    Parameters
    ----------
    P, T : scipy.sparse matrices (m x n, n x k)
        The equations and the unknowns of the reduced system, fixed.
    pattern : scipy.sparse.csr_matrix (n x n)
        K's pattern (canonical: sorted, no duplicates); its values are not used.

    Notes
    -----
    Entry e of K, at (a, b), adds P[i, a] K_e T[b, j] to (P K T)[i, j] for every
    i in column a of P and j in row b of T. Listing those products once gives
    the pattern of P K T (their distinct (i, j), in column order) and the sparse
    map ``M`` with (P K T).data = M @ K.data. Entries that cancel for some K stay
    in the pattern as explicit zeros.
    """

    def __init__(self, P, T, pattern):
        Pc, T = sp.csc_matrix(P), sp.csr_matrix(T)
        m, k = P.shape[0], T.shape[1]
        n_rows = np.diff(pattern.indptr)
        a = np.repeat(np.arange(pattern.shape[0]), n_rows)
        b = pattern.indices
        e1, p1 = _expand(Pc.indptr[a], np.diff(Pc.indptr)[a])
        e2, p2 = _expand(T.indptr[b[e1]], np.diff(T.indptr)[b[e1]])
        rows = Pc.indices[p1][e2]
        cols = T.indices[p2]
        weight = Pc.data[p1][e2] * T.data[p2]
        key = cols.astype(np.int64) * m + rows
        uniq, slot = np.unique(key, return_inverse=True)
        self.shape = (m, k)
        self.indices = (uniq % m).astype(np.int32)
        self.indptr = np.searchsorted(uniq // m, np.arange(k + 1)).astype(np.int32)
        self.map = sp.csr_matrix((weight, (slot, e1[e2])), shape=(uniq.size, pattern.nnz))
        self._pattern = (pattern.indptr, pattern.indices)

    def __call__(self, K):
        ptr, idx = self._pattern
        shared = (K.indices.ctypes.data == idx.ctypes.data
                  and K.indptr.ctypes.data == ptr.ctypes.data)
        if K.indices.size != idx.size or not (
                shared or (np.array_equal(K.indices, idx) and np.array_equal(K.indptr, ptr))):
            raise ValueError("K is not on the pattern this reduction was built for")
        return sp.csc_matrix((self.map @ K.data, self.indices, self.indptr),
                             shape=self.shape)


class SuperLUSolver:
    """SciPy's SuperLU, factorised afresh for every matrix (nothing to keep in a
    checkpoint)."""

    name = "superlu"

    def state(self):
        return None

    def restore(self, state):
        pass

    def solve(self, A, b):
        # the symmetric-pattern ordering is ~3x faster than SuperLU's default here,
        # and SymmetricMode (diagonal pivots preferred, off-diagonal ones still taken
        # below 0.1 of the column's largest) another 1.5x on 8k triangles, with the
        # same relative residual (1.6e-12 on a discharge tangent with 756 plastic points)
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1,
                       options={"SymmetricMode": True})
        return lu.solve(b)


def _pardiso_call(pardiso, iparm, pt, phase, csr, b):
    """One call of MKL's pardiso (real nonsymmetric) -> (error, x).

    ``csr`` = (n, data, indptr, indices): a CSR matrix's arrays, int32 indices.
    """
    n, data, indptr, indices = csr
    x = np.zeros_like(b)
    err = ctypes.c_int32(0)
    i32 = ctypes.POINTER(ctypes.c_int32)
    f64 = ctypes.POINTER(ctypes.c_double)
    one = ctypes.c_int32(1)
    pardiso(pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)), ctypes.byref(one),
            ctypes.byref(one), ctypes.byref(ctypes.c_int32(11)),
            ctypes.byref(ctypes.c_int32(phase)), ctypes.byref(ctypes.c_int32(n)),
            data.ctypes.data_as(f64), indptr.ctypes.data_as(i32),
            indices.ctypes.data_as(i32), np.zeros(1, np.int32).ctypes.data_as(i32),
            ctypes.byref(one), iparm.ctypes.data_as(i32), ctypes.byref(ctypes.c_int32(0)),
            b.ctypes.data_as(f64), x.ctypes.data_as(f64), ctypes.byref(err))
    return err.value, x


def _pardiso_free(pardiso, iparm, pt):
    """Release the memory of handle ``pt`` (phase -1): the solver's finaliser."""
    empty = (1, np.zeros(1), np.zeros(2, np.int32), np.zeros(1, np.int32))
    _pardiso_call(pardiso, iparm, pt, -1, empty, np.zeros(1))


class PardisoSolver:
    """MKL Pardiso (real nonsymmetric), its analysis kept for the next matrix.

    One instance serves one pattern (one :class:`Reduction`): the analysis of the
    first matrix is reused for every later one, which then costs only the
    numerical factorisation and the solve (phase 23). The analysis depends on the
    values of the matrix it was made from (its matching and scaling), so a
    checkpoint keeps that matrix (:meth:`state`) and a resumed run analyses it
    again (:meth:`restore`): its solves are then the uninterrupted run's to the
    last bit.

    Parameters
    ----------
    threads : int
        MKL threads (``[solver] solver_threads``, default 1: two threads were 7x
        slower than one with the other core busy, on this project's 2-core box).
    """

    name = "pardiso"

    def __init__(self, threads=1):
        self._pardiso, libmkl = pardiso_library()
        libmkl.MKL_Set_Num_Threads(ctypes.c_int(int(threads)))
        self._pt = np.zeros(64, dtype=np.int64)
        ip = np.zeros(64, dtype=np.int32)
        ip[0] = 1       # the values below, not Pardiso's defaults
        ip[1] = 2       # METIS nested-dissection ordering
        ip[7] = 0       # iterative refinement: 2 steps where pivots were perturbed
        ip[9] = 13      # pivot perturbation 1e-13
        ip[10] = 1      # scaling and
        ip[12] = 1      # weighted matching (the nonsymmetric defaults), set at analysis
        ip[11] = 2      # solve A^T x = b: the CSC arrays of A are the CSR ones of A^T
        ip[34] = 1      # zero-based indices
        self._iparm = ip
        self.analyses = 0
        self.fallbacks = 0
        self._analysed = None     # the CSC arrays of the matrix last analysed
        self._pending = None      # a restored matrix, analysed at the next solve
        weakref.finalize(self, _pardiso_free, self._pardiso, ip, self._pt)

    def state(self):
        """What a checkpoint keeps: the matrix last analysed and the counts."""
        return {"analysed": self._analysed, "analyses": self.analyses,
                "fallbacks": self.fallbacks}

    def restore(self, state):
        """Continue from a checkpoint's :meth:`state`: its matrix is analysed again
        at the next solve, and the counts go on from its."""
        self.analyses, self.fallbacks = state["analyses"], state["fallbacks"]
        self._pending = state["analysed"]

    def solve(self, A, b):
        """x with A x = b for a CSC A on the pattern of the first A this solver saw."""
        # A's CSC arrays are the CSR arrays of A^T (iparm 12 = 2 solves with A)
        At = (A.shape[0], np.ascontiguousarray(A.data, dtype=float),
              np.asarray(A.indptr, np.int32), np.asarray(A.indices, np.int32))
        b = np.ascontiguousarray(b, dtype=float)
        if self._pending is not None:
            self._analyse(self._pending, b, count=False)
            self._pending = None
        elif self._analysed is None:
            self._analyse(At, b)
        for attempt in range(2):
            err, x = _pardiso_call(self._pardiso, self._iparm, self._pt, 23, At, b)
            if err == 0 and _relative_residual(A, x, b) <= RESIDUAL_BAR:
                return x
            if attempt == 0:
                # the values have drifted too far from the analysed ones
                self._analyse(At, b)
        self.fallbacks += 1
        return SuperLUSolver().solve(A, b)

    def _analyse(self, At, b, count=True):
        err, _ = _pardiso_call(self._pardiso, self._iparm, self._pt, 11, At, b)
        if err != 0:
            raise RuntimeError(f"Pardiso analysis failed (error {err})")
        self._analysed = (At[0], At[1].copy(), At[2], At[3])
        self.analyses += count


def _relative_residual(A, x, b):
    r = A @ x - b
    # numpy's own sums, not BLAS's threaded dot: the same answer on any thread count
    return math.sqrt(float(np.einsum("i,i->", r, r)) / max(float(np.einsum("i,i->", b, b)),
                                                            1e-300))


def linear_solver(name, unknowns, threads=1):
    """A solver for ``[solver] linear_solver = name`` on a system of ``unknowns``.

    Raises
    ------
    CaseError
        ``pardiso`` asked for where the ``fast`` extra is not installed.
    """
    if name == "superlu":
        return SuperLUSolver()
    if name == "pardiso" and not pardiso_available():
        raise CaseError(PARDISO_MISSING)
    if name == "pardiso" or (unknowns >= AUTO_PARDISO_UNKNOWNS and pardiso_available()):
        return PardisoSolver(threads)
    return SuperLUSolver()
