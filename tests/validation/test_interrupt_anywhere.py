"""Ctrl-C at any point of a 3D step leaves a checkpoint that resumes bit for bit.

``elastocav simulate`` promises that an interrupted run, resumed, gives the uninterrupted answer
to the bit (tests/test_cli_interrupt.py sends SIGINT at a random moment). A SIGINT handler raises
at the next line Python executes, so these tests do that deterministically: a trace function
raises ``KeyboardInterrupt`` at the k-th line executed in the modules that hold or change the
state a checkpoint stores (the loop, the steppers, the far-field filter, the events, the
observers; an interrupt inside the exchange or the kernels is one at the line that called them,
as nothing there is stored). The checkpoint then written must be the one an uninterrupted run
writes after the same number of steps (``max_steps``), and resuming from it must repeat the
uninterrupted run. Before the fix (the loop's step transaction, validation/loop.py) 6 of 78
interrupts spread over a 157-step run failed: inside the far-field update, between the
stepper's accepted attempt and the loop's new state, and after the state but before the
recorder (a save time lost).
"""

import linecache
import os
import shutil
import sys

import h5py
import numpy as np
import pytest

from elastocav import get_preset
from elastocav.validation import Box, sample_droplets, sample_nucleation, simulate_droplets
from elastocav.validation.results import SimulationResult

PARAMS = get_preset("fig3_breakage")
_HERE = os.path.dirname(sys.modules[simulate_droplets.__module__].__file__)
TRACED = {
    os.path.join(_HERE, name)
    for name in ("loop.py", "steppers.py", "far_field.py", "events.py", "observers.py")
}
# 13 droplets nucleate into an empty 30 um box in 10 s (test_nucleation.py's scene): etd2
# restarts its step control at each, so the run has nucleations, save times, rejected attempts
# and far-field updates within 129 steps (0.5 s)
BOX = Box(length=30.0, spacing=5.0)
NONE = sample_droplets(PARAMS, 30.0, rng=5, count=0)
KWARGS = dict(
    t_end=10.0,
    nucleation=sample_nucleation(PARAMS, 30.0, rate=1.0, t_end=10.0, rng=5),
    save_times=np.linspace(0.0, 10.0, 5),
)

ONLY_AT_THE_END = dict(checkpoint_every=10**6, checkpoint_seconds=None)  # (and after Ctrl-C)


def run(**kw):
    return simulate_droplets(PARAMS, BOX, NONE, **KWARGS, **kw)


def _line(frame):
    source = linecache.getline(frame.f_code.co_filename, frame.f_lineno).strip()
    return source, frame.f_code.co_name


class Lines:
    """Trace function: counts the lines executed in :data:`TRACED`; raises KeyboardInterrupt at
    the ``stop``-th (None: never) or, with ``log``, records (source line, function) of each."""

    def __init__(self, stop=None, log=False):
        self.stop, self.count, self.log, self.where = stop, 0, [] if log else None, None

    def __call__(self, frame, event, arg):
        if frame.f_code.co_filename not in TRACED:
            return None
        if event == "line":
            self.count += 1
            if self.log is not None:
                self.log.append(_line(frame))
            if self.count == self.stop:
                self.where = _line(frame)
                sys.settrace(None)
                raise KeyboardInterrupt
        return self

    def run(self, **kw):
        before = sys.gettrace()  # a coverage tool's, if any
        sys.settrace(self)
        try:
            return run(**kw)
        finally:
            sys.settrace(before)


def read(path):
    """Everything a resume reads from a checkpoint (and what it reports), wall time aside."""
    with h5py.File(path, "r") as h5:
        result = SimulationResult.read(h5)
        state = {k: np.array(v) for k, v in h5["state"].items()}
        state.update(h5["state"].attrs)
    diag = {k: v for k, v in result.diagnostics.items() if k not in ("wall_time", "stop_reason")}
    arrays = {k: getattr(result, k) for k in ("times", "radii", "cavitation_times", "fields")}
    return diag, arrays, state


def assert_same_checkpoint(a, b, where):
    (diag_a, arrays_a, state_a), (diag_b, arrays_b, state_b) = a, b
    assert diag_a == diag_b, where
    for k in arrays_a:
        np.testing.assert_array_equal(arrays_a[k], arrays_b[k], err_msg=f"{k} at {where}")
    assert state_a.keys() == state_b.keys(), where
    for k in state_a:  # bit for bit: NaN where NaN (padding), the same bits elsewhere
        np.testing.assert_array_equal(state_a[k], state_b[k], err_msg=f"state/{k} at {where}")


@pytest.fixture(scope="module")
def traced(tmp_path_factory):
    """The uninterrupted run and the (source, function) of every traced line it executed, with
    a checkpointer as in the interrupted runs (it adds lines), writing only at the end."""
    run()  # fills the module-level caches: later runs execute the same lines as this one
    lines = Lines(log=True)
    full = lines.run(checkpoint=tmp_path_factory.mktemp("traced") / "run.h5", **ONLY_AT_THE_END)
    return full, lines.log


MARKS = {
    # the first step in which a droplet nucleates (stepper restart, material removed)
    "nucleation": ("born = pending[", "apply", 0),
    # the first step after a rejected attempt (etd2 retries with a smaller dt)
    "rejection": ("smaller = snap_to_ladder(", "_advance", 0),
    # the first step landing on a save time after t = 0 (recorded at the start)
    "save time": ("self._radii.append(", "observe", 1),
}


def window(log, mark):
    """Line numbers (1-based, as Lines counts) of one step where the bug lived: from its
    accepted attempt (etd2 ``self.error_last = err``) to the next step's start inclusive (the
    commit, the events, the observers, the next step's memory taken)."""
    source, function, nth = MARKS[mark]
    m = [i for i, (src, fn) in enumerate(log) if src.startswith(source) and fn == function][nth]
    accepts = [i for i, (src, _) in enumerate(log) if src == "self.error_last = err"]
    starts = [
        i for i, (src, fn) in enumerate(log) if src == "t = state.t" and fn == "run_time_loop"
    ]
    # the accepted attempt of the marked step: before the mark, or after it for a rejection
    accept = (
        min(i for i in accepts if i > m)
        if function == "_advance"
        else max(i for i in accepts if i < m)
    )
    return range(accept + 1, min(i for i in starts if i > accept) + 2)


def check_interrupts(ks, log, tmp_path):
    """Interrupt at each line number of ``ks``; compare each checkpoint with the one of an
    uninterrupted run stopped after as many steps. Returns the step counts seen."""
    references = {}
    for k in ks:
        ckpt = tmp_path / f"{k}.h5"
        lines = Lines(stop=k)
        part = lines.run(checkpoint=ckpt, **ONLY_AT_THE_END)
        assert part.diagnostics["stop_reason"] == "interrupted", lines.where
        assert lines.where == log[k - 1]  # it landed where the uninterrupted run had that line
        steps = part.diagnostics["steps"]
        if steps not in references:
            ref = tmp_path / f"ref{steps}.h5"
            run(checkpoint=ref, **ONLY_AT_THE_END, max_steps=steps)
            references[steps] = read(ref)
        assert_same_checkpoint(read(ckpt), references[steps], lines.where)
        os.remove(ckpt)
    return set(references)


def test_an_interrupt_at_any_line_of_a_nucleation_step_leaves_the_uninterrupted_checkpoint(
    traced, tmp_path
):
    """Every line from the accepted attempt of the first nucleation step to the next step's
    start (125 interrupts, 13.6 s at load 2; the other marks in the slow test below)."""
    full, log = traced
    assert full.diagnostics["nucleated"] == 13 and full.diagnostics["steps"] == 129
    ks = window(log, "nucleation")
    assert 50 < len(ks) < 200, len(ks)  # the step's commit, events and observers
    steps = check_interrupts(ks, log, tmp_path)
    assert len(steps) == 2, steps  # the window ends past a step boundary: both sides seen


@pytest.mark.slow
def test_an_interrupt_anywhere_in_the_run_leaves_the_uninterrupted_checkpoint(traced, tmp_path):
    """The rejection and save-time windows line by line, and every 500th line of the whole run
    (328 interrupts; 42 s at load 0.6 on the shared machine)."""
    _, log = traced
    # the loop's try block (an interrupt before it or in the observers' finish propagates: no
    # step has begun, or the run is over and its checkpoint being written)
    start = log.index(("for obs in observers:", "run_time_loop"))  # its first line
    end = next(i for i, (src, _) in enumerate(log) if src.startswith('if stop_reason == "inter'))
    every = range(start + 1, end + 1, 500)  # (Lines counts from 1)
    ks = sorted({*window(log, "rejection"), *window(log, "save time"), *every})
    assert len(check_interrupts(ks, log, tmp_path)) > 100


@pytest.mark.parametrize("where", ["far_field.update", "advance returned", "before the recorder"])
def test_a_run_interrupted_inside_a_step_resumes_to_the_uninterrupted_answer(
    traced, tmp_path, where
):
    """End to end at the three kinds of places that failed before the fix (module docstring)."""
    full, log = traced
    after = {
        "far_field.update": ("rate = np.where(", "update"),
        "advance returned": ("if dt_taken < step_dt:", "run_time_loop"),
        "before the recorder": ("if not state.is_finite():", "run_time_loop"),
    }[where]
    at = [i for i, (src, fn) in enumerate(log) if src.startswith(after[0]) and fn == after[1]]
    if where == "before the recorder":  # in the step that lands on the third save time
        save = [i for i, (src, _) in enumerate(log) if src.startswith("self._radii.append(")][2]
        k = max(i for i in at if i < save) + 1
    else:  # the 40th time: well into the run, with step-control and far-field history
        k = at[40] + 1
    ckpt = tmp_path / "run.h5"
    lines = Lines(stop=k)
    part = lines.run(checkpoint=ckpt, **ONLY_AT_THE_END)
    assert part.diagnostics["stop_reason"] == "interrupted", lines.where
    assert lines.where == log[k - 1]
    resumed = run(checkpoint=ckpt, resume=True)
    assert resumed.diagnostics["steps"] == full.diagnostics["steps"]
    np.testing.assert_array_equal(resumed.times, full.times)
    np.testing.assert_array_equal(resumed.radii, full.radii)  # bit for bit
    np.testing.assert_array_equal(resumed.cavitation_times, full.cavitation_times)


def test_a_second_interrupt_before_the_first_resumed_step_keeps_the_checkpoint(traced, tmp_path):
    """Interrupted again before the first step after a resume: etd2's restored field modes (not
    yet used) must go into the new checkpoint too, else the next resume recomputes them from the
    field (other bits)."""
    full, log = traced
    k = [i for i, (src, fn) in enumerate(log) if src == "self.error_last = err"][60] + 1
    ckpt = tmp_path / "run.h5"
    Lines(stop=k).run(checkpoint=ckpt, **ONLY_AT_THE_END)
    first = read(ckpt)
    assert "modes" in first[2]  # etd2's modes of the last field are in it
    # the resumed run (on a copy: a finished run rewrites its checkpoint), interrupted when it
    # first asks for a step, before its first attempt
    copy = tmp_path / "copy.h5"
    shutil.copy(ckpt, copy)
    again = Lines(log=True)
    simulate = again.run(
        checkpoint=copy, resume=True, max_steps=first[2]["steps"] + 1, **ONLY_AT_THE_END
    )
    assert simulate.diagnostics["steps"] == first[2]["steps"] + 1
    stop = next(i for i, (src, fn) in enumerate(again.log) if fn == "_propose") + 1
    part = Lines(stop=stop).run(checkpoint=ckpt, resume=True, **ONLY_AT_THE_END)
    assert part.diagnostics["stop_reason"] == "interrupted"
    assert part.diagnostics["steps"] == first[2]["steps"]
    assert_same_checkpoint(read(ckpt), first, "second interrupt")
    resumed = run(checkpoint=ckpt, resume=True)
    np.testing.assert_array_equal(resumed.radii, full.radii)
