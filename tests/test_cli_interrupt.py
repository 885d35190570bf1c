"""Ctrl-C (SIGINT) during ``elastocav reduced``, ``simulate``, ``run`` and ``figures`` (issue 12).

Each command runs in a subprocess whose stderr is a pseudo-terminal, so its progress bar is on
(the default for a terminal) and tells the test that the computation has started; then SIGINT goes
to the command's process group, as a terminal's Ctrl-C does. Expected: exit status 130, one clear
line saying what happened (and how to resume where the command can), no traceback, and no result
presented as final (no --out file, nothing on stdout); a resumed simulate gives the uninterrupted
answer.
"""

import fcntl
import json
import os
import pty
import select
import signal
import struct
import subprocess
import sys
import termios
import time

import pytest

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and pty")


def _start(argv, cwd):
    master, slave = pty.openpty()
    # a terminal 120 columns wide (a fresh pty has 0 columns, and tqdm then draws nothing)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
    process = subprocess.Popen(
        [sys.executable, "-m", "elastocav", *argv],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=slave,
        start_new_session=True,  # its own process group, like a job in a terminal
    )
    os.close(slave)
    return process, master


def _read(master, timeout):
    ready, _, _ = select.select([master], [], [], timeout)
    if not ready:
        return ""
    try:
        return os.read(master, 65536).decode(errors="replace")
    except OSError:  # the child closed the terminal
        return ""


def _interrupt_when(process, master, marker, *, after=0.5, limit=120.0):
    """Wait until ``marker`` appears on the terminal, wait ``after`` s more, send SIGINT; return
    (exit status, terminal text, stdout)."""
    text, start = "", time.monotonic()
    while marker not in text:
        assert process.poll() is None, f"ended before {marker!r} appeared: {text}"
        assert time.monotonic() - start < limit, f"{marker!r} never appeared: {text}"
        text += _read(master, 1.0)
    time.sleep(after)
    assert process.poll() is None, "the command finished before the interrupt; make it longer"
    os.killpg(process.pid, signal.SIGINT)
    stdout, _ = process.communicate(timeout=60)
    while True:
        chunk = _read(master, 0.5)
        if not chunk:
            break
        text += chunk
    os.close(master)
    return process.returncode, text, stdout.decode()


def _last_line(text):
    lines = [line.strip() for line in text.replace("\r", "\n").splitlines() if line.strip()]
    return lines[-1]


def _check_clean_interrupt(code, text, stdout, command):
    assert code == 130, text
    assert "Traceback" not in text, text
    assert stdout == "", stdout  # no result presented
    line = _last_line(text)
    assert line.startswith(f"elastocav {command}: ") and "interrupted" in line, line
    return line


SIMULATE = ["simulate", "--box", "60", "--grid-spacing", "2", "--seed", "4", "--t-end", "600"]


def test_simulate_interrupt_leaves_a_checkpoint_and_resumes_to_the_same_answer(tmp_path):
    out = tmp_path / "run.h5"
    process, master = _start([*SIMULATE, "--out", str(out)], tmp_path)
    # the bar's description starts with "simulate 3D" (validation/simulate.py names the scheme)
    code, text, stdout = _interrupt_when(process, master, "simulate 3D", after=0.5)
    line = _check_clean_interrupt(code, text, stdout, "simulate")
    assert "--resume" in line and "run.h5.checkpoint" in line
    assert not out.exists() and (tmp_path / "run.h5.checkpoint").exists()
    resumed = subprocess.run(
        [sys.executable, "-m", "elastocav", *SIMULATE, "--out", str(out), "--resume", "--json"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
    )
    whole = subprocess.run(
        [sys.executable, "-m", "elastocav", *SIMULATE, "--json"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
    )
    a, b = json.loads(resumed.stdout), json.loads(whole.stdout)
    assert out.exists() and not (tmp_path / "run.h5.checkpoint").exists()
    # the checkpoint holds the complete state: resuming gives the uninterrupted run's numbers
    for key in ("n", "R_mean", "R_std", "cavitated", "steps"):
        assert a[key] == b[key], key


def test_reduced_interrupt_writes_nothing(tmp_path):
    out = tmp_path / "cell.h5"
    argv = ["reduced", "--n-cells", "400", "--out", str(out)]
    process, master = _start(argv, tmp_path)
    code, text, stdout = _interrupt_when(process, master, "root search for n")
    _check_clean_interrupt(code, text, stdout, "reduced")
    assert not out.exists()


def test_run_interrupt_writes_nothing(tmp_path):
    # the fast models answer in well under a second (the cell model's density and generations by
    # its fast path), too fast to interrupt on purpose; a 3D scene in a 150 um box runs for
    # about 8 s (2.7 s measured at 100 um on the shared machine): the interrupt comes during it
    scene = tmp_path / "box.toml"
    scene.write_text(
        'preset = "fig2_neo_hookean"\nobservables = ["size_distribution"]\nseed = 1\n'
        '[domain]\nbox = "150 um"\ngrid_spacing = "5 um"\n'
    )
    process, master = _start(["run", "--model", "3d", str(scene)], tmp_path)
    code, text, stdout = _interrupt_when(process, master, "simulate 3D")
    _check_clean_interrupt(code, text, stdout, "run")
    assert not (tmp_path / "elastocav-run.h5").exists()
    assert not (tmp_path / "elastocav-run.png").exists()


def test_run_interrupted_while_plotting_leaves_no_half_result(tmp_path, monkeypatch):
    """The .h5 is written before the plot (matplotlib's import alone takes about a second): a
    Ctrl-C then removes it again, so that the files come as a pair or not at all."""
    from elastocav.app.cli import main
    from elastocav.app.runner import RunResult

    def interrupted_plot(self, path):
        assert (tmp_path / "run.h5").exists()  # the interrupt comes after the .h5 was written
        raise KeyboardInterrupt

    monkeypatch.setattr(RunResult, "plot", interrupted_plot)
    assert main(["run", "--model", "theory", "--out", str(tmp_path / "run.h5")]) == 130
    assert not (tmp_path / "run.h5").exists() and not (tmp_path / "run.png").exists()


def test_figures_interrupt_stops_the_workers_and_draws_nothing_half(tmp_path):
    argv = ["figures", "--quick", "--only", "fig3", "--out-dir", str(tmp_path / "f")]
    process, master = _start(argv, tmp_path)
    start = time.monotonic()
    code, text, stdout = _interrupt_when(process, master, "figures:", after=3.0)
    _check_clean_interrupt(code, text, stdout, "figures")
    assert time.monotonic() - start < 60  # the worker processes were stopped, not waited for
    assert not (tmp_path / "f" / "fig3.png").exists()


def test_a_swallowed_interrupt_is_still_seen_by_the_command():
    """A model loop that catches Ctrl-C to stop cleanly cannot make the command present its
    partial result: the CLI's handler remembers the signal (elastocav.app.interrupts)."""
    from elastocav.app import interrupts

    before = signal.getsignal(signal.SIGINT)  # SIG_IGN where the suite runs as a background job
    with interrupts.watching():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)  # the handler runs here
        except KeyboardInterrupt:
            pass  # what a model loop does
        assert interrupts.interrupted()
        with pytest.raises(KeyboardInterrupt):
            interrupts.raise_if_interrupted()
    assert signal.getsignal(signal.SIGINT) is before  # the watch restores what was there
    # and the watch, ended normally, leaves no stale interrupt for later callers (it used to abort
    # the rest of the test session through a command's raise_if_interrupted)
    assert not interrupts.interrupted()
    interrupts.raise_if_interrupted()
