"""Start-up and answer time of ``elastocav run --accuracy 0.1`` (default scene), before vs after.

Issue 11: "``elastocav run`` with the default scene at 10 % accuracy answers with the new model in
well under 1 s". The model itself (the absorber theory) takes ~5 ms; the rest is the interpreter,
the imports and the error map that picks the model. This script times the whole command as a user
starts it, for two versions of the package side by side in one process, interleaved run by run
(so that both see the same machine load):

* ``before``: the package at ``--before`` (a git revision, unpacked by ``git archive`` into a
  temporary folder and put first on ``PYTHONPATH``);
* ``after``: the package this interpreter imports (the working tree).

Each version runs with a cold cache (a fresh, empty ``ELASTOCAV_CACHE_DIR`` per run: the theory's
predictions at the design points and the error map's fits are computed and stored) and with a
warm one (its own folder, primed by one run). Reported: median and minimum wall time and the
median CPU time (user + sys) of ``--repeat`` runs, the load average at start and end, the import
profile (``python -X importtime``, cumulative ms of the heavy modules; "-" = not imported) and
whether both versions print the same answer (``--json``, without the timing and file fields).
The floor: a bare interpreter that imports numpy and h5py (what writing the .h5 result needs).

    python bench/bench_runner.py [--before REV] [--repeat 7] [--write]

``--write`` appends the run's tables to ``bench/bench_runner.md`` (rewritten atomically; earlier
runs, e.g. at other machine loads, are kept) besides printing them.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import resource
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

from elastocav.storage import dumps_json, git_commit, write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
#: main before the start-up work of this benchmark (helper quick, 2026-12-18)
DEFAULT_BEFORE = "55fe7d785074e1cedb9866840f964f6179e3fda2"
TITLE = "# `elastocav run --accuracy 0.1` (default scene): start-up before vs after"
COMMAND = ["-m", "elastocav", "run", "--accuracy", "0.1", "--no-progress"]
#: Modules whose cumulative import time the profile reports.
PROFILED = (
    "numpy",
    "elastocav",
    "elastocav.theory",
    "elastocav.app.cli",
    "elastocav.app.runner",
    "elastocav.app.error_map",
    "scipy.optimize",
    "scipy.spatial",
    "scipy.sparse",
    "tqdm.auto",
    "h5py",
)
#: Keys of the --json answer that differ from run to run (timings, file names).
VOLATILE = ("wall_time", "out", "plot")


def unpack(revision: str, folder: Path) -> Path:
    """The package at ``revision`` as an importable folder (``folder/src/elastocav/...``)."""
    archive = folder / "src.tar"
    with archive.open("wb") as handle:
        subprocess.run(["git", "archive", revision], cwd=ROOT, stdout=handle, check=True)
    src = folder / "src"
    with tarfile.open(archive) as tar:
        tar.extractall(src, filter="data")
    # pyproject's package-dir: the top-level model folders install as elastocav.<name>
    for name in ("theory", "reduced", "validation", "paper_figures"):
        (src / "elastocav" / name).symlink_to(src / name, target_is_directory=True)
    return src


class Side:
    """One version of the package: how to start it, with which cache folder."""

    def __init__(self, name: str, pythonpath: Path | None, work: Path):
        self.name, self.pythonpath, self.work = name, pythonpath, work
        self.warm_cache = work / f"{name}-warm-cache"
        self.runs = 0

    def env(self, cache: Path) -> dict:
        env = dict(os.environ, ELASTOCAV_CACHE_DIR=str(cache))
        env.pop("PYTHONPATH", None)
        if self.pythonpath is not None:
            env["PYTHONPATH"] = str(self.pythonpath)
        return env

    def run(
        self, cache: Path, interpreter: tuple = (), options: tuple = ()
    ) -> tuple[float, float, str, str]:
        """(wall s, CPU s, stdout, stderr) of one command (``interpreter``: python's options,
        ``options``: more options of ``elastocav run``)."""
        self.runs += 1
        out = self.work / f"{self.name}-{self.runs}.h5"
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, *interpreter, *COMMAND, *options, "--out", str(out)],
            env=self.env(cache),
            cwd=self.work,
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            raise RuntimeError(f"{self.name}: exit {proc.returncode}\n{proc.stderr}")
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        return wall, cpu, proc.stdout, proc.stderr

    def origin(self) -> str:
        code = "import elastocav.theory, elastocav; print(elastocav.__file__)"
        env = self.env(self.warm_cache)
        return subprocess.run(
            [sys.executable, "-c", code],
            env=env,
            cwd=self.work,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()


def import_profile(stderr: str) -> dict[str, float]:
    """Module -> cumulative import time (ms) from ``-X importtime`` output."""
    out = {}
    for line in stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cumulative, name = line.split("|")
        name = name.strip()
        if name in PROFILED and cumulative.strip().isdigit():
            out[name] = int(cumulative) / 1000.0
    return out


def answer(stdout: str) -> dict:
    data = json.loads(stdout)
    for key in VOLATILE:
        data.pop(key, None)
    return data


def floor_time(repeat: int) -> float:
    """Median wall time of an interpreter that imports numpy and h5py and exits."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import numpy, h5py"], check=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--before", default=DEFAULT_BEFORE, help="git revision of 'before'")
    parser.add_argument("--repeat", type=int, default=7, help="runs per version and cache state")
    parser.add_argument("--write", action="store_true", help="append to bench/bench_runner.md")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="bench-runner-") as tmp:
        work = Path(tmp)
        sides = [Side("before", unpack(args.before, work), work), Side("after", None, work)]
        origins = {s.name: s.origin() for s in sides}
        if origins["before"] == origins["after"]:
            raise RuntimeError(f"both versions import the same package: {origins}")
        load_start = os.getloadavg()
        for side in sides:  # prime the warm caches
            side.run(side.warm_cache)
        results = {(s.name, mode): [] for s in sides for mode in ("cold", "warm")}
        for rep in range(args.repeat):
            for side in sides if rep % 2 == 0 else sides[::-1]:
                wall, cpu, _, _ = side.run(work / f"{side.name}-cold-{rep}")
                results[side.name, "cold"].append((wall, cpu))
                wall, cpu, _, _ = side.run(side.warm_cache)
                results[side.name, "warm"].append((wall, cpu))
        floor = floor_time(args.repeat)
        load_end = os.getloadavg()
        profiles, answers = {}, {}
        for side in sides:
            stderr = side.run(side.warm_cache, interpreter=("-X", "importtime"))[3]
            profiles[side.name] = import_profile(stderr)
            json_out = side.run(side.warm_cache, options=("--json",))[2]
            answers[side.name] = (answer(json_out), side.run(side.warm_cache)[2])

    same_json = answers["before"][0] == answers["after"][0]
    strip = [
        "\n".join(
            line for line in answers[name][1].splitlines() if not line.startswith("wall time")
        )
        for name in ("before", "after")
    ]
    same_report = strip[0] == strip[1]

    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        f"## Run of {now}",
        "",
        f"`python bench/bench_runner.py --repeat {args.repeat}`, {now}; before = "
        f"`{args.before[:10]}`, after = `{git_commit(ROOT)[:10]}` (working tree); "
        f"niceness {os.nice(0)}, {os.cpu_count()} CPUs, load average (1/5/15 min) "
        f"{'/'.join(f'{x:.1f}' for x in load_start)} at start, "
        f"{'/'.join(f'{x:.1f}' for x in load_end)} at end. Runs interleaved (before, after, "
        "after, before, ...), so both see the same load.",
        "",
        "| version | cache | wall median (s) | wall min (s) | CPU median (s) |",
        "|---|---|---|---|---|",
    ]
    for (name, mode), runs in results.items():
        walls, cpus = [w for w, _ in runs], [c for _, c in runs]
        lines.append(
            f"| {name} | {mode} | {statistics.median(walls):.3f} | {min(walls):.3f} | "
            f"{statistics.median(cpus):.3f} |"
        )
    for mode in ("cold", "warm"):
        ratio = statistics.median(w for w, _ in results["before", mode]) / statistics.median(
            w for w, _ in results["after", mode]
        )
        lines.append(f"| before / after | {mode} | {ratio:.2f}x | | |")
    lines += [
        f"| floor: `python -c 'import numpy, h5py'` | - | {floor:.3f} | | |",
        "",
        "Import profile (`python -X importtime`, warm cache, cumulative ms; - = not imported):",
        "",
        "| module | before | after |",
        "|---|---|---|",
    ]
    for module in PROFILED:
        cells = [profiles[s].get(module) for s in ("before", "after")]
        lines.append(
            f"| {module} | " + " | ".join("-" if c is None else f"{c:.0f}" for c in cells) + " |"
        )
    lines += [
        "",
        f"Same answer: `--json` (without {', '.join(VOLATILE)}) "
        f"{'identical' if same_json else 'DIFFERENT'}; printed report (without its wall-time "
        f"line) {'identical' if same_report else 'DIFFERENT'}.",
    ]
    if not same_json:
        lines += [
            "",
            "before: " + dumps_json(answers["before"][0]),
            "after: " + dumps_json(answers["after"][0]),
        ]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.write:
        md = ROOT / "bench" / "bench_runner.md"
        previous = md.read_text() if md.exists() else f"{TITLE}\n"
        write_text_atomic(md, previous.rstrip("\n") + "\n\n" + text)
    return 0 if same_json else 1


if __name__ == "__main__":
    sys.exit(main())
