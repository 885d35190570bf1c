"""The 3D loop's observers and checkpoints: wall-time schedule, stale temporaries, scheme registry."""

import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from elastocav import get_preset
from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation import observers as observers_module
from elastocav.validation.config import Integrator
from elastocav.validation.state import DropletProblem
from elastocav.validation.steppers import Stepper, make_stepper

PARAMS = get_preset("fig3_breakage")
BOX = Box(length=60.0, spacing=6.0)


def test_checkpoints_come_by_wall_time_as_well_as_by_steps(tmp_path, monkeypatch):
    """A clock that advances 25 s per reading: with every 60 s, every third step writes."""
    clock = iter(np.arange(0.0, 1e6, 25.0))
    monkeypatch.setattr(observers_module.time, "monotonic", lambda: float(next(clock)))
    writes = []
    real = observers_module.write_hdf5_atomic
    monkeypatch.setattr(
        observers_module, "write_hdf5_atomic", lambda path, w: writes.append(1) or real(path, w)
    )
    droplets = sample_droplets(PARAMS, 60.0, rng=11)
    res = simulate_droplets(
        PARAMS,
        BOX,
        droplets,
        t_end=250.0,
        checkpoint=tmp_path / "ckpt.h5",
        checkpoint_every=10**6,
        checkpoint_seconds=60.0,
        max_steps=30,
    )
    assert res.diagnostics["steps"] == 30
    # clock readings: one at construction, one per step (is_due), one per write (which restarts
    # the 60 s window): the window closes on every third step (25, 50, 75 s), so 30 / 3 = 10
    # writes by wall time plus the final one; by steps (every 10^6) none
    assert len(writes) == 11
    none = []
    monkeypatch.setattr(
        observers_module, "write_hdf5_atomic", lambda path, w: none.append(1) or real(path, w)
    )
    simulate_droplets(
        PARAMS,
        BOX,
        droplets,
        t_end=250.0,
        checkpoint=tmp_path / "other.h5",
        checkpoint_every=10**6,
        checkpoint_seconds=None,
        max_steps=30,
    )
    assert len(none) == 1  # by steps only, never reached: the final checkpoint alone


KILLED_WRITER = """
import os, signal, sys
import numpy as np
from elastocav.storage import write_hdf5_atomic

def writer(h5):
    h5.create_dataset("field", data=np.zeros(10**6))
    h5.flush()
    os.kill(os.getpid(), signal.SIGKILL)

write_hdf5_atomic(sys.argv[1], writer)
"""


def test_a_writer_killed_mid_checkpoint_leaves_a_temporary_that_the_resume_removes(tmp_path):
    ckpt = tmp_path / "run.h5.checkpoint"
    done = subprocess.run([sys.executable, "-c", KILLED_WRITER, str(ckpt)], check=False)
    assert done.returncode == -signal.SIGKILL
    left = list(tmp_path.glob(".run.h5.*.tmp.checkpoint"))
    assert len(left) == 1 and left[0].stat().st_size > 10**6 and not ckpt.exists()
    # a temporary of a live writer (this process) and of another target stay
    mine = tmp_path / f".run.h5.{os.getpid()}.abc123.tmp.checkpoint"
    other = tmp_path / ".run.h5.x.1.abc123.tmp.checkpoint"
    mine.write_text("")
    other.write_text("")
    droplets = sample_droplets(PARAMS, 60.0, rng=11)
    res = simulate_droplets(
        PARAMS, BOX, droplets, t_end=10.0, checkpoint=ckpt, resume=True, max_steps=5
    )
    assert res.diagnostics["stop_reason"] == "max_steps"
    assert not left[0].exists() and mine.exists() and other.exists() and ckpt.exists()


def test_every_integrator_has_exactly_one_stepper_class():
    problem = DropletProblem.build(
        PARAMS, BOX, sample_droplets(PARAMS, 60.0, rng=1), None, t_end=1.0
    )
    classes = {type(make_stepper(problem, SolverConfig(integrator=i))) for i in Integrator}
    assert len(classes) == len(Integrator)
    assert all(issubclass(c, Stepper) and c.integrator in Integrator for c in classes)


def test_bad_schedules_are_refused_with_the_parameter_named():
    with pytest.raises(ValueError, match="every_seconds"):
        observers_module.Observer(every_seconds=0.0)
    with pytest.raises(ValueError, match="every_steps"):
        observers_module.Observer(every_steps=0)
