"""PI²-WG: path-integral learning of RABBIT's HZD gait parameters (Anjidani et al. 2017)."""

from core.pi2.learning import LearningResult, LearningStopped, Settings, learn, test_walk
from core.pi2.scenarios import GAITS, SCENARIOS

__all__ = ["GAITS", "LearningResult", "LearningStopped", "SCENARIOS", "Settings", "learn",
           "test_walk"]
