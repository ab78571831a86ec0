"""DDP and minimax DDP (Morimoto, Zeglin and Atkeson 2003)."""

from core.ddp.problem import DDPProblem
from core.ddp.solver import DDPResult, solve

__all__ = ["DDPProblem", "DDPResult", "solve"]
