"""The collections' workers: :mod:`morph_app.runtime.pool` (chunks of independent solves in
this process, on local spawned processes, or on a Dask client), under the name the
collections and their callers have always imported."""

from ..runtime.pool import (
    CHUNKS_PER_WORKER,
    DRAIN_SECONDS,
    JOBS_PER_CORE,
    MAX_CHUNK,
    MAX_JOBS,
    PARENT_CHECK_SECONDS,
    POLL_SECONDS,
    QUEUED_PER_WORKER,
    WorkerPool,
    check_jobs,
    chunked,
    default_jobs,
    main_is_importable,
    max_jobs,
)

__all__ = ["WorkerPool", "default_jobs", "check_jobs", "max_jobs", "chunked",
           "main_is_importable", "MAX_JOBS", "POLL_SECONDS", "DRAIN_SECONDS",
           "PARENT_CHECK_SECONDS", "QUEUED_PER_WORKER", "JOBS_PER_CORE", "CHUNKS_PER_WORKER",
           "MAX_CHUNK"]
