"""Where the trials run: a local process pool (default) or tasks on a Ray cluster.

Both take the same jobs (config JSON + trial function name) and yield `TrialResult`s as
trials finish, so the sweep runner, progress and analysis do not know which one ran.

- `LocalBackend(workers)`: a ``spawn`` process pool, one trial per process at a time,
  single-threaded numerical libraries in each; the workers ignore SIGINT so that Ctrl-C
  (or SIGTERM, climb/cli.py) reaches only the sweep, which stops them, and die with the
  sweep when it is killed (``PR_SET_PDEATHSIG``, climb/procs.py): no orphan keeps recording.
  A worker that ends (a strategy that would not stop, which record/limits.py's watchdog
  ends after finishing its trial as ``timeout``; a crash inside an engine) breaks
  Python's pool: the sweep then starts a new pool for the trials not done, reports a
  trial the dead worker finished from its file, and fails one only when its pool died
  twice while it was being recorded (`MAX_POOL_DEATHS`).
- `RayBackend(address)`: one Ray task per trial (1 CPU each) on an existing cluster
  (``"auto"``, ``"HOST:PORT"``) or on the Ray instance this process already started.
  Each task records into a temporary folder on its node and returns the file's bytes,
  which the driver writes (``.part`` then rename), so no shared file system is needed.
  Ray is imported only here, only when used.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import tempfile
from contextlib import contextmanager
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Protocol

from climb.errors import SweepError
from climb.record.recorder import WRITER_ENV
from climb.sweep.jobs import TrialResult, run_job

RAY_INSTALL_HINT = "Ray is not installed: pip install climb[ray] (or pip install 'ray[default]')"


@dataclass(frozen=True)
class Job:
    trial_id: str
    cfg_json: str
    file_name: str


def _crashed(job: Job, what: str, exc: BaseException) -> TrialResult:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return TrialResult(job.trial_id, "", "failed", 0.0, f"{what}: {type(exc).__name__}: {text}")


class Backend(Protocol):
    workers: int

    def run(self, jobs: list[Job], out_dir: Path, trial_fn: str) -> Iterator[TrialResult]:
        """Run every job; yield results in completion order."""
        ...

    def stop(self) -> None:
        """Stop running and queued trials now (Ctrl-C); idempotent."""
        ...

    @property
    def description(self) -> str: ...


def _worker_init(parent_pid: int) -> None:
    """Every pool worker: Ctrl-C reaches only the sweep (which stops the workers), and the
    worker dies with the sweep even if that is SIGKILLed (climb/procs.py)."""
    from climb.procs import die_with_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent_pid, signal.SIGKILL)


#: One thread per library in each worker: the pool already uses every core, and idle
#: OpenBLAS threads spinning beside the other workers cost time (docs/benchmarks.md).
SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
                     "MKL_NUM_THREADS": "1", "POLARS_MAX_THREADS": "1"}


@contextmanager
def _worker_env(env: dict[str, str]):
    """Set `env` (where not already set) while worker processes are started."""
    added = {k: v for k, v in env.items() if k not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


#: A trial being recorded when its pool died this many times is failed, not run again.
MAX_POOL_DEATHS = 2


class LocalBackend:
    """A process pool on this machine (default: one worker per CPU)."""

    def __init__(self, workers: int | None = None) -> None:
        if workers is not None and workers < 1:
            raise SweepError(f"--workers {workers}: must be >= 1")
        self.workers = workers or os.cpu_count() or 1
        self._pool: ProcessPoolExecutor | None = None

    @property
    def description(self) -> str:
        return f"local, {self.workers} worker{'s' if self.workers != 1 else ''}"

    def run(self, jobs: list[Job], out_dir: Path, trial_fn: str) -> Iterator[TrialResult]:
        from climb.sweep.jobs import read_termination_reason
        from climb.trialfile import PART_SUFFIX

        queue = list(jobs)
        deaths: dict[str, int] = {}
        while queue:
            lost: list[Job] = []
            yield from self._run_pool(queue, out_dir, trial_fn, lost)
            queue = []
            for job in lost:  # the pool died under these: a worker was ended (module docstring)
                path = out_dir / job.file_name
                if path.exists():  # its trial was finished meanwhile (the watchdog does that)
                    yield TrialResult(job.trial_id, job.file_name, read_termination_reason(path), 0.0)
                    continue
                if path.with_name(path.name + PART_SUFFIX).exists():  # it was being recorded
                    deaths[job.trial_id] = deaths.get(job.trial_id, 0) + 1
                    if deaths[job.trial_id] >= MAX_POOL_DEATHS:
                        yield TrialResult(job.trial_id, "", "failed", 0.0,
                                          f"worker process died {MAX_POOL_DEATHS} times while "
                                          "recording this trial (a crash inside the engine?)")
                        continue
                queue.append(job)

    def _run_pool(self, jobs: list[Job], out_dir: Path, trial_fn: str,
                  lost: list[Job]) -> Iterator[TrialResult]:
        """One pool over `jobs`; the jobs a dying pool took with it go to `lost`."""
        from concurrent.futures.process import BrokenProcessPool

        ctx = multiprocessing.get_context("spawn")
        self._pool = ProcessPoolExecutor(max_workers=min(self.workers, len(jobs)),
                                         mp_context=ctx, initializer=_worker_init,
                                         initargs=(os.getpid(),))
        try:
            env = dict(SINGLE_THREAD_ENV)
            if self.workers >= (os.cpu_count() or 1):  # every core runs a trial: a writer
                env[WRITER_ENV] = "inline"             # process would only add work
            with _worker_env(env):  # workers start (spawn) on submit
                by_future: dict[Future, Job] = {
                    self._pool.submit(run_job, j.cfg_json, str(out_dir), trial_fn): j
                    for j in jobs}
            pending = set(by_future)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    try:
                        yield fut.result()
                    except BrokenProcessPool:  # a worker ended: every job of this pool fails
                        lost.append(by_future[fut])
                    except Exception as exc:
                        yield _crashed(by_future[fut], "worker process died", exc)
        finally:
            self.stop()

    def stop(self) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        # Terminate workers still busy with a trial: their .part files are redone on resume.
        procs = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        for proc in procs:
            proc.join(timeout=5)


def _import_ray():
    try:
        import ray
    except ImportError:
        raise SweepError(RAY_INSTALL_HINT) from None
    return ray


def ray_job(cfg_json: str, trial_fn: str) -> tuple[TrialResult, bytes]:
    """Run one trial on a Ray worker in a scratch folder; return its result and file bytes.
    Ray gives each task one CPU of a full cluster, so the trial is written inline."""
    os.environ.setdefault(WRITER_ENV, "inline")
    with tempfile.TemporaryDirectory(prefix="climb-ray-") as tmp:
        result = run_job(cfg_json, tmp, trial_fn)
        data = (Path(tmp) / result.file_name).read_bytes() if result.ok else b""
    return result, data


class RayBackend:
    """Ray tasks on an existing cluster (``address``: "auto" or "HOST:PORT"), or on the Ray
    instance already initialised in this process (tests: ``ray.init(num_cpus=2, ...)``)."""

    def __init__(self, address: str | None = "auto") -> None:
        self.address = address
        self._ray = _import_ray()
        self._refs: list = []
        self._connected_here = False
        if not self._ray.is_initialized():
            if address and address != "auto":
                _check_reachable(address)
            try:
                self._ray.init(address=address, include_dashboard=False,
                               log_to_driver=False, configure_logging=False)
            except ConnectionError as exc:
                raise SweepError(f"--ray {address}: no Ray cluster there ({exc}); start one "
                                 f"with `ray start --head` or give HOST:PORT") from exc
            self._connected_here = True
        self.workers = max(1, int(self._ray.cluster_resources().get("CPU", 1)))

    @property
    def description(self) -> str:
        return f"Ray at {self.address or 'this process'}, {self.workers} CPUs"

    def run(self, jobs: list[Job], out_dir: Path, trial_fn: str) -> Iterator[TrialResult]:
        ray = self._ray
        remote = ray.remote(num_cpus=1, max_retries=0)(ray_job)
        by_ref = {remote.remote(j.cfg_json, trial_fn): j for j in jobs}
        self._refs = list(by_ref)
        pending = list(self._refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1, timeout=1.0)
                for ref in done:
                    try:
                        result, data = ray.get(ref)
                    except Exception as exc:  # a task that died (worker crash, node lost)
                        yield _crashed(by_ref[ref], "Ray task failed", exc)
                        continue
                    if result.ok:
                        _write_atomically(out_dir / result.file_name, data)
                    yield result
        finally:
            self.stop()

    def stop(self) -> None:
        refs, self._refs = self._refs, []
        for ref in refs:
            try:
                self._ray.cancel(ref, force=True)
            except Exception:  # already finished or gone
                pass

    def close(self) -> None:
        if self._connected_here and self._ray.is_initialized():
            self._ray.shutdown()


def _check_reachable(address: str, timeout_s: float = 3.0) -> None:
    """Fail fast (one line) when HOST:PORT does not accept connections: ray.init would
    otherwise retry for minutes."""
    import socket

    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        raise SweepError(f"--ray {address}: expected 'auto' or HOST:PORT")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise SweepError(f"--ray {address}: cannot connect ({exc.strerror or exc}); is a Ray "
                         f"head running there (`ray start --head`)?") from exc


def _write_atomically(path: Path, data: bytes) -> None:
    part = path.with_name(path.name + ".part")
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(part, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(part, path)
