"""The bordered system ``[[Ju, G_lam], [c_u^T, c_lam]]`` and what its LU factors tell.

The bordering row ``c`` is the previous tangent (or the predictor direction): the matrix
is then regular at folds, where ``Ju`` alone is singular, and its determinant changes
sign only at branch points. Beside it, the singular values and vectors of a sparse
``Ju`` that folds and their curves read (:func:`smallest_singular_value`,
:func:`null_vectors`, :func:`largest_singular_value`), by inverse and power iteration
with sparse factors.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


class SingularMatrix(RuntimeError):
    """The factorisation failed or its solution is not finite."""


def bordered(Ju: sp.csc_matrix, G_lam: np.ndarray, row: np.ndarray) -> sp.csc_matrix:
    """The ``(n+1, n+1)`` matrix ``[[Ju, G_lam], [row[:n], row[n]]]`` in csc form.

    Assembled from the csc arrays of ``Ju`` directly (the same entries and structure as
    ``scipy.sparse.bmat``, zeros of the border left out, at a fraction of its cost: this
    runs at every Newton step of the continuation).
    """
    Ju = sp.csc_matrix(Ju)
    n = Ju.shape[0]
    G_lam = np.asarray(G_lam, dtype=float).ravel()
    row = np.asarray(row, dtype=float).ravel()
    # per column j < n: Ju's entries, then row[j] in row n (if nonzero); column n: the
    # nonzeros of G_lam, then row[n] (if nonzero)
    extra = (row[:n] != 0).astype(np.int64)
    counts = np.diff(Ju.indptr) + extra
    indptr = np.zeros(n + 2, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:n + 1])
    g_rows = np.flatnonzero(G_lam)
    last = np.append(g_rows, n) if row[n] != 0 else g_rows
    indptr[n + 1] = indptr[n] + last.size
    nnz = int(indptr[-1])
    indices = np.empty(nnz, dtype=np.int64)
    data = np.empty(nnz, dtype=float)
    cols = np.repeat(np.arange(n), np.diff(Ju.indptr))
    pos = np.arange(Ju.indptr[-1]) - Ju.indptr[cols] + indptr[cols]
    indices[pos] = Ju.indices
    data[pos] = Ju.data
    border = np.flatnonzero(extra)
    indices[indptr[border + 1] - 1] = n
    data[indptr[border + 1] - 1] = row[border]
    indices[indptr[n]:] = last
    data[indptr[n]:indptr[n] + g_rows.size] = G_lam[g_rows]
    if row[n] != 0:
        data[-1] = row[n]
    return sp.csc_matrix((data, indices, indptr), shape=(n + 1, n + 1))


def factorize(A: sp.spmatrix) -> spla.SuperLU:
    """Sparse LU factors of ``A``; :class:`SingularMatrix` if ``A`` is exactly singular."""
    try:
        return spla.splu(sp.csc_matrix(A))
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
        raise SingularMatrix(str(exc)) from exc


def solve(lu: spla.SuperLU, b: np.ndarray) -> np.ndarray:
    """``A^{-1} b`` from the factors; :class:`SingularMatrix` if the answer is not finite."""
    x = lu.solve(b)
    if not np.all(np.isfinite(x)):
        raise SingularMatrix("solution of the linear system is not finite")
    return x


def _permutation_sign(p: np.ndarray) -> int:
    """``+1`` for an even permutation, ``-1`` for an odd one (by counting cycles)."""
    seen = np.zeros(len(p), dtype=bool)
    cycles = 0
    for i in range(len(p)):
        if not seen[i]:
            cycles += 1
            j = i
            while not seen[j]:
                seen[j] = True
                j = p[j]
    return -1 if (len(p) - cycles) % 2 else 1


def det_sign(lu: spla.SuperLU) -> int:
    """Sign of ``det A`` from ``Pr A Pc = L U`` (``L`` has a unit diagonal)."""
    s = int(np.prod(np.sign(lu.U.diagonal())))
    return s * _permutation_sign(lu.perm_r) * _permutation_sign(lu.perm_c)


def smallest_singular_value(J: sp.spmatrix, iterations: int = 30, rtol: float = 1e-6) -> float:
    """The smallest singular value of a square sparse ``J``, by inverse iteration.

    Inverse iteration on ``J^T J`` with the sparse LU factors of ``J`` (two triangular
    solves per iteration), stopped when the estimate changes by less than ``rtol``
    (relative) or after ``iterations``; ``0.0`` if ``J`` is exactly singular. At a fold
    (where it is read) the smallest singular value is far below the next, so a few
    iterations give it to many digits; a dense SVD of the same matrix costs milliseconds,
    and far more with a multithreaded BLAS on a loaded machine.
    """
    J = sp.csc_matrix(J)
    try:
        lu = factorize(J)
    except SingularMatrix:
        return 0.0
    v = np.random.default_rng(0).standard_normal(J.shape[0])
    v /= np.linalg.norm(v)
    sigma = np.inf
    for _ in range(iterations):
        w = lu.solve(lu.solve(v, trans="T"))  # (J^T J)^{-1} v
        norm = np.linalg.norm(w)
        if not np.isfinite(norm) or norm == 0.0:
            return 0.0
        v = w / norm
        previous, sigma = sigma, float(np.linalg.norm(J @ v))
        if abs(sigma - previous) <= rtol * sigma:
            break
    return sigma


def null_vectors(Ju: sp.spmatrix, iterations: int = 50, rtol: float = 1e-12,
                 k: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Unit right and left singular vectors of the smallest singular value of ``Ju``, by
    inverse iteration on ``Ju^T Ju`` and ``Ju Ju^T`` with one sparse LU (a dense SVD of a
    gait system costs a second on a loaded machine with a multithreaded BLAS); a dense
    SVD only if ``Ju`` is exactly singular. With ``k > 1``: orthonormal bases (columns)
    of the right and left singular subspaces of the ``k`` smallest singular values, by the
    same iteration on ``k`` vectors at once (orthogonalised each step)."""
    Ju = sp.csc_matrix(Ju)
    try:
        lu = factorize(Ju)
    except SingularMatrix:
        U, _, Vt = np.linalg.svd(Ju.toarray())
        right, left = Vt[-k:].T.copy(), U[:, -k:].copy()
        return (right[:, 0], left[:, 0]) if k == 1 else (right, left)
    rng = np.random.default_rng(0)
    out = []
    for first, second in (("T", "N"), ("N", "T")):  # (J^T J)^-1 and (J J^T)^-1
        v = np.linalg.qr(rng.standard_normal((Ju.shape[0], k)))[0]
        for _ in range(iterations):
            w = np.linalg.qr(lu.solve(lu.solve(v, trans=first), trans=second))[0]
            done = np.linalg.norm(w - v @ (v.T @ w)) <= rtol  # the subspace settled
            v = w
            if done:
                break
        out.append(v[:, 0] if k == 1 else v)
    return out[0], out[1]


def largest_singular_value(J: sp.spmatrix, iterations: int = 200, rtol: float = 1e-8) -> float:
    """The largest singular value (the 2-norm) of a sparse ``J``, by power iteration on
    ``J^T J`` (sparse products only: a dense SVD of a gait system costs 0.1 s on a loaded
    machine)."""
    J = sp.csc_matrix(J)
    v = np.random.default_rng(0).standard_normal(J.shape[1])
    v /= np.linalg.norm(v)
    sigma = 0.0
    for _ in range(iterations):
        w = J.T @ (J @ v)
        norm = float(np.linalg.norm(w))
        if norm == 0.0:
            return 0.0
        previous, sigma, v = sigma, float(np.sqrt(norm)), w / norm
        if abs(sigma - previous) <= rtol * sigma:
            break
    return sigma


class BorderedPattern:
    """The sparsity of ``[[Ju, G_lam], [rows]]`` for a fixed pattern of ``Ju``, built once:
    ``r`` border columns ``G_lam`` and ``r`` border rows (``r = 1``: a branch's tangent
    system; ``r = 2``: the two-vector bordering of a Neimark-Sacker curve).

    The border columns and rows are stored in full (explicit zeros included), so that the
    bordered matrix of every point of a branch has one structure: its values are written
    into one array by precomputed positions, with no sparse-matrix assembly per Newton step.
    """

    def __init__(self, n: int, indptr: np.ndarray, indices: np.ndarray, r: int = 1):
        self.n, self.r = n, r
        self.ju_indptr = np.asarray(indptr, dtype=np.int64)
        self.ju_indices = np.asarray(indices, dtype=np.int64)
        nnz = int(self.ju_indptr[-1])
        indptr_b = np.empty(n + r + 1, dtype=np.int64)
        indptr_b[:n + 1] = self.ju_indptr + r * np.arange(n + 1)
        indptr_b[n + 1:] = indptr_b[n] + (n + r) * np.arange(1, r + 1)
        cols = np.repeat(np.arange(n), np.diff(self.ju_indptr))
        self._ju_pos = np.arange(nnz) + r * cols  # column j < n shifted by r j border entries
        # (n + i, j): the last r entries of column j
        self._row_pos = indptr_b[1:n + 1][None, :] - r + np.arange(r)[:, None]
        indices_b = np.empty(indptr_b[-1], dtype=np.int64)
        indices_b[self._ju_pos] = self.ju_indices
        indices_b[self._row_pos] = n + np.arange(r)[:, None]
        indices_b[indptr_b[n]:] = np.tile(np.arange(n + r), r)
        self.indptr, self.indices = indptr_b, indices_b
        # one matrix object, its values overwritten: splu copies them into its factors
        # (a scipy constructor per Newton step costs as much as the evaluation)
        self._matrix = sp.csc_matrix((np.zeros(indptr_b[-1]), indices_b, indptr_b),
                                     shape=(n + r, n + r))

    def same(self, indptr: np.ndarray, indices: np.ndarray) -> bool:
        return (indptr.size == self.ju_indptr.size and indices.size == self.ju_indices.size
                and np.array_equal(indptr, self.ju_indptr)
                and np.array_equal(indices, self.ju_indices))

    def matrix(self, ju_data: np.ndarray, G_lam: np.ndarray, row: np.ndarray) -> sp.csc_matrix:
        """The bordered matrix with these values (``ju_data`` in ``Ju``'s pattern;
        ``G_lam`` of shape ``(n,)`` or ``(n, r)``, ``row`` of shape ``(n + 1,)`` or
        ``(r, n + r)``)."""
        n, r = self.n, self.r
        G_lam, row = np.reshape(G_lam, (n, r)), np.reshape(row, (r, n + r))
        data = self._matrix.data
        data[self._ju_pos] = ju_data
        data[self._row_pos] = row[:, :n]
        # the border columns, each its n entries then the r of the corner block
        data[self.indptr[n]:] = np.vstack([G_lam, row[:, n:]]).T.ravel()
        return self._matrix
