"""Parallel parking with the kinematic car, from Python.

Run it with ``python examples/parallel_parking.py [PICTURE]``: it solves the
manoeuvre, prints the result and draws it into ``PICTURE`` (default
``results/parallel_parking.png``, outside the tracked files).  The same from the
command line::

    endoik solve --system car --q0 0,0,0,0 --target 0,-0.5,0,0 --plot parallel_parking.png
"""

import sys
from pathlib import Path

import numpy as np

from endoik.apps.parking import parallel_parking
from endoik.plotting.drawing import Motion, plot_motion

task = parallel_parking(offset=0.5)  # half a wheelbase to the right
sol = task.solve()
v, w = sol.inputs[:, 0], sol.inputs[:, 1]
print(sol)
print("final state (x, y, θ, φ):", np.round(sol.q_final, 6))
print(
    f"speed v in [{v.min():.2f}, {v.max():.2f}], steering rate w in [{w.min():.2f}, {w.max():.2f}]"
)
motion = Motion.from_solution(sol, task.problem.system, target=task.problem.target)
picture = Path(sys.argv[1] if len(sys.argv) > 1 else "results/parallel_parking.png")
picture.parent.mkdir(parents=True, exist_ok=True)
plot_motion(motion, picture)
print(f"wrote {picture}")
