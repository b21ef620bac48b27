"""Walking scenarios with Symmetric Walking Control (Sec. V-C, Figs. 11-12).

``driven-walk``: balancing off (f_xu = f_yu = 0), CoM height held at 0.8 m, walking started by
a push, then the paper's pushes on the base link (0.1 s each): 1500 N from the front, 1500 N
from the back, 1000 N from the left, 1000 N from the right, 500 N from the left.
``speed-walk``: SWC plus CoM velocity feedback through f_u toward 1 m/s, with a -1500 N push
at 4-4.1 s.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..control.balance import BalanceController, BalanceReference, ControllerConfig
from ..control.gains import PDGains
from ..control.swc import SWCConfig, SymmetricWalkingController
from ..robots.posture import standing_configuration
from ..robots.spec import RobotModel
from ..sim.plant import Push
from .base import Scenario, validate_config

PAPER_DRIVEN_PUSHES = (
    (-1500.0, 0.0), (1500.0, 0.0), (0.0, -1000.0), (0.0, 1000.0), (0.0, -500.0))


@dataclass(frozen=True)
class WalkConfig:
    """Walking references and pushes.

    Attributes:
        com_height_m: held CoM height (paper 0.8 m).
        start_push_N, start_push_s: the push that starts the walk (about 0.5 m/s).
        swc_start_s: SWC takes over from double support at this time [s].
        speed_mps: desired forward CoM speed (None: externally driven, no feedback).
        speed_gain_Ns_per_m: K_D of the CoM velocity feedback (speed-walk).
        speed_integral_gain_N_per_m: K_I of its integral term (0: proportional only), see
            :meth:`~qpforce.control.swc.SymmetricWalkingController.speed_integral_force`.
        pushes: (start [s], fx [N], fy [N]) on the base link, 0.1 s each.
        push_offset_s: every push of ``pushes`` starts this much later [s] (the same
            sequence at another gait phase).
        swc: SWC parameters.
        duration_s: default duration [s].
    """

    com_height_m: float = 0.80
    start_push_N: float = 375.0
    start_push_s: float = 0.2
    swc_start_s: float = 0.3
    speed_mps: float | None = None
    speed_gain_Ns_per_m: float = 200.0
    speed_integral_gain_N_per_m: float = 0.0
    pushes: tuple[tuple[float, float, float], ...] = ()
    push_duration_s: float = 0.1
    push_offset_s: float = 0.0
    swc: SWCConfig = field(default_factory=SWCConfig)
    duration_s: float = 25.0

    def __post_init__(self) -> None:
        validate_config(self)


class WalkScenario(Scenario):
    """SWC walking; ``name`` is ``driven-walk`` or ``speed-walk``."""

    def __init__(self, name: str = "driven-walk", **config):
        self.name = name
        if "pushes" in config:
            config["pushes"] = tuple(tuple(p) for p in (config["pushes"] or ()))
        self.config = WalkConfig(**config)
        self.default_duration_s = self.config.duration_s

    def initial_state(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        return standing_configuration(robot, self.config.com_height_m), np.zeros(robot.nv)

    def reference(self, time_s: float) -> BalanceReference:
        c = self.config
        v = np.zeros(3)
        if c.speed_mps is not None and time_s >= c.swc_start_s:
            v[0] = c.speed_mps
        return BalanceReference(com_position=np.array([0.0, 0.0, c.com_height_m]),
                                com_velocity=v)

    def controller_config(self, base: ControllerConfig) -> ControllerConfig:
        c = self.config
        g = base.gains
        kp, kd = g.com.kp_vector, g.com.kd_vector
        kp[:2] = 0.0
        kd[:2] = 0.0 if c.speed_mps is None else c.speed_gain_Ns_per_m
        gains = replace(g, com=PDGains(tuple(kp), tuple(kd)))
        # the speed loop's integral term reaches the GAF as a desired acceleration (m c''_ref)
        return replace(base, gains=gains, transition_s=c.swc.exchange_transition_s,
                       gate_with_contact_flags=True,
                       com_feedforward=base.com_feedforward or (
                           c.speed_mps is not None and c.speed_integral_gain_N_per_m > 0))

    def make_controller(self, robot: RobotModel, distributor, config: ControllerConfig):
        return SymmetricWalkingController(
            BalanceController(robot, distributor, config), self.config.swc,
            start_s=self.config.swc_start_s,
            speed_integral_gain_N_per_m=self.config.speed_integral_gain_N_per_m)

    def pushes(self) -> list[Push]:
        c = self.config
        out = [Push(c.start_push_s, (c.start_push_N, 0.0, 0.0), 0.1)] if c.start_push_N else []
        out += [Push(t + c.push_offset_s, (fx, fy, 0.0), c.push_duration_s)
                for t, fx, fy in c.pushes]
        return out


def driven_walk(**config) -> WalkScenario:
    config.setdefault("pushes", tuple((5.0 + 4.0 * i, fx, fy)
                                      for i, (fx, fy) in enumerate(PAPER_DRIVEN_PUSHES)))
    return WalkScenario("driven-walk", **config)


def speed_walk(**config) -> WalkScenario:
    config.setdefault("speed_mps", 1.0)
    config.setdefault("pushes", ((4.0, -1500.0, 0.0),))
    config.setdefault("duration_s", 12.0)
    return WalkScenario("speed-walk", **config)
