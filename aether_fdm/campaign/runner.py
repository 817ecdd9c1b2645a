"""Running a campaign on Dask: a local cluster by default, any Dask cluster by address.

Local: a ``distributed.LocalCluster`` of single-threaded worker processes, one per core by
default (``workers``), each with numba's thread pool set to one thread (NUMBA_NUM_THREADS
in the worker's environment; ``cases.execute`` sets it per task too, for workers started
elsewhere), so N cases run on N cores without oversubscribing them. A cluster: the
scheduler at ``scheduler`` (``tcp://host:8786``, or DASK_SCHEDULER_ADDRESS), whose workers
must run the same aether_fdm (checked; start them with ``dask worker ADDRESS --nthreads 1``).

Every pending case is one task (``cases.execute``: plan and fly one case, return its row as
plain data; the FDM is built inside the task), a few per worker with the cluster at a time
(``run_cases``' window). Rows are written as they arrive: each batch
of finished tasks is added to the results table, which is rewritten atomically. A task that
raises (a worker that died, a row that could not be returned) becomes a row with its error.
Ctrl-C or SIGTERM cancels the tasks not finished; every finished row is in the table and a
rerun resumes.
"""

import contextlib
import itertools
import logging
import os
import signal
import sys
import threading
import time
import uuid
from dataclasses import dataclass, field

from ..errors import InputError
from .cases import CODE, case_columns, error_text, execute
from .results import CampaignFolder

# the environment of a local worker process: one thread for numba and the BLAS libraries
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
CONNECT_TIMEOUT_S = 20
WINDOW_PER_THREAD = 4  # tasks with the cluster per worker thread (run_cases)
WINDOW_MIN = 8
WAIT_FOR_WORKERS_S = 60


def local_cores():
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def scheduler_address(scheduler=None):
    """``scheduler``, else DASK_SCHEDULER_ADDRESS (Dask's ``scheduler-address`` setting), else None."""
    if scheduler:
        return scheduler
    import dask

    return dask.config.get("scheduler-address", None) or None


@contextlib.contextmanager
def dask_client(scheduler=None, workers=None, dashboard=False):
    """A ``distributed.Client``: of the cluster at ``scheduler`` (or DASK_SCHEDULER_ADDRESS),
    else of a new LocalCluster with ``workers`` single-threaded worker processes (default:
    one per core), closed at the end; its dashboard on port 8787 with ``dashboard`` (needs
    bokeh), else its HTTP server on a free port. InputError when the cluster cannot be
    reached or the dashboard cannot be served."""
    from distributed import Client, LocalCluster

    address = scheduler_address(scheduler)
    cluster = None
    if address:
        if workers is not None:
            raise InputError("--workers: sizes the local cluster; the cluster at --scheduler has its own workers")
        try:
            client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler {address}: cannot connect: {' '.join(str(exc).split())[:200]}") from None
    else:
        n = local_cores() if workers is None else int(workers)
        if dashboard and not _has_bokeh():
            raise InputError('--dashboard: needs bokeh (pip install "bokeh>=3.1")')
        with _interrupts_ignored():
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":8787" if dashboard else ":0",
                # CRITICAL: a worker whose heartbeat meets the scheduler closing (Ctrl-C on a loaded
                # machine) logs a traceback at ERROR; a case's own error is its row's, not a log's
                silence_logs=logging.CRITICAL,
                env=WORKER_ENV,
            )
        client = Client(cluster)
    try:
        yield client
    finally:
        with contextlib.suppress(Exception):
            client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()


@contextlib.contextmanager
def _interrupts_ignored():
    """SIGINT ignored while the local workers are started, so that they inherit that (an
    ignored signal stays ignored across exec, and Python then installs no handler): Ctrl-C
    in a terminal reaches the whole process group, and only this process should act on it,
    by cancelling the tasks and closing the cluster. A Ctrl-C during the start is lost."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _has_bokeh():
    try:
        import bokeh  # noqa: F401  (the dashboard needs it)
    except ImportError:
        return False
    return True


def worker_info():
    """What a worker runs (called on every worker by ``check_workers``)."""
    import numba

    return {"code": CODE, "numba_threads": numba.config.NUMBA_NUM_THREADS, "pid": os.getpid()}


def check_workers(client, warn=print):
    """Wait for the cluster's workers and check that they can run cases: InputError when
    none came or they cannot import aether_fdm; a warning when they run other sources than
    this process or more than one thread each (cases then still run one at a time per
    process)."""
    try:
        client.wait_for_workers(1, timeout=WAIT_FOR_WORKERS_S)
    except TimeoutError:
        raise InputError(f"the cluster has no workers after {WAIT_FOR_WORKERS_S} s") from None
    try:
        info = client.run(worker_info)
    except ImportError as exc:
        raise InputError(f"the cluster's workers cannot import aether_fdm ({exc}): install it there") from None
    other = sorted({i["code"] for i in info.values()} - {CODE})
    if other:
        warn(f"warning: workers run other aether_fdm sources ({', '.join(other)}) than this process ({CODE}); "
             "each row records its worker's in the code column")  # fmt: skip
    threads = client.nthreads()
    if any(n > 1 for n in threads.values()):
        warn(f"warning: workers with {max(threads.values())} threads each run one case at a time; "
             "start them with --nthreads 1 and one worker per core")  # fmt: skip
    return info


def failed_row(case, exc):
    """The row of a task that did not return one (a worker died, a result did not arrive)."""
    return {**case_columns(case), "error": error_text(exc), "survived": False, "feasible": False}


def run_cases(client, cases, on_rows, task=execute, window=None):
    """Run one task per case and call ``on_rows(rows)`` with each batch of rows as they arrive
    (``submitted_unix`` and ``received_unix`` stamped by this process). At most ``window``
    tasks are with the cluster at a time (default: WINDOW_PER_THREAD per worker thread, at
    least WINDOW_MIN), the next submitted as each finishes: a campaign of 100,000 cases
    never puts 100,000 futures on the scheduler, so an interrupt cancels a few dozen and the
    cluster closes in seconds. Cancels the unfinished tasks when interrupted."""
    from distributed import as_completed

    if window is None:
        window = max(WINDOW_MIN, WINDOW_PER_THREAD * sum(client.nthreads().values()))
    token = uuid.uuid4().hex[:8]
    waiting = iter(cases)
    by_key, live = {}, set()
    done = as_completed(with_results=True, raise_errors=False)

    def submit(n):
        for case in itertools.islice(waiting, n):
            key = f"aether-case-{case['case_id']}-{token}"
            by_key[key] = (case, time.time())
            future = client.submit(task, case, key=key, pure=False)
            live.add(future)
            done.add(future)

    try:
        submit(window)
        for batch in done.batches():
            received = time.time()
            rows = []
            for future, result in batch:
                live.discard(future)
                case, submitted = by_key.pop(future.key)
                if future.status == "error":  # result is then (type, exception, traceback)
                    row = failed_row(case, future.exception())
                elif isinstance(result, dict):
                    row = result
                else:
                    row = failed_row(case, TypeError(f"the task returned {type(result).__name__}, not a row"))
                row.update(submitted_unix=submitted, received_unix=received)
                rows.append(row)
            submit(len(batch))
            on_rows(rows)
    except BaseException:
        client.cancel([f for f in live if not f.done()])
        raise


@dataclass
class CampaignRun:
    """What one run of a campaign did."""

    total: int  # cases of the spec
    skipped: int  # cases finished before this run
    ran: int = 0  # cases finished in this run
    failed: int = 0  # of those, cases whose row has an error
    wall_s: float = 0.0
    workers: int = 0
    results: str = ""  # the results table's path
    rows: list = field(default_factory=list, repr=False)  # every row of the table at the end


def run_campaign(
    spec,
    out_dir,
    client=None,
    scheduler=None,
    workers=None,
    retry_failed=False,
    progress=False,
    spec_text=None,
    warn=None,
    dashboard=False,
):
    """Run the spec's pending cases into ``out_dir`` (see the module doc) and return a
    CampaignRun. ``client`` is an existing Dask client to use; else one is made from
    ``scheduler`` / ``workers`` (``dask_client``) for this run."""
    t0 = time.perf_counter()
    warn = warn or (lambda text: print(text, file=sys.stderr))
    with CampaignFolder(out_dir, spec, spec_text) as folder:
        cases = spec.cases()
        done = folder.finished(retry_failed)
        pending = [c for c in cases if c["case_id"] not in done]
        run = CampaignRun(len(cases), len(cases) - len(pending), results=str(folder.results_path))
        if pending:
            owned = contextlib.nullcontext(client) if client is not None else dask_client(scheduler, workers, dashboard)
            with owned as c:
                run.workers = len(check_workers(c, warn))
                if dashboard:
                    warn(f"dashboard: {c.dashboard_link}")
                bar = _progress_bar(spec, run) if progress else None

                def arrived(rows):
                    folder.add(rows)
                    run.ran += len(rows)
                    run.failed += sum(bool(r.get("error")) for r in rows)
                    if bar is not None:
                        bar.update(len(rows))
                        bar.set_postfix_str(f"failed {run.failed}")

                try:
                    run_cases(c, pending, arrived)
                finally:
                    if bar is not None:
                        bar.close()
        run.rows = list(folder.rows)
    run.wall_s = time.perf_counter() - t0
    return run


def _progress_bar(spec, run):
    from tqdm import tqdm

    bar = tqdm(
        total=run.total,
        initial=run.skipped,
        desc=spec.name,
        unit="case",
        file=sys.stderr,
        dynamic_ncols=True,
        disable=None,
        smoothing=0.1,
    )
    bar.set_postfix_str("failed 0")
    return bar
