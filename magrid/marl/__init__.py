"""Multi-agent view of a grid: one PettingZoo agent per substation, and the coordinator."""

from magrid.marl.coordinator import Coordinator, Resolution
from magrid.marl.parallel_env import SubstationParallelEnv

__all__ = ["Coordinator", "Resolution", "SubstationParallelEnv"]
