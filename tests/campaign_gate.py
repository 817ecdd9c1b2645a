"""A Dask worker preload for the Ctrl-C test: lets only a given number of cases run.

Loaded into every worker of a campaign (``DASK_DISTRIBUTED__WORKER__PRELOAD``), it wraps the
task function ``aether_fdm.campaign.cases.execute`` (a task pickles it by reference, so the
worker looks up the wrapped one). Each task first claims a ticket: a file created with
O_EXCL in ``AETHER_GATE_DIR``, numbered 0, 1, ..., shared by every worker process. Tasks
holding one of the first ``AETHER_GATE_OPEN`` tickets run; the others wait until the file
``release`` appears in that folder. The test so decides how many cases can finish before its
signal, whatever the machine's speed.
"""

import functools
import os
import time

import aether_fdm.campaign.cases as cases

GATE = os.environ["AETHER_GATE_DIR"]
OPEN = int(os.environ["AETHER_GATE_OPEN"])
_execute = getattr(cases.execute, "__wrapped__", cases.execute)  # Dask may load a preload more than once


def _ticket():
    n = 0
    while True:
        try:
            os.close(os.open(os.path.join(GATE, f"ticket-{n}"), os.O_CREAT | os.O_EXCL | os.O_WRONLY))
            return n
        except FileExistsError:
            n += 1


@functools.wraps(_execute)
def gated(case, *args, **kwargs):
    if _ticket() >= OPEN:
        while not os.path.exists(os.path.join(GATE, "release")):
            time.sleep(0.05)  # waits for the test's release, not for a time
    return _execute(case, *args, **kwargs)


cases.execute = gated
