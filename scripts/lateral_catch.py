"""The largest sideways push a walk can catch by stepping, with and without crossing its legs.

A linear inverted pendulum across the walking direction (y, outward from the stance foot's
centre positive): CoM c, velocity c', omega = sqrt(g / h), the CoP p held at a sole's outer
edge (the best an ankle can do). With p constant for a time t,

    c(t) - p = (c0 - p) cosh(omega t) + (c0' / omega) sinh(omega t)
    c'(t)    = (c0 - p) omega sinh(omega t) + c0' cosh(omega t)

A step landing at time T catches the push if the capture point xi = c + c'/omega is then
within the new sole (its outer edge, half a sole width beyond its centre) and that centre
within the stepping leg's reach of its hip, the hip ``hip_m`` to its own side of the CoM:
c'(T) / omega <= reach + half_width + hip_m for a leg stepping out on its own side, and
reach + half_width - hip_m for a leg stepping across.

- crossing step: the swing foot goes straight to the capture point (across the stance foot),
  landing T1 after the push ends; the CoP on the stance foot's outer edge until then.
- crossing-free catch: the swing foot lands beside the stance foot (its centre ``gap_m``
  inside) at T1, the support goes to it, and the outer foot steps out, landing T2 later; the
  CoP on the stance foot's outer edge until T1, on the inner foot's outer edge after.

Prints, for the push's end T1 before the first touchdown and the outer step's duration T2,
the largest outward CoM velocity c0' caught either way, and the push that gives it to the
robot's mass in ``--push-duration`` seconds (pushes are on the pelvis; the gait's own lateral
velocity is ignored), for the CoM at ``--com`` metres from the stance foot's centre when the
push ends (outward positive; give several to see how much the answer depends on it).

    python scripts/lateral_catch.py              # Model I's walk: h 0.672 m, 75 kg
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def advance(c: float, v: float, p: float, omega: float, t: float) -> tuple[float, float]:
    """(c, c') after ``t`` s with the CoP at ``p`` (the LIP's closed form)."""
    ch, sh = math.cosh(omega * t), math.sinh(omega * t)
    return p + (c - p) * ch + v / omega * sh, (c - p) * omega * sh + v * ch


def largest_velocity(catch: Callable[[float], float], limit: float) -> float:
    """The largest c0' [m/s] in [0, 10] whose landing velocity ``catch(c0')`` is <= ``limit``
    (the landing velocity grows with c0'; bisection); 0 if even c0' = 0 is not caught."""
    lo, hi = 0.0, 10.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if catch(mid) <= limit else (lo, mid)
    return lo


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--height", type=float, default=0.672, help="CoM height [m]")
    parser.add_argument("--mass", type=float, default=75.0, help="robot mass [kg]")
    parser.add_argument("--half-width", type=float, default=0.05, help="half the sole's width [m]")
    parser.add_argument("--reach", type=float, default=0.49,
                        help="largest horizontal distance of a foot from its hip [m]")
    parser.add_argument("--hip", type=float, default=0.055,
                        help="each hip's lateral offset from the CoM [m]")
    parser.add_argument("--gap", type=float, default=0.10,
                        help="the inner foot's centre inside the stance foot's, beside it [m]")
    parser.add_argument("--com", type=float, nargs="+", default=[-0.03, 0.0],
                        help="the CoM's offset from the stance foot's centre at the push's "
                             "end, outward positive [m]")
    parser.add_argument("--push-duration", type=float, default=0.1, help="[s]")
    args = parser.parse_args()
    for name in ("height", "mass", "half_width", "reach", "push_duration", "hip", "gap"):
        value = getattr(args, name)
        if not (math.isfinite(value) and (value >= 0 if name in ("hip", "gap") else value > 0)):
            parser.error(f"--{name.replace('_', '-')} must be a finite number "
                         f"{'>= 0' if name in ('hip', 'gap') else '> 0'}, got {value}")
    if args.hip >= args.reach + args.half_width:
        parser.error(f"--hip {args.hip} leaves a step across no reach (give less than "
                     f"--reach + --half-width = {args.reach + args.half_width:g})")
    if not all(math.isfinite(c) for c in args.com):
        parser.error(f"--com must be finite numbers, got {args.com}")
    omega = math.sqrt(9.81 / args.height)
    edge = args.half_width
    outward = (args.reach + edge + args.hip) * omega  # c'(T) at the bound, a step out
    across = (args.reach + edge - args.hip) * omega  # a step across the stance foot
    push = args.mass / args.push_duration
    print(f"omega {omega:.2f} rad/s; a step out catches when c'(T) <= {outward:.2f} m/s at "
          f"touchdown, a step across when c'(T) <= {across:.2f} m/s")
    print(f"{'CoM [m]':>8}{'T1 [s]':>7}{'T2 [s]':>7}  {'crossing step':>22}  "
          f"{'crossing-free catch':>22}")
    for com in args.com:
        for t1 in (0.05, 0.1, 0.2, 0.3):
            for t2 in (0.2, 0.3):
                def crossing(v0: float, t1: float = t1, com: float = com) -> float:
                    return advance(com, v0, edge, omega, t1)[1]

                def two_steps(v0: float, t1: float = t1, t2: float = t2,
                              com: float = com) -> float:
                    c, v = advance(com, v0, edge, omega, t1)
                    return advance(c, v, -args.gap + edge, omega, t2)[1]

                cross = largest_velocity(crossing, across)
                free = largest_velocity(two_steps, outward)
                print(f"{com:>8.2f}{t1:>7.2f}{t2:>7.2f}  {cross:>8.2f} m/s ({cross * push:>5.0f} N)"
                      f"  {free:>8.2f} m/s ({free * push:>5.0f} N)")


if __name__ == "__main__":
    main()
