"""Linear algebra of the multiple-shooting Jacobian, in double precision (and a sparse
matrix of working-precision numbers, ``ObjectSparse``, for the exact Jacobian at wp).

The Jacobian is block-bidiagonal (each node's 4 x 4 blocks: its own segment's
sensitivity and -I) plus a few dense columns (P0, Q0, the multiplier, c_p,
l_p) and the constraint row.  Up to ``SPARSE_MIN`` unknowns it is a dense
ndarray and LAPACK's LU is fastest; above, it is kept as a scipy sparse
matrix and factored by SuperLU, whose fill-in on this pattern stays linear
in the number of nodes (a thousand nodes: 4,000 unknowns in milliseconds,
where the dense LU takes seconds and ~130 MB).
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

SPARSE_MIN = 400


def from_triplets(rows, cols, vals, shape):
    """The matrix with entries vals at (rows, cols), duplicates summed."""
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    vals = np.asarray(vals, dtype=float)
    if shape[0] > SPARSE_MIN:
        return scipy.sparse.csc_matrix((vals, (rows, cols)), shape=shape)
    out = np.zeros(shape)
    np.add.at(out, (rows, cols), vals)
    return out


class ObjectSparse:
    """A sparse matrix of working-precision numbers (mpf) in triplets, duplicates
    summed: what ``MPBackend.from_triplets`` gives above ``SPARSE_MIN`` unknowns (a dense
    object matrix of 6,000 unknowns would hold 36 million zeros).  It multiplies vectors
    at the working precision (``dot``) and becomes a scipy matrix of doubles
    (``to_double``: to be factored as a preconditioner, never as the answer)."""

    def __init__(self, rows, cols, vals, shape, zero):
        keys: dict = {}
        for r, c, v in zip(rows, cols, vals):
            key = (int(r), int(c))
            keys[key] = keys[key] + v if key in keys else v
        self.shape = tuple(shape)
        self.zero = zero
        self.rows = np.array([k[0] for k in keys], dtype=np.int64)
        self.cols = np.array([k[1] for k in keys], dtype=np.int64)
        self.vals = np.empty(len(keys), dtype=object)
        self.vals[:] = list(keys.values())

    def dot(self, v) -> np.ndarray:
        v = np.asarray(v, dtype=object)
        out = np.array([self.zero] * self.shape[0], dtype=object)
        np.add.at(out, self.rows, self.vals * v[self.cols])
        return out

    def to_double(self):
        return scipy.sparse.csc_matrix(
            (np.array([float(t) for t in self.vals]), (self.rows, self.cols)),
            shape=self.shape)


def issparse(J) -> bool:
    return scipy.sparse.issparse(J)


def dense(J) -> np.ndarray:
    if isinstance(J, ObjectSparse):
        J = J.to_double()
    return J.toarray() if issparse(J) else np.asarray(J, dtype=float)


def column(J, k) -> np.ndarray:
    return J[:, [k]].toarray().ravel() if issparse(J) else np.asarray(J)[:, k]


def with_column(J, k, col):
    """J with column k replaced by ``col`` (a copy, same format)."""
    if not issparse(J):
        out = np.array(J, dtype=float)
        out[:, k] = col
        return out
    coo = J.tocoo()
    keep = coo.col != k
    nz = np.flatnonzero(col)
    return scipy.sparse.csc_matrix(
        (np.concatenate((coo.data[keep], np.asarray(col)[nz])),
         (np.concatenate((coo.row[keep], nz)), np.concatenate((coo.col[keep],
                                                               np.full(nz.size, k))))),
        shape=J.shape)


def bordered(J, col, row):
    """[[J, col], [row]]: the system of a continuation step (J n x n, row n + 1)."""
    n = J.shape[0]
    if issparse(J) or n + 1 > SPARSE_MIN:
        return scipy.sparse.bmat([[scipy.sparse.csc_matrix(J),
                                   scipy.sparse.csc_matrix(np.reshape(col, (n, 1)))],
                                  [scipy.sparse.csc_matrix(np.reshape(row, (1, n + 1)))
                                   [:, :n], scipy.sparse.csc_matrix([[row[n]]])]],
                                 format="csc")
    out = np.zeros((n + 1, n + 1))
    out[:n, :n] = J
    out[:n, n] = col
    out[n, :] = row
    return out


class Factor:
    """LU factors of J (dense: LAPACK with partial pivoting; sparse: SuperLU)."""

    def __init__(self, J):
        if issparse(J):
            try:
                self._lu = scipy.sparse.linalg.splu(scipy.sparse.csc_matrix(J))
            except RuntimeError as exc:  # "Factor is exactly singular"
                raise np.linalg.LinAlgError(str(exc)) from None
            self._dense = None
        else:
            A = np.asarray(J, dtype=float)
            if not np.all(np.isfinite(A)):
                raise ValueError("the Jacobian has non-finite entries")
            with warnings.catch_warnings():
                warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
                try:
                    self._dense = scipy.linalg.lu_factor(A, check_finite=False)
                except scipy.linalg.LinAlgWarning as exc:  # an exactly zero pivot
                    raise np.linalg.LinAlgError(str(exc)) from None
        self.n = J.shape[0]

    def det_sign(self) -> int:
        """The sign of det J from the factors (-1, 0 or 1): the product of U's diagonal
        signs and the permutations' parities (LAPACK: P J = L U; SuperLU: Pr J Pc = L U,
        L unit lower triangular in both)."""
        if self._dense is not None:
            lu, piv = self._dense
            sign = int(np.prod(np.sign(np.diag(lu))))
            swaps = int(np.count_nonzero(piv != np.arange(piv.size)))
            return sign * (-1) ** swaps
        sign = int(np.prod(np.sign(self._lu.U.diagonal())))
        return sign * _parity(self._lu.perm_r) * _parity(self._lu.perm_c)

    def solve(self, b) -> np.ndarray:
        b = np.asarray(b, dtype=float)
        if self._dense is not None:
            x = scipy.linalg.lu_solve(self._dense, b, check_finite=False)
        else:
            x = self._lu.solve(b)
        if not np.all(np.isfinite(x)):
            raise np.linalg.LinAlgError("singular Jacobian")
        return x


def _parity(perm) -> int:
    """+1 for an even permutation (an index array), -1 for an odd one."""
    seen = np.zeros(len(perm), dtype=bool)
    cycles = 0
    for i in range(len(perm)):
        if not seen[i]:
            cycles += 1
            j = i
            while not seen[j]:
                seen[j] = True
                j = perm[j]
    return -1 if (len(perm) - cycles) % 2 else 1


def solve(J, b) -> np.ndarray:
    return Factor(J).solve(b)
