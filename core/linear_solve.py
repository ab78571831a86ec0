"""Gaussian elimination with partial pivoting for the small dense systems of the kernels."""

from core.no_refcount import no_refcount


@no_refcount
def solve_rows(A, B):
    """B ← B A⁻ᵀ in place: each row b of B (r, n) becomes the solution x of A x = b. A (n, n)
    is overwritten with its eliminated form. Allocation-free, so the per-sample kernels and
    the DDP backward pass can call it on their own scratch."""
    n = A.shape[0]
    for col in range(n):
        piv = col
        for r in range(col + 1, n):
            if abs(A[r, col]) > abs(A[piv, col]):
                piv = r
        if piv != col:
            for c in range(n):
                A[col, c], A[piv, c] = A[piv, c], A[col, c]
            for b in range(B.shape[0]):
                B[b, col], B[b, piv] = B[b, piv], B[b, col]
        for r in range(col + 1, n):
            f = A[r, col] / A[col, col]
            for c in range(col, n):
                A[r, c] -= f * A[col, c]
            for b in range(B.shape[0]):
                B[b, r] -= f * B[b, col]
    for b in range(B.shape[0]):
        for r in range(n - 1, -1, -1):
            s = B[b, r]
            for c in range(r + 1, n):
                s -= A[r, c] * B[b, c]
            B[b, r] = s / A[r, r]


__all__ = ["solve_rows"]
