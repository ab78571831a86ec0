"""Gaussian elimination with partial pivoting for the small dense systems of the kernels."""

from core.no_refcount import no_refcount


@no_refcount
def solve(A, b, out):
    """out = A⁻¹ b by Gaussian elimination with partial pivoting (A and b are overwritten).
    Allocation-free, so the per-sample kernels and the DDP backward pass call it on their own
    scratch."""
    n = b.shape[0]
    for col in range(n):
        piv = col
        for r in range(col + 1, n):
            if abs(A[r, col]) > abs(A[piv, col]):
                piv = r
        if piv != col:
            for c in range(n):
                A[col, c], A[piv, c] = A[piv, c], A[col, c]
            b[col], b[piv] = b[piv], b[col]
        for r in range(col + 1, n):
            f = A[r, col] / A[col, col]
            for c in range(col, n):
                A[r, c] -= f * A[col, c]
            b[r] -= f * b[col]
    for r in range(n - 1, -1, -1):
        s = b[r]
        for c in range(r + 1, n):
            s -= A[r, c] * out[c]
        out[r] = s / A[r, r]



__all__ = ["solve"]
