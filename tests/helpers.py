"""Helpers shared by the test modules (pytest puts this folder on the import path)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from endoik.cli import main


def run_cli(argv, capsys):
    """Run the CLI in-process; return (exit code, stdout, stderr)."""
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


CTRL_C_AT_ITS_DEFAULT = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler)\n"
"""Code a child runs first, to see Ctrl-C as a terminal's foreground job does.

A shell that runs the tests as a background job ignores SIGINT, and its
children inherit that (Python then installs no KeyboardInterrupt handler).
Resetting it in the child's own code, not in a ``preexec_fn``, keeps the
fork-free process start (a fork of this multithreaded process can deadlock).
"""


def chained_endpoint(q0, lam, T: float = 1.0) -> np.ndarray:
    """``q(T)`` of the chained form (16) under the Fourier controls (27) with ``h = (1, 2)``:
    the controls and the vector fields written here, integrated by SciPy's DOP853 (not
    endoik's integrators), for checking the paper's runs from their ``λ``."""
    w = 2.0 * np.pi / T

    def rhs(t, q):
        s1, c1, s2, c2 = np.sin(w * t), np.cos(w * t), np.sin(2 * w * t), np.cos(2 * w * t)
        u1 = lam[0] + lam[1] * s1 + lam[2] * c1
        u2 = lam[3] + lam[4] * s1 + lam[5] * c1 + lam[6] * s2 + lam[7] * c2
        return [u1, u2, q[1] * u1, q[2] * u1]

    sol = solve_ivp(rhs, (0.0, T), np.asarray(q0, float), method="DOP853", rtol=1e-13, atol=1e-13)
    assert sol.success
    return sol.y[:, -1]
