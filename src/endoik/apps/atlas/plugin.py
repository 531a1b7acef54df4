"""A Dask worker plugin that gives every worker the on-disk compilation cache."""

from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin


class CompilationCache(WorkerPlugin):
    """Each worker keeps compiled programs in ``ENDOIK_CACHE_DIR`` (``off`` disables it).

    Every worker process compiles the batch solve once; with the on-disk cache
    (:func:`endoik.common.cache.setup_compilation_cache`) a second worker, a
    restarted one and the next run load the program instead of compiling it.
    """

    name = "endoik-compilation-cache"

    def setup(self, worker):
        from ...common.cache import setup_compilation_cache

        setup_compilation_cache()
