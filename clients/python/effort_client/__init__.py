"""A typed Python client for effort's gRPC motion service (effort.v1.MotionService).

    from effort_client import Client
    client = Client("127.0.0.1:50051", token="...")
    motion = client.generate("a person waves both hands", regions={"left_upper": 1.3})
    motion.joints.shape  # (120, 22, 3)
"""
from .client import Client, Progress, Target
from .results import (Asked, Edit, Effort, EffortError, Efforts, Generation, ModelInfo, RegionEffort,
                    Skeleton, Transfer)

__version__ = "0.1.0"
__all__ = ["Client", "EffortError", "Asked", "RegionEffort", "Effort", "Efforts", "Generation", "Edit",
           "Transfer", "ModelInfo", "Skeleton", "Target", "Progress"]
