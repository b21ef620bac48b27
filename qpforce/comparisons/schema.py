"""The results table: one row per cell, every metric, the config, the versions, the machine.

``SCHEMA`` lists every column with its type and meaning; ``results.csv`` is written in this
column order and ``results.schema.json`` beside it.
"""

from __future__ import annotations

SCHEMA: dict[str, tuple[str, str]] = {
    "key": ("str", "cell id (readable prefix + config hash)"),
    "status": ("str", "ok | error"),
    "error": ("str", "exception text when status == error"),
    "scenario": ("str", "scenario name"),
    "distributor": ("str", "distributor (or controller) name"),
    "seed": ("int", "0 nominal; k > 0 perturbed initial velocities and plant masses"),
    "mu": ("float", "ground friction used (plant and controller); empty: no bound (paper)"),
    "push": ("str", "extra push T:FX,FY,FZ:DUR or empty"),
    "gains": ("str", "gain preset"),
    "robot": ("str", "robot name"),
    "conditions": ("str", "simulation conditions: realistic (the shipped model), paper, or "
                          "the shipped model with limits lifted (ideal-motors, no-joint-limits, "
                          "unlimited)"),
    "settings": ("str", "the scenario's settings as JSON (compare --set), empty: none"),
    "distributor_options": ("str", "the distributor's options as JSON (compare "
                                   "--distributor-option), empty: none"),
    "duration_s": ("float", "simulated time [s]"),
    "fell": ("bool", "the run fell (docs/logs.md, Falls)"),
    "fall_cause": ("str", "why: low-com, non-foot-contact, tipped, tipping-at-end, "
                          "falling-at-end, diverged; empty without a fall"),
    "com_rms_x_m": ("float", "CoM tracking RMS x [m]"),
    "com_rms_y_m": ("float", "CoM tracking RMS y [m]"),
    "com_rms_z_m": ("float", "CoM tracking RMS z [m]"),
    "torso_rms_rad": ("float", "torso attitude RMS [rad]"),
    "zmp_rms_m": ("float", "measured vs desired ZMP RMS [m]"),
    "swing_rms_x_m": ("float", "floating-point (swing foot) RMS x [m], empty if none"),
    "swing_rms_y_m": ("float", "floating-point RMS y [m]"),
    "swing_rms_z_m": ("float", "floating-point RMS z [m]"),
    "friction_violations": ("int", "ticks with a commanded force outside the true cone"),
    "min_normal_force_N": ("float", "smallest commanded normal force [N]"),
    "foot_slip_m": ("float", "largest stance-foot horizontal travel [m]"),
    "steps": ("int", "support exchanges (walks); empty otherwise"),
    "leg_crossing_m": ("float", "walks: how far the feet stood side by side in the wrong "
                                "order [m] (docs/logs.md); empty otherwise"),
    "solver_failures": ("int", "failed distributions"),
    "fallbacks": ("int", "ticks that used a fallback"),
    "solve_median_us": ("float", "distribution time median [us]"),
    "solve_p99_us": ("float", "distribution time p99 [us]"),
    "tick_median_us": ("float", "controller tick median [us]"),
    "tick_p99_us": ("float", "controller tick p99 [us]"),
    "real_time_factor": ("float", "simulated / wall time"),
    "wall_time_s": ("float", "wall time of the run [s]"),
    "parallel_jobs": ("int", "cells run at the same time (timing is fair only when 1)"),
    "engine": ("str", "local | ray"),
    "qpforce_version": ("str", "package versions ..."),
    "numpy_version": ("str", ""),
    "mujoco_version": ("str", ""),
    "pinocchio_version": ("str", ""),
    "python_version": ("str", ""),
    "machine": ("str", "platform.machine() / processor / cpu count"),
    "hostname": ("str", "the host that ran the cell"),
}

TIMING_COLUMNS = ("solve_median_us", "solve_p99_us", "tick_median_us", "tick_p99_us",
                  "real_time_factor", "wall_time_s", "parallel_jobs", "engine", "hostname")
