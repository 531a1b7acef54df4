"""CasADi + IPOPT on a planning scene: direct multiple shooting, judged by endoik's checker.

The same vehicle model, horizon, bounds and obstacles as the scene; controls
piecewise constant on ``N`` intervals (zero on the first and last one for a
rest-to-rest scene); RK4 with two sub-steps per interval; every bound and every
obstacle constraint imposed at the ``N + 1`` nodes; the footprint covered by
discs (three along each rectangle, radius ``√((L/6)² + (W/2)²)``); convex
polygons through a log-sum-exp of their edge distances shifted by
``log(k)/κ`` (so it never lets a disc in); minimum control energy; a
straight-line initial guess of the states and zero controls.  The result is
re-integrated and checked by :func:`endoik.planning.checker.check` with the
piecewise-constant controls, exactly as endoik's plans are.
"""

from __future__ import annotations

import time

import numpy as np

from endoik.model.bases import OrthogonalBasis


class PiecewiseConstant(OrthogonalBasis):
    """Zero-order hold on ``N`` equal intervals for each input."""

    def __init__(self, n_inputs: int, N: int, T: float):
        object.__setattr__(self, "sizes", (N,) * n_inputs)
        object.__setattr__(self, "T", float(T))
        object.__setattr__(self, "N", N)
        self.__post_init__()

    def functions(self, t, count):
        t = np.asarray(t, dtype=float)
        k = np.minimum((t / self.T * self.N).astype(int), self.N - 1)
        return (k[..., None] == np.arange(count)).astype(float)

    def function_norms_squared(self, count):
        return np.full(count, self.T / self.N)

    @property
    def breakpoints(self):
        """Where the controls switch: the checker integrates between them."""
        return self.T * np.arange(1, self.N) / self.N


def _discs(vehicle):
    """Per body: (local centres, radius) of three covering discs (or the disc itself)."""
    from endoik.planning.geometry import Rectangle

    out = []
    for body in vehicle.bodies:
        if isinstance(body, Rectangle):
            L, W, b = body.length, body.width, body.rear_overhang
            xs = -b + L / 6.0 * np.array([1.0, 3.0, 5.0])
            out.append(([(x, 0.0) for x in xs], float(np.hypot(L / 6.0, W / 2.0))))
        else:
            out.append((list(body.centers), body.radius))
    return out


def casadi_plan(scene, N: int = 80, kappa: float = 20.0, max_iter: int = 1000, guess=None) -> dict:
    import casadi as ca

    from endoik.planning.checker import check
    from endoik.planning.geometry import Circle, HalfPlane, polygon_halfplanes

    veh = scene.vehicle
    s = veh.system
    n, m = s.n_states, s.n_inputs
    h = scene.T / N

    q = ca.SX.sym("q", n)
    u = ca.SX.sym("u", m)
    wheelbase = veh.parameters.get("wheelbase", 1.0)
    th = q[2]
    if veh.name == "unicycle":
        f = ca.vertcat(u[0] * ca.cos(th), u[0] * ca.sin(th), u[1])
    else:
        drive = [ca.cos(th) * ca.cos(q[3]), ca.sin(th) * ca.cos(q[3]), ca.sin(q[3]) / wheelbase, 0]
        if veh.name == "car-trailer":
            d = veh.parameters["hitch_length"]
            drive.append(ca.cos(q[3]) * ca.sin(th - q[4]) / d)
        f = ca.vertcat(*[di * u[0] for di in drive])
        f[3] = u[1]
    fun = ca.Function("f", [q, u], [f])

    def rk4(x, w, sub=2):
        dt = h / sub
        for _ in range(sub):
            k1 = fun(x, w)
            k2 = fun(x + dt / 2 * k1, w)
            k3 = fun(x + dt / 2 * k2, w)
            k4 = fun(x + dt * k3, w)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    opti = ca.Opti()
    X = opti.variable(n, N + 1)
    U = opti.variable(m, N)
    opti.subject_to(X[:, 0] == scene.start)
    opti.subject_to(X[:, N] == scene.goal)
    for k in range(N):
        opti.subject_to(X[:, k + 1] == rk4(X[:, k], U[:, k]))
    if scene.rest:
        opti.subject_to(U[:, 0] == 0)
        opti.subject_to(U[:, N - 1] == 0)
    for name, (lo, hi) in scene.bounds.items():
        if name in s.input_names:
            row = U[s.input_names.index(name), :]
        elif name in s.state_names:
            row = X[s.state_names.index(name), :]
        elif name == "rear_speed":
            row = U[0, :] * ca.cos(X[3, :N])
        elif name == "rear_acceleration":
            rear = U[0, :] * ca.cos(X[3, :N])
            row = (rear[1:] - rear[:-1]) / h
        elif name == "a":
            row = (U[0, 1:] - U[0, :-1]) / h
        else:
            row = X[2, :] - X[4, :]
        opti.subject_to(opti.bounded(lo, row, hi))
    discs = _discs(veh)
    for k in range(N + 1):
        x = X[:, k]
        poses = [(x[0], x[1], x[2])]
        if veh.name == "car-trailer":
            d = veh.parameters["hitch_length"]
            poses.append((x[0] - d * ca.cos(x[4]), x[1] - d * ca.sin(x[4]), x[4]))
        for (centers, r), (px, py, pt) in zip(discs, poses, strict=True):
            for cx, cy in centers:
                c = ca.vertcat(
                    px + cx * ca.cos(pt) - cy * ca.sin(pt), py + cx * ca.sin(pt) + cy * ca.cos(pt)
                )
                for obs in scene.obstacles:
                    if isinstance(obs, Circle):
                        o = np.asarray(obs.center)
                        opti.subject_to(ca.sumsqr(c - o) >= (r + obs.radius) ** 2)
                    elif isinstance(obs, HalfPlane):
                        nn = np.asarray(obs.normal)
                        opti.subject_to(nn[0] * c[0] + nn[1] * c[1] - obs.offset >= r)
                    else:
                        Nrm, b = polygon_halfplanes(obs.array)
                        dist = ca.mtimes(ca.DM(Nrm), c) - ca.DM(b)
                        lse = ca.log(ca.sum1(ca.exp(kappa * dist))) / kappa
                        opti.subject_to(lse >= r + np.log(len(b)) / kappa)
    opti.minimize(h * ca.sumsqr(U))
    for i in range(n):
        if guess is None:
            opti.set_initial(X[i, :], np.linspace(scene.start[i], scene.goal[i], N + 1))
        else:  # warm start: the states of a path on the nodes
            opti.set_initial(X[i, :], np.asarray(guess)[:, i])
    opti.set_initial(U, 0.0)
    opti.solver(
        "ipopt", {"print_time": False}, {"print_level": 0, "max_iter": max_iter, "sb": "yes"}
    )
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
        Uv = np.asarray(sol.value(U)).reshape(m, N)
        solved = True
    except RuntimeError:
        Uv = np.asarray(opti.debug.value(U)).reshape(m, N)
        solved = False
    seconds = time.perf_counter() - t0
    basis = PiecewiseConstant(m, N, scene.T)
    c = check(scene, basis, Uv.reshape(-1), N)
    return c.summary() | dict(ipopt_success=solved, seconds=seconds)
