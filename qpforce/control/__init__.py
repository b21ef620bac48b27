"""The controller: from the measured state to joint torques, with no simulator in sight.

``state`` (RobotState), ``kinematics`` (pinocchio), ``gains``, ``gaf`` (eqs. 13, 15, 23),
``attitude`` (eqs. 19, 24), ``zmp`` (the ZMP and its truncation), ``floating`` (eqs. 14, 15,
20), ``torque`` (eq. 12), ``balance`` (BalanceController: the tick's pipeline), ``swc``
(Symmetric Walking Control, Sec. IV) and ``placement`` (the swing foot's target, eq. 22).
"""

from .balance import BalanceController, BalanceReference, ControllerConfig, ControlOutput
from .gains import GAIN_PRESETS, PAPER_GAINS, STIFF_GAINS, BalanceGains, PDGains
from .kinematics import Kinematics
from .placement import CapturePointPlacement, MirrorPlacement, make_placement
from .state import RobotState
from .swc import SWCConfig, SymmetricWalkingController
from .torque import TorqueLayer

__all__ = [
    "GAIN_PRESETS", "PAPER_GAINS", "STIFF_GAINS", "BalanceController", "BalanceGains",
    "BalanceReference", "CapturePointPlacement", "ControlOutput", "ControllerConfig",
    "Kinematics", "MirrorPlacement", "PDGains", "RobotState", "SWCConfig",
    "SymmetricWalkingController", "TorqueLayer", "make_placement",
]
