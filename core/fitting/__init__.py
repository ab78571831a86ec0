"""Parametric fits of value functions (thesis Ch. 4): robust outlier removal, SVD least
squares, and an exhaustive search over subsets of basis functions."""
