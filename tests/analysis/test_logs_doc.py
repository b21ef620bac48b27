"""docs/logs.md lists every array of log.npz and every key of metrics.json a run writes."""

import json
import re
from pathlib import Path

import numpy as np

from qpforce.cli import main

DOC = Path(__file__).resolve().parents[2] / "docs" / "logs.md"


def test_every_log_array_and_metric_is_documented(tmp_path):
    out = tmp_path / "walk"
    assert main(["run", "driven-walk", "--duration", "0.4", "--quiet", "--out", str(out)]) == 0
    documented = set(re.findall(r"`([A-Za-z0-9_]+)`", DOC.read_text()))
    arrays = set(np.load(out / "log.npz").files)
    keys = set(json.loads((out / "metrics.json").read_text()))
    assert arrays - documented == set(), "log.npz arrays missing from docs/logs.md"
    assert keys - documented == set(), "metrics.json keys missing from docs/logs.md"
