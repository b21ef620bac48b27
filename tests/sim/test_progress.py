"""Progress on stderr: tqdm's bar on a terminal, plain lines through a pipe or into a file."""

import io
import sys

import pytest
from tqdm import tqdm

from qpforce.sim import progress
from qpforce.sim.progress import PlainProgress, bar_on_screen, progress_bar


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_bar_into_a_pipe_writes_plain_lines_without_carriage_returns(monkeypatch):
    """``qpforce run squat 2>log.txt`` filled the file with tqdm's redraws, each after a
    '\\r': through a pipe or into a file the progress is a line at each tenth."""
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    with progress_bar(300, "squat/pinv", "s simulated", unit_scale=1e-3) as bar:
        assert isinstance(bar, PlainProgress) and not bar_on_screen()
        for _ in range(100):
            bar.update(3)
        bar.write("  a cell: ok")
    text = stream.getvalue()
    assert "\r" not in text and "\x1b" not in text
    lines = text.splitlines()
    assert len(lines) == 11, lines  # 10 %, 20 %, ..., 100 %, the written line
    assert lines[4].startswith("squat/pinv:  50% 0.15/0.3 s simulated [00:")
    assert lines[4].endswith(" left]") and " elapsed, " in lines[4]
    assert lines[9].startswith("squat/pinv: 100% 0.3/0.3 s simulated") and lines[10] == \
        "  a cell: ok"


def test_a_slow_bar_into_a_pipe_writes_a_line_every_ten_seconds(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    stream = io.StringIO()
    bar = PlainProgress(1000, "cells", "cells", stream, leave=False)
    for _ in range(6):  # a cell each 5 s, no tenth done: a line at the 2nd, 4th and 6th
        now[0] += 5.0
        bar.update(1)
    bar.close()  # leave=False: no last line
    assert stream.getvalue().splitlines() == [
        "cells:   0% 2/1000 cells [00:10 elapsed, 1:23:10 left]",
        "cells:   0% 4/1000 cells [00:20 elapsed, 1:23:00 left]",
        "cells:   1% 6/1000 cells [00:30 elapsed, 1:22:50 left]"]


def test_a_quiet_bar_into_a_pipe_writes_nothing(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    with progress_bar(10, "run", "ticks", enabled=False) as bar:
        bar.update(10)
    assert stream.getvalue() == ""


def test_a_bar_on_a_terminal_is_tqdms(monkeypatch):
    stream = Terminal()
    monkeypatch.setattr(sys, "stderr", stream)
    with progress_bar(10, "run", "ticks") as bar:
        assert isinstance(bar, tqdm) and bar_on_screen()
        bar.update(10)
    assert "\r" in stream.getvalue() and "run: 100%|" in stream.getvalue()


@pytest.mark.parametrize("stream", [None, io.StringIO()])
def test_a_closed_or_missing_stream_is_no_terminal(stream):
    if stream is not None:
        stream.close()
    assert not progress.is_terminal(stream)
