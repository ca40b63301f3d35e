"""The Ray backend of :func:`rotorsim.sweep`.

The driver plans the campaign (creating or resuming ``samples.csv``), splits the
pending (sample, controller) pairs into chunks and runs each chunk as a Ray task
that calls the native module. The campaign travels with the task as text, so
workers on other machines need only the ``rotorsim`` package, not the campaign's
files. Records stream back into ``samples.csv`` as chunks finish, in the format
of the local backend; the end sorts them, so both backends give the same file.
On Ctrl-C the pending chunks are cancelled; the finished ones stay for a resume.
"""

from __future__ import annotations

import math
from typing import List, Optional, Tuple

import ray

from . import _native


@ray.remote(num_cpus=1)
def _run_chunk(
    source: str,
    text: str,
    base: Optional[str],
    samples: Optional[int],
    jobs: List[Tuple[int, int]],
) -> List[List[str]]:
    return _native.sweep_run_pairs(source, text, base, samples, jobs)


# The most (sample, controller) pairs a chunk takes by default: a chunk's records
# reach samples.csv only when it finishes, so on Ctrl-C a running chunk's work is
# lost. At this size a chunk of the built-in campaigns is a second or two of work.
MAX_DEFAULT_CHUNK = 64


def default_chunk_size(pairs: int, cpus: int) -> int:
    """About four chunks per CPU, at most MAX_DEFAULT_CHUNK pairs each."""
    return max(1, min(MAX_DEFAULT_CHUNK, math.ceil(pairs / (4 * max(1, cpus)))))


def sweep(
    campaign: str,
    out: str,
    samples: Optional[int],
    resume: bool,
    chunk_size: Optional[int],
    results: Optional[str],
) -> str:
    # chunk_size (at least 1) and samples are checked by rotorsim.sweep, before
    # the plan writes samples.csv
    text, base, _controllers, jobs = _native.sweep_plan(campaign, out, samples, resume)
    if not ray.is_initialized():
        ray.init()
    if jobs:
        if chunk_size is None:
            chunk_size = default_chunk_size(len(jobs), int(ray.cluster_resources().get("CPU", 1)))
        pending = [
            _run_chunk.remote(campaign, text, base, samples, jobs[i : i + chunk_size])
            for i in range(0, len(jobs), chunk_size)
        ]
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                _native.sweep_append(out, ray.get(done[0]))
        except BaseException:
            for ref in pending:
                ray.cancel(ref)
            raise
    return _native.sweep_finish(campaign, out, samples, None if results is None else str(results))
