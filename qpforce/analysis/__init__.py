"""What a run is judged by: ``metrics`` (metrics.json), ``energy`` (the passivity budget),
``falls`` (the signs of a fall after a push) and ``plots`` (the figures)."""

from .energy import energy_budget
from .metrics import compute_metrics

__all__ = ["compute_metrics", "energy_budget"]
