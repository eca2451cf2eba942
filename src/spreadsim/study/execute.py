"""Running design points on dask.distributed, in batches, storing results as they finish.

:func:`open_client` gives a client on a ``LocalCluster`` sized to the machine (one
single-threaded worker process per core) or on an existing scheduler. An
:class:`Executor` evaluates lists of design points: the points already in the store
are not computed again, the others are cut into batches (one dask task each, a
vectorized batch for the analytic models), and each finished batch is written to the
store at once, with a progress bar.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import re
import signal
import threading
from collections.abc import Iterator, Sequence
from typing import Any

import pandas as pd

from spreadsim.errors import UsageError
from spreadsim.scenario import ScenarioError

from .designs import point_key
from .evaluate import STATUS_FAILED, UNKNOWN_RESPONSE, BatchJob, PointResult, evaluate_batch
from .spec import SIMULATE_STAGES, StudySpec
from .store import PointStore

__all__ = ["open_client", "check_scheduler_address", "SCHEDULER_SCHEMES", "Executor", "machine_cores"]

log = logging.getLogger(__name__)


def machine_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


#: The address schemes of dask.distributed's communication layer (``distributed.comm``).
SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")

_HOST = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9]([A-Za-z0-9.-]*[A-Za-z0-9])?)$")


def check_scheduler_address(address: str) -> str:
    """The dask scheduler address ``address``, checked: ``SCHEME://HOST:PORT`` with a
    scheme of :data:`SCHEDULER_SCHEMES` (``tcp://`` when left out), a host name or IP
    address and a port in 1-65535 (``inproc://`` addresses are taken as they are).

    Raises
    ------
    UsageError
        One line saying what is wrong (a web address, e.g. the dashboard's, is named as such).
    """
    text = address.strip()
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    if scheme in ("http", "https"):
        raise UsageError(
            f"{address!r} is a web address (the dashboard's?), not a dask scheduler's: "
            "a scheduler listens on tcp://HOST:PORT, by default port 8786"
        )
    if scheme not in SCHEDULER_SCHEMES:
        raise UsageError(
            f"{address!r}: unknown address scheme {scheme!r}; a dask scheduler address is SCHEME://HOST:PORT "
            f"with SCHEME one of {', '.join(SCHEDULER_SCHEMES)}, e.g. tcp://10.0.0.5:8786"
        )
    if scheme == "inproc":
        if not rest:
            raise UsageError(f"{address!r}: an inproc:// address names the scheduler after the scheme")
        return text
    host, colon, port = rest.rpartition(":")
    if not colon or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise UsageError(
            f"{address!r} is no dask scheduler address: give HOST:PORT with a port number in 1-65535, "
            "e.g. tcp://10.0.0.5:8786"
        )
    if not _HOST.match(host):
        raise UsageError(
            f"{address!r} is no dask scheduler address: {host!r} is no host name or IP address (e.g. tcp://10.0.0.5:8786)"
        )
    return text


@contextlib.contextmanager
def _ctrl_c_ignored() -> Iterator[None]:
    """Ignore SIGINT while worker processes are started, so that they inherit it ignored.

    Ctrl-C on a terminal signals every process of its foreground group: the dask workers
    would each die printing a traceback of their event loop (30 lines) before the study
    could say it was interrupted. With SIGINT ignored in them only the study's own process
    takes it, stops the workers (:func:`_stop_workers`) and says so in one line. (A
    process started with SIGINT ignored keeps it ignored, and neither Python nor asyncio
    installs a handler over it.) Elsewhere than in the main thread: nothing to do.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _stop_workers(cluster: Any) -> None:
    """End the worker processes of a local ``cluster`` at once (after an interrupt: a
    running task cannot be stopped, and waiting for it would keep the user waiting)."""
    for nanny in list(getattr(cluster, "workers", {}).values()):
        pid = getattr(nanny, "pid", None)
        if isinstance(pid, int) and pid > 0:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


@contextlib.contextmanager
def open_client(scheduler: str | None = None, n_workers: int | None = None, processes: bool = True) -> Iterator[Any]:
    """A dask client: on ``scheduler`` (an address such as ``tcp://host:8786``, checked by
    :func:`check_scheduler_address`) or else on a fresh ``LocalCluster`` of ``n_workers``
    (default: one per core) single-threaded worker processes, closed on exit. The local
    workers ignore Ctrl-C (:func:`_ctrl_c_ignored`); an interrupt of the study ends them at once."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        client = Client(check_scheduler_address(scheduler))
        try:
            yield client
        finally:
            client.close()
        return
    with _ctrl_c_ignored():
        cluster = LocalCluster(
            n_workers=n_workers or machine_cores(),
            threads_per_worker=1,
            processes=processes,
            dashboard_address=None,
            worker_dashboard_address=None,
            silence_logs=logging.CRITICAL,  # a failed point is recorded in the store; worker chatter at shutdown is noise
        )
    try:
        with Client(cluster) as client:
            yield client
    except KeyboardInterrupt:
        _stop_workers(cluster)
        raise
    finally:
        with contextlib.suppress(Exception):  # after an interrupt the workers are gone already
            cluster.close(timeout=5)


def _task_slots(client: Any) -> int:
    """Tasks the cluster runs at once: the dask threads of all its workers (at least 1)."""
    workers = (
        client.scheduler_info(n_workers=-1).get("workers", {})
        if _accepts_n_workers(client)
        else client.scheduler_info().get("workers", {})
    )
    return max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()))


def _accepts_n_workers(client: Any) -> bool:
    import inspect

    return "n_workers" in inspect.signature(client.scheduler_info).parameters


class Executor:
    """Evaluates design points of a study on a dask client, through a :class:`PointStore`.

    Parameters
    ----------
    spec
        The study.
    store
        Where results go (and where points already done are found).
    client
        A ``dask.distributed.Client``.
    progress
        Show a progress bar (tqdm, on stderr).
    keep_failed
        Keep the responses of points whose result fails one of its own checks (else such
        a point is ``failed``).
    """

    def __init__(
        self, spec: StudySpec, store: PointStore, client: Any, progress: bool = True, keep_failed: bool = False
    ) -> None:
        self.spec = spec
        self.store = store
        self.client = client
        self.progress = progress
        self.keep_failed = keep_failed
        self._responses_seen = False  # a batch of points gave the responses (or failed otherwise)
        self.base = spec.base_scenario_dict()
        self.slots = _task_slots(client)
        self.lost: dict[str, str] = {}
        self.computed = 0

    def batch_size(self, n_points: int) -> int:
        """Points per task: the study's ``execution.batch_size``, else about four tasks per
        worker thread, at most 256 for the analytic models (2000 for Python functions), 1
        for other stages."""
        if self.spec.execution.batch_size:
            return self.spec.execution.batch_size
        if not (self.spec.is_python or self.spec.stage in SIMULATE_STAGES):
            return 1
        cap = 2000 if self.spec.is_python else 256
        return max(1, min(cap, math.ceil(n_points / (4 * self.slots))))

    def evaluate(self, points: Sequence[tuple[Any, ...]], phase: str) -> pd.DataFrame:
        """Rows (store columns) of ``points`` in their order, computing the missing ones.

        Points lost to an infrastructure failure (a batch whose task itself failed, e.g.
        its worker died repeatedly) are not stored, so ``--resume`` retries them; they are
        returned with status ``lost``.
        """
        keys = [point_key(p) for p in points]
        by_key = dict(zip(keys, (tuple(p) for p in points)))
        todo = [k for k in dict.fromkeys(keys) if k not in self.store.done]
        if todo:
            self._run(todo, by_key, phase)
        stored = self.store.done
        rows = self.store.lookup([k for k in dict.fromkeys(keys) if k in stored])
        missing = [k for k in dict.fromkeys(keys) if k not in stored]
        if missing:
            lost = pd.DataFrame(
                [
                    {
                        "key": k,
                        "status": "lost",
                        "error": self.lost.get(k, "not evaluated"),
                        "phase": phase,
                        "wall_s": 0.0,
                        **dict(zip(self.spec.names, by_key[k])),
                    }
                    for k in missing
                ]
            )
            rows = pd.concat([rows, lost], ignore_index=True)
        return rows.set_index("key").loc[keys].reset_index()

    def _job(self, keys: Sequence[str], by_key: dict[str, tuple[Any, ...]]) -> BatchJob:
        return BatchJob(
            stage=self.spec.stage,
            names=tuple(self.spec.names),
            responses=tuple(self.spec.responses),
            base=self.base,
            keys=tuple(keys),
            points=tuple(by_key[k] for k in keys),
            fast=self.spec.execution.fast,
            numba_threads=1,  # dask fills every worker thread with a task: one numba thread each
            keep_failed=self.keep_failed,
        )

    def _check_responses(self, results: Sequence[PointResult]) -> None:
        """The first batch whose points all lack a response ends the study as a bad input:
        the response is no key of the stage's summary (a study whose stage declares its
        keys is checked before it starts: :func:`spreadsim.study.estimate.check_responses`).

        Raises
        ------
        ScenarioError
            On ``study responses``, with the error of the first point.
        """
        if self._responses_seen or not results:
            return
        if all(r.status == STATUS_FAILED and r.error.startswith(UNKNOWN_RESPONSE) for r in results):
            raise ScenarioError("study responses", results[0].error)
        if any(r.status != "invalid" for r in results):
            self._responses_seen = True

    def _run(self, todo: list[str], by_key: dict[str, tuple[Any, ...]], phase: str) -> None:
        """Submit ``todo`` in batches and store each batch as it finishes.

        A batch whose workers kept dying (``KilledWorker``: dask already retried it
        ``distributed.scheduler.allowed-failures`` times) is split into one task per point.
        A single point that gets ``KilledWorker`` too may only have shared a dying worker
        with the culprit, so such points are run once more one at a time, alone on the
        cluster; a point that kills its worker then is stored as ``failed`` (a crash in
        native code or running out of memory is a property of the point). Other task
        failures (scheduler lost, cancelled) leave the points unstored for ``--resume``.
        """
        from dask.distributed import KilledWorker, as_completed
        from tqdm import tqdm

        size = self.batch_size(len(todo))
        futures: dict[Any, list[str]] = {}
        for start in range(0, len(todo), size):
            chunk = todo[start : start + size]
            futures[self.client.submit(evaluate_batch, self._job(chunk, by_key), pure=False)] = chunk
        bar = tqdm(total=len(todo), desc=f"{self.spec.name} {phase}", unit="pt", disable=not self.progress, leave=False)
        pending = as_completed(list(futures))
        suspects: list[str] = []
        try:
            for future in pending:
                chunk = futures.pop(future)
                try:
                    results: list[PointResult] = future.result()
                except KilledWorker:
                    if len(chunk) > 1:  # find the point(s) that kill their worker
                        log.warning("batch of %d points killed its workers; retrying them one by one", len(chunk))
                        for k in chunk:
                            single = self.client.submit(evaluate_batch, self._job([k], by_key), pure=False)
                            futures[single] = [k]
                            pending.add(single)
                    else:
                        suspects.extend(chunk)
                    continue
                except Exception as exc:  # the task itself failed (scheduler lost, ...): retry on resume
                    self._lose(chunk, exc)
                    bar.update(len(chunk))
                    continue
                finally:
                    future.release()
                self._check_responses(results)
                self.computed += self.store.append(results, by_key, phase)
                bar.update(len(chunk))
            for k in suspects:  # alone on the cluster: a KilledWorker now is this point's own
                future = self.client.submit(evaluate_batch, self._job([k], by_key), pure=False)
                try:
                    results = future.result()
                except KilledWorker as exc:
                    error = f"KilledWorker: every worker that ran this point died ({exc}); a crash in native code or out of memory?"
                    results = [PointResult(k, STATUS_FAILED, error=error)]
                except Exception as exc:
                    self._lose([k], exc)
                    results = []
                finally:
                    future.release()
                self.computed += self.store.append(results, by_key, phase)
                bar.update(1)
        finally:
            bar.close()
            for future in futures:
                future.cancel()
                future.release()

    def _lose(self, keys: Sequence[str], exc: BaseException) -> None:
        for k in keys:
            self.lost[k] = f"{type(exc).__name__}: {exc}"
        log.warning("%d points lost: %s", len(keys), exc)
