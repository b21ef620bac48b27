"""What a run is judged by: ``metrics`` (metrics.json), ``energy`` (the passivity budget)
and ``plots`` (the figures)."""

from .energy import energy_budget
from .metrics import compute_metrics

__all__ = ["compute_metrics", "energy_budget"]
