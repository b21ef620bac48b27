"""What stands in the way of an output path."""

import sys

import pytest

from qpforce.paths import cannot_create_directory, directory_problem, file_in_the_way


def test_a_file_in_the_path_or_its_parents_is_found(tmp_path):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    assert file_in_the_way(tmp_path / "new" / "dir") is None
    assert file_in_the_way(blocker) == blocker
    assert file_in_the_way(blocker, include_self=False) is None
    assert file_in_the_way(blocker / "run" / "x") == blocker
    assert file_in_the_way(blocker / "x.toml", include_self=False) == blocker


def test_a_directory_that_can_be_made_is_tried_and_left_unmade(tmp_path):
    target = tmp_path / "new" / "deeper" / "dir"
    assert cannot_create_directory(target) is None
    assert not (tmp_path / "new").exists()  # nothing left behind
    assert cannot_create_directory(tmp_path) is None and tmp_path.is_dir()  # exists: kept
    assert directory_problem(target) is None


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs /proc")
def test_a_directory_the_system_refuses_is_reported_with_its_reason(tmp_path):
    reason = cannot_create_directory("/proc/qpforce-no-such/run")
    assert reason and "No such file" in reason
    assert "cannot be made" in directory_problem("/proc/qpforce-no-such/run")
    blocker = tmp_path / "afile"
    blocker.write_text("")
    assert directory_problem(blocker / "run") == f"{str(blocker)!r} is a file"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs /proc")
def test_cli_outputs_that_cannot_be_made_are_refused_before_the_run(capsys):
    from qpforce.cli import main

    assert main(["run", "squat", "--duration", "0.01", "--quiet",
                 "--out", "/proc/qpforce-no-such"]) == 2
    assert "cannot be made" in capsys.readouterr().err
    assert main(["bench", "--duration", "0.1", "--json", "/proc/qpforce-no-such/b.json"]) == 2
    assert "cannot be made" in capsys.readouterr().err


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs /proc")
def test_an_existing_directory_that_takes_no_files_is_refused_before_the_run(tmp_path, capsys):
    """An existing folder no file can be written into (/proc; a read-only one) passed the
    check, and the run, the sweep or the bench ended in a traceback when writing its
    results; a writable one is probed and left as it was."""
    from qpforce.cli import main
    from qpforce.paths import cannot_write_into

    assert cannot_write_into("/proc")
    assert directory_problem("/proc").startswith("it exists but takes no new files (")
    assert cannot_write_into(tmp_path) is None and not list(tmp_path.iterdir())
    assert main(["run", "squat", "--duration", "0.01", "--quiet", "--out", "/proc"]) == 2
    assert "'/proc' cannot be a directory, it exists but takes no new files" in \
        capsys.readouterr().err
    assert main(["bench", "--duration", "0.1", "--json", "/proc/b.json"]) == 2
    assert "its folder '/proc' cannot be a directory, it exists but takes no new" in \
        capsys.readouterr().err
    assert main(["robustness", "--faults", "inertia", "--scenarios", "squat", "--distributors",
                 "pinv", "--duration-scale", "0.001", "--jobs", "1", "--quiet",
                 "--out", "/proc"]) == 2
    assert "it exists but takes no new files" in capsys.readouterr().err


def test_a_file_path_that_is_a_directory_or_under_a_file_is_reported(tmp_path):
    from qpforce.paths import file_problem

    blocker = tmp_path / "afile"
    blocker.write_text("")
    assert file_problem(tmp_path / "new" / "x.json") is None  # its folder is made later
    assert file_problem(blocker) is None  # overwritten
    assert file_problem(tmp_path) == "it is a directory"
    assert file_problem(blocker / "x.json") == (f"its folder {str(blocker)!r} cannot be a "
                                                f"directory, {str(blocker)!r} is a file")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs /dev/null")
def test_a_thing_in_the_way_that_is_no_file_is_not_called_one(tmp_path):
    """/dev/null (a device) was "a file" in the message; a file in the way still is one."""
    assert directory_problem("/dev/null") == "'/dev/null' exists and is not a directory"
    assert directory_problem("/dev/null/run") == "'/dev/null' exists and is not a directory"
    (tmp_path / "afile").write_text("")
    assert directory_problem(tmp_path / "afile") == f"{str(tmp_path / 'afile')!r} is a file"
