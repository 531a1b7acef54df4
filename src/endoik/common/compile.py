"""How the solver is compiled and run: XLA options, chunks and threads for batches.

Measured facts behind each choice (see docs/benchmarks.md):

* On a CPU, XLA's default copy insertion keeps a copy of the loop state of
  the integration loops that its simpler alias analysis cannot rule out; the
  region-based analysis removes it and makes a solve about 1.6× faster.
  The legacy elemental fusion emitter compiles the solver about 20 % faster
  for the same speed.  XLA's own kernels for the small ``r × p`` matrix
  products of the right inverses beat XNNPACK's (about 8 % per single solve,
  batches unchanged), so XNNPACK is off.  The options are passed per compiled function
  (never through global flags), only on the CPU backend, and an option this
  XLA build does not know is left out.
* A batch under one ``vmap`` advances every problem until the slowest one
  stops, and its arrays outgrow the caches: on a CPU, :func:`map_in_chunks`
  solves a batch as a ``lax.map`` over chunks of :data:`CPU_CHUNK` problems,
  each a ``vmap`` whose ``while_loop`` stops on its own.  On an accelerator the
  batch stays one ``vmap``.
* One compiled program runs on one CPU core at a time; :func:`batch_threads`
  says how many threads a large batch is split over (``$ENDOIK_NUM_THREADS``,
  default the cores this process may use).
* A single small solve is dominated by the runtime's per-kernel overhead, not
  by arithmetic: XLA's CPU runtime runs the solver's top level and its outer
  loop (dozens of small kernels each) on a thread pool, and on a machine
  where waking another core is slow (a small virtual machine) a solve pinned
  to one core (``taskset -c 0``) runs 2–4× faster.  The integration loops
  themselves run sequentially on one thread.
"""

from __future__ import annotations

import functools
import os

import jax
import jax.numpy as jnp

_CPU_OPTIONS = (
    ("xla_cpu_copy_insertion_use_region_analysis", True),
    ("xla_cpu_use_fusion_emitters", False),
    ("xla_cpu_use_xnnpack", False),
)
CPU_CHUNK = 128
"""Problems per chunk of a batch on a CPU (a few tens of kB of state: cache-sized)."""


@functools.cache
def _options_for(backend: str) -> tuple[tuple[str, object], ...]:
    if backend != "cpu":
        return ()
    known = []
    for name, value in _CPU_OPTIONS:
        try:  # an XLA build that does not know an option refuses to compile
            jax.jit(lambda x: x + 1, compiler_options={name: value}).lower(1.0).compile()
        except Exception:
            continue
        known.append((name, value))
    return tuple(known)


def compiler_options() -> dict:
    """The XLA options the solver is compiled with on the default backend."""
    return dict(_options_for(jax.default_backend()))


@functools.cache
def _jitted(fn, static_argnums, options):
    return jax.jit(fn, static_argnums=static_argnums, compiler_options=dict(options))


def jit(fn, static_argnums=()):
    """``jax.jit(fn)`` with :func:`compiler_options`, built on the first call."""

    @functools.wraps(fn)
    def call(*args):
        options = _options_for(jax.default_backend())
        return _jitted(fn, static_argnums, options)(*args)

    return call


def batch_chunk() -> int | None:
    """Problems per chunk of a batch on the default backend (``None``: one ``vmap``)."""
    return CPU_CHUNK if jax.default_backend() == "cpu" else None


def batch_threads() -> int:
    """Threads a large batch is split over on a CPU (1 on an accelerator)."""
    if jax.default_backend() != "cpu":
        return 1
    env = os.environ.get("ENDOIK_NUM_THREADS", "")
    if env.strip().isdigit() and int(env) > 0:
        return int(env)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def map_in_chunks(fn, args, chunk: int | None):
    """``vmap(fn)(*args)`` over the leading axis, computed ``chunk`` problems at a time.

    ``args`` is a tuple of pytrees with a common leading axis; the last chunk
    is padded with copies of the last problem.  Use inside ``jit``.
    """
    size = jax.tree_util.tree_leaves(args)[0].shape[0]
    if chunk is None or size <= chunk:
        return jax.vmap(fn)(*args)
    count = -(-size // chunk)
    pad = count * chunk - size

    def split(x):
        x = jnp.concatenate([x, jnp.repeat(x[-1:], pad, axis=0)]) if pad else x
        return x.reshape((count, chunk) + x.shape[1:])

    out = jax.lax.map(lambda a: jax.vmap(fn)(*a), jax.tree_util.tree_map(split, args))
    return jax.tree_util.tree_map(lambda y: y.reshape((count * chunk,) + y.shape[2:])[:size], out)
