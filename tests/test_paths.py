"""What stands in the way of an output path."""

from qpforce.paths import file_in_the_way


def test_a_file_in_the_path_or_its_parents_is_found(tmp_path):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    assert file_in_the_way(tmp_path / "new" / "dir") is None
    assert file_in_the_way(blocker) == blocker
    assert file_in_the_way(blocker, include_self=False) is None
    assert file_in_the_way(blocker / "run" / "x") == blocker
    assert file_in_the_way(blocker / "x.toml", include_self=False) == blocker
