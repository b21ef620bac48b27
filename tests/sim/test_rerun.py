"""``--rerun`` writes a recording that the Rerun SDK reads back with the logged entities."""

import json

import numpy as np
import pytest

pytest.importorskip("rerun")


def _scalars(store, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(sim_time [s], value) of a scalar entity, read back from the recording."""
    times, values = [], []
    for chunk in store.stream():
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        times += batch.column("sim_time").cast("int64").to_pylist()
        values += [v[0] for v in batch.column("Scalars:scalars").to_pylist()]
    order = np.argsort(times)
    return np.asarray(times)[order] * 1e-9, np.asarray(values)[order]


def test_run_logs_a_recording_rerun_reads_back(tmp_path):
    from rerun.chunk import RrdReader

    from qpforce.cli import main

    path = tmp_path / "walk.rrd"
    assert main(["run", "driven-walk", "--duration", "0.6", "--rerun", str(path), "--quiet",
                 "--out", str(tmp_path / "run")]) == 0
    store = RrdReader(str(path)).store()
    entities = set(store.schema().entity_paths())
    for entity in ("/world/robot/bodies", "/world/robot/links", "/world/com",
                   "/world/zmp/desired", "/world/zmp/measured", "/world/contact_forces",
                   "/world/push", "/metrics/com/x", "/metrics/com_ref/z",
                   "/metrics/solve_time_us"):
        assert entity in entities, entity
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["rerun_frames"] == 60  # every 10th of 600 ticks
    # the CoM height read back from the recording is the simulated one at the same instants
    t, z = _scalars(store, "/metrics/com/z")
    assert len(t) == 60
    log = np.load(tmp_path / "run" / "log.npz")
    ticks = np.rint(t / 1e-3).astype(int) - 1  # logged after the step of tick k, at (k+1) dt
    np.testing.assert_allclose(z, log["com"][ticks, 2], atol=1e-12)


def test_a_live_viewer_without_a_display_is_refused(monkeypatch, model1):
    from qpforce import simulate, solvers
    from qpforce.errors import ConfigError
    from qpforce.scenarios import make_scenario

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("os.name", "posix")
    with pytest.raises(ConfigError, match="needs a display.*rrd"):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.01, rerun="spawn")
