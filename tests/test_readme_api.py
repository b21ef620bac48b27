"""The README's Python snippets run as written, read from the README itself (durations
shortened so that the test stays quick; everything else is executed verbatim)."""

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def _shortened(code: str) -> str:
    code = re.sub(r"duration_s=\d+(\.\d*)?", "duration_s=0.5", code)
    return re.sub(r"dist, \d+(\.\d*)?,", "dist, 0.5,", code)


def test_readme_has_the_api_snippet():
    blocks = _python_blocks()
    assert len(blocks) == 1, "the README's API section is one self-contained snippet"
    assert _shortened(blocks[0]) != blocks[0], "the durations to shorten were not found"


def test_readme_api_snippet_runs(capsys):
    namespace: dict = {}
    exec(compile(_shortened(_python_blocks()[0]), str(README), "exec"), namespace)
    assert namespace["metrics"]["fell"] is False
    assert set(namespace["metrics"]["com_rms_m"]) == {"x", "y", "z"}
    assert namespace["walk"].conditions == "paper" and not namespace["walk"].fell
    faulty = namespace["faulty"]
    assert not faulty.fell and faulty.faults["latency_ticks"] == 5
    assert faulty.plant_variation["slope_deg"] == 5.0
    result, problem = namespace["result"], namespace["problem"]
    forces = result.forces_in_world
    assert result.status.name == "OPTIMAL" and forces.shape == (8, 3)
    # the net force and the ZMP asked for, checked independently of the distributor
    assert np.allclose(forces.sum(axis=0), [0.0, 0.0, 736.0], atol=1e-3)
    points = np.asarray(problem.points_in_world)
    zmp = (forces[:, 2] @ points[:, :2]) / forces[:, 2].sum()
    assert np.allclose(zmp, [0.02, 0.0], atol=1e-6)
    assert np.all(forces[:, 2] >= -1e-9)
    printed = capsys.readouterr().out
    assert "OPTIMAL (8, 3)" in printed
