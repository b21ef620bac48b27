"""The simulated robot and the loop that runs a controller on it.

``plant`` (MujocoPlant, Push), ``ground`` (the paper's corner spring-dampers), ``conditions``
(realistic or the paper's simulator), ``faults`` (latency, noise and actuation faults between
plant and controller), ``variations`` (model errors and uneven ground), ``loop`` (simulate,
SimulationLog) and ``video``.
"""

from .conditions import PlantConditions, make_conditions
from .faults import FaultInjector, Faults
from .ground import CornerSpringGround
from .loop import SimulationLog, simulate
from .plant import MujocoPlant, Push
from .variations import PlantVariation

__all__ = ["CornerSpringGround", "FaultInjector", "Faults", "MujocoPlant", "PlantConditions",
           "PlantVariation", "Push", "SimulationLog", "make_conditions", "simulate"]
