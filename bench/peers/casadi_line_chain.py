"""CasADi peer of benchmark (a): SUNDIALS IDAS or CVODES through
casadi.integrator, with CasADi's exact symbolic sparse Jacobian (its
default). CasADi's abstol is one scalar, so the states are scaled by their
nominal magnitudes (y = nominal * z), which makes its error test the same
as a per-state atol = atol * nominal. [0, T_rise] and [T_rise, T_end] are
two integrator calls with 1 ms output grids. Only the calls are timed
(building the integrators is not).

    python3 bench/peers/casadi_line_chain.py --n 10 --plugin cvodes --max-order 2
"""
import time

import casadi as ca
import numpy as np

import line_chain as lc


def extra(ap):
    ap.add_argument("--plugin", choices=["idas", "cvodes"], default="cvodes")
    ap.add_argument("--max-order", type=int, default=None)


a = lc.args(extra)
n = a.n
A, b = lc.matrices(n)
nom = lc.nominal(n)
# z' = S^-1 A S z + S^-1 b u, S = diag(nominal)
As = A.multiply(1.0 / nom[:, None]).multiply(nom[None, :]).tocsc()
bs = b / nom
Ac = ca.DM(ca.Sparsity(As.shape[0], As.shape[1], As.indptr.tolist(), As.indices.tolist()), As.data)
z = ca.SX.sym("z", 4 * n)
t = ca.SX.sym("t")
u = ca.if_else(t < lc.T_RISE, 0.5 * lc.P0 * (1 - ca.cos(np.pi * t / lc.T_RISE)), lc.P0)
ode = ca.mtimes(Ac, z) + ca.DM(bs) * u
opts = {"abstol": a.atol, "reltol": a.rtol, "max_num_steps": 10_000_000}
if a.max_order is not None:
    opts["max_order"] = a.max_order
tg = lc.grid()
kr = int(round(lc.T_RISE / lc.DT_OUT))
dae = {"x": z, "t": t, "ode": ode}
F1 = ca.integrator("rise", a.plugin, dae, 0.0, tg[1:kr + 1].tolist(), opts)
F2 = ca.integrator("hold", a.plugin, dae, lc.T_RISE, tg[kr + 1:].tolist(), opts)
t0, c0 = time.perf_counter(), time.process_time()
r1 = F1(x0=np.zeros(4 * n))
x1 = r1["xf"]
r2 = F2(x0=x1[:, -1])
elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
zs = np.hstack([np.zeros((4 * n, 1)), np.array(x1), np.array(r2["xf"])])
out = (zs * nom[:, None]).T
lc.write(a.out, out)
stats = {}
for F in (F1, F2):
    st = F.stats()
    for key, name in (("nsteps", "steps"), ("nfevals", "rhs"), ("njevals", "jac"),
                      ("nlinsetups", "lu"), ("netfails", "rejected")):
        if key in st:
            stats[name] = stats.get(name, 0) + int(st[key])
lc.report(tool="casadi", plugin=a.plugin, max_order=a.max_order, n=n, rtol=a.rtol, atol=a.atol,
          time_s=elapsed, cpu_s=cpu, **stats)
