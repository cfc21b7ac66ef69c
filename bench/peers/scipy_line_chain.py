"""SciPy peer of benchmark (a): solve_ivp's BDF or Radau with the analytic
sparse (constant) Jacobian, integrating [0, T_rise] and [T_rise, T_end] as
two runs (the source's second derivative jumps at T_rise; Kirchhoff restarts
there too). The solver objects are stepped exactly as solve_ivp steps them,
to count steps; output rows come from each step's dense output. Only the
integration is timed.

    python3 bench/peers/scipy_line_chain.py --n 10 --method Radau --out sol.bin
"""
import time

import numpy as np
from scipy.integrate import BDF, Radau

import line_chain as lc

a = lc.args(lambda ap: ap.add_argument("--method", choices=["BDF", "Radau"], default="Radau"))
n = a.n
A, b = lc.matrices(n)
atol = a.atol * lc.nominal(n)
tg = lc.grid()
out = np.zeros((len(tg), 4 * n))
method = {"BDF": BDF, "Radau": Radau}[a.method]


def fun(t, y):
    return A @ y + b * lc.source(t)


stats = dict(steps=0, rejected=0, rhs=0, jac=0, lu=0)
y = np.zeros(4 * n)
k = 1
t0, c0 = time.perf_counter(), time.process_time()
for (ta, tb) in ((0.0, lc.T_RISE), (lc.T_RISE, lc.T_END)):
    s = method(fun, ta, y, tb, rtol=a.rtol, atol=atol, jac=A)
    while s.status == "running":
        s.step()
        stats["steps"] += 1
        if s.status == "failed":
            raise SystemExit("step failed at t = %g" % s.t)
        dense = None
        while k < len(tg) and tg[k] <= s.t + 1e-12:
            if dense is None:
                dense = s.dense_output()
            out[k] = dense(tg[k]) if abs(tg[k] - s.t) > 1e-12 else s.y
            k += 1
    stats["rhs"] += s.nfev
    stats["jac"] += s.njev
    stats["lu"] += s.nlu
    y = s.y.copy()
elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
lc.write(a.out, out)
lc.report(tool="scipy", method=a.method, n=n, rtol=a.rtol, atol=a.atol, time_s=elapsed, cpu_s=cpu, **stats)
