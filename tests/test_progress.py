"""The one progress-bar format (elastocav.progress): on/off rule and what a bar shows."""

import io
import re
import sys

from elastocav.progress import progress_bar, progress_enabled


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_on_only_for_a_terminal_unless_forced(monkeypatch):
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert not progress_enabled() and progress_enabled(True)
    monkeypatch.setattr(sys, "stderr", _Terminal())
    assert progress_enabled() and not progress_enabled(False)


def test_bar_shows_description_time_in_seconds_and_eta(monkeypatch):
    stream = _Terminal()
    monkeypatch.setattr(sys, "stderr", stream)
    with progress_bar(853.0, description="simulate") as bar:
        bar.update(300.0)
        bar.refresh()
    text = stream.getvalue()
    assert "simulate:" in text and "300.0/853.0 s" in text
    assert re.search(r"\d+\.\d s elapsed, ETA (\?|\d+\.\d s)\]", text), text


def test_counting_bar_and_silenced_bar(monkeypatch):
    stream = _Terminal()
    monkeypatch.setattr(sys, "stderr", stream)
    with progress_bar(10, description="sweep", unit="job") as bar:
        bar.update(3)
        bar.refresh()
    assert "3/10 job" in stream.getvalue()
    quiet = _Terminal()
    monkeypatch.setattr(sys, "stderr", quiet)
    with progress_bar(10, description="sweep", enabled=False) as bar:
        bar.update(3)
    assert quiet.getvalue() == ""
