"""``pin_to_one_core`` pins every thread, JAX's pool included (run in a child process)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

import endoik as ek
from endoik.common.affinity import pin_to_one_core

CHILD = r"""
import json, os
import numpy as np
import endoik as ek
from endoik.common.affinity import pin_to_one_core
from endoik.paper.experiment import PAPER_LAM0, paper_problem, paper_solver

problem = paper_problem("A")
problem = problem.replace(q0=problem.q0[0], target=problem.target[0])
before = ek.solve(problem, paper_solver(gamma=1.0), PAPER_LAM0)   # JAX's threads exist now
core = pin_to_one_core()
after = ek.solve(problem, paper_solver(gamma=1.0), PAPER_LAM0)
threads = {t: sorted(os.sched_getaffinity(int(t))) for t in os.listdir("/proc/self/task")}
print(json.dumps(dict(core=core, threads=threads, same=bool(np.array_equal(before.lam, after.lam)),
                      converged=bool(after.success))))
"""

linux = pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="Linux only")


@linux
def test_every_thread_is_pinned_and_results_do_not_change():
    out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, check=True)
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["core"] == max(os.sched_getaffinity(0))
    assert len(report["threads"]) > 1  # the JAX runtime's threads, not just the main one
    assert all(cores == [report["core"]] for cores in report["threads"].values())
    assert report["same"] and report["converged"]


@linux
def test_a_core_the_process_may_not_use_is_refused():
    allowed = os.sched_getaffinity(0)
    with pytest.raises(ek.InputError, match="core"):
        pin_to_one_core(max(allowed) + 1)
    with pytest.raises(ek.InputError, match="core"):
        pin_to_one_core("0")
    assert os.sched_getaffinity(0) == allowed  # nothing was pinned
