"""qpforce: passivity-based full-body force control for torque-controlled humanoids.

Implements Hyon & Cheng, "Passivity-Based Full-Body Force Control for Humanoids and
Application to Dynamic Balancing and Locomotion" (IROS 2006), with pluggable contact-force
distributors. Layers: state -> GAF (eqs. 13, 23) -> distribution (eqs. 9-11, 16-18, or a QP)
-> Jacobian-transpose torques (eq. 12) -> plant.
"""

from __future__ import annotations

import os as _os
import sys as _sys

# MuJoCo picks its OpenGL backend when it is first imported: render offscreen with EGL on a
# Linux machine without a display unless the user chose (qpforce.sim.video, --video).
if _sys.platform.startswith("linux") and not _os.environ.get("DISPLAY") \
        and not _os.environ.get("WAYLAND_DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "egl")

from . import analysis, comparisons, control, plugins, robots, scenarios, sim, solvers
from .analysis import energy, falls, metrics, plots
from .analysis.falls import FallSigns, FallSignThresholds, fall_signs
from .analysis.metrics import compute_metrics
from .control import placement
from .control.balance import (
    BalanceController,
    BalanceReference,
    ControllerConfig,
    ControlOutput,
)
from .control.gains import GAIN_PRESETS, PAPER_GAINS, STIFF_GAINS, BalanceGains, PDGains
from .control.kinematics import Kinematics
from .control.placement import (
    CapturePointPlacement,
    MirrorPlacement,
    make_placement,
    register_placement,
)
from .control.state import RobotState, mujoco_to_pinocchio, pinocchio_to_mujoco
from .control.torque import TorqueLayer
from .control.torso_reference import (
    FollowPelvisTorso,
    WaistGatedTorso,
    WorldTorso,
    make_torso_reference,
    register_torso_reference,
)
from .errors import (
    ConfigError,
    InvalidOptionError,
    InvalidProblemError,
    ModelError,
    PluginError,
    QPForceError,
    SolverError,
    UnknownKeyError,
    UnknownNameError,
    WorkerError,
    ZMPOutsideSupportError,
)
from .plugins import load_plugin
from .sim import conditions
from .sim.conditions import PlantConditions, make_conditions
from .sim.faults import Faults
from .sim.ground import CornerSpringGround
from .sim.loop import SimulationLog, simulate
from .sim.plant import MujocoPlant, Push
from .sim.variations import PlantVariation
from .solvers import ContactProblem, Distribution, DistributionStatus
from .solvers.support import SupportPolygon, convex_hull_indices

__version__ = "0.1.0"

__all__ = [
    "GAIN_PRESETS", "PAPER_GAINS", "STIFF_GAINS", "BalanceController", "BalanceGains",
    "BalanceReference", "CapturePointPlacement", "ConfigError", "CornerSpringGround",
    "ContactProblem", "ControlOutput", "ControllerConfig", "Distribution",
    "DistributionStatus", "FallSignThresholds", "FallSigns", "Faults", "FollowPelvisTorso",
    "InvalidOptionError", "InvalidProblemError", "Kinematics",
    "MirrorPlacement", "ModelError", "MujocoPlant", "PluginError", "PDGains", "PlantConditions",
    "PlantVariation", "Push", "QPForceError", "RobotState",
    "SimulationLog", "SolverError", "SupportPolygon", "TorqueLayer", "UnknownKeyError",
    "UnknownNameError", "WaistGatedTorso", "WorkerError", "WorldTorso",
    "ZMPOutsideSupportError", "convex_hull_indices", "mujoco_to_pinocchio",
    "analysis", "comparisons", "compute_metrics", "conditions", "control", "energy",
    "fall_signs", "falls",
    "load_plugin", "make_conditions", "make_placement", "make_torso_reference", "metrics",
    "pinocchio_to_mujoco", "placement", "plugins", "register_placement",
    "register_torso_reference",
    "plots", "robots", "scenarios", "sim", "simulate", "solvers",
]

plugins.mark_ready()  # what is registered from here on is the user's (worker processes)
