"""The line-chain benchmark (a) of benches/suite.rs for the Python peers.

State order (also of the solution files): per segment (q_i, p_i), then per
mass (x_j, v_j):

    I q_i' = p_{i-1} - p_i - R q_i            (p_0 = p_s(t))
    C p_i' = q_i - q_{i+1}                    (q_{N+1} = A v_1, C = V/K)
    x_j'   = v_j
    m v_j' = [j = 1] A p_N + f_j - f_{j-1},   f_j = k (x_{j+1} - x_j) + d (v_{j+1} - v_j)

with x_{N+1} = v_{N+1} = 0 (the wall) and f_0 = 0. p_s(t) is the raised
cosine P0 (1 - cos(pi t / T_rise)) / 2 up to T_rise, then P0.

Tolerances are Kirchhoff's: rtol, and atol times each state's nominal
magnitude (flow 1e-5 m^3/s, pressure 1e5 Pa, position 1 m, velocity 1 m/s).
"""
import argparse
import json
import resource

import numpy as np

P0, T_RISE = 5e6, 0.1
I_SEG, R_SEG, V_SEG, K_BULK = 5e5, 1e8, 1e-7, 1.5e9
AREA, M_SEG, K_SEG, D_SEG = 1e-4, 0.05, 1e7, 20.0
T_END, DT_OUT = 0.2, 1e-3
NOM = (1e-5, 1e5, 1.0, 1.0)


def args(extra=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=10)
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--atol", type=float, default=1e-9)
    ap.add_argument("--out", default=None, help="solution file: float64 LE rows of 4N")
    if extra:
        extra(ap)
    return ap.parse_args()


def source(t):
    return 0.5 * P0 * (1.0 - np.cos(np.pi * t / T_RISE)) if t < T_RISE else P0


def nominal(n):
    v = np.empty(4 * n)
    v[0:2 * n:2], v[1:2 * n:2] = NOM[0], NOM[1]
    v[2 * n::2], v[2 * n + 1::2] = NOM[2], NOM[3]
    return v


def matrices(n):
    """(A, b) of y' = A y + b p_s(t), A as a scipy.sparse CSC matrix."""
    import scipy.sparse as sp
    s = 4 * n
    C = V_SEG / K_BULK
    rows, cols, vals = [], [], []

    def put(r, c, v):
        rows.append(r); cols.append(c); vals.append(v)

    qi = lambda i: 2 * i
    pi = lambda i: 2 * i + 1
    xi = lambda j: 2 * n + 2 * j
    vi = lambda j: 2 * n + 2 * j + 1
    for i in range(n):
        if i > 0:
            put(qi(i), pi(i - 1), 1 / I_SEG)
        put(qi(i), qi(i), -R_SEG / I_SEG)
        put(qi(i), pi(i), -1 / I_SEG)
        put(pi(i), qi(i), 1 / C)
        if i + 1 < n:
            put(pi(i), qi(i + 1), -1 / C)
        else:
            put(pi(i), vi(0), -AREA / C)
    for j in range(n):
        put(xi(j), vi(j), 1.0)
        if j == 0:
            put(vi(0), pi(n - 1), AREA / M_SEG)
        links = 2.0 if j > 0 else 1.0
        if j > 0:
            put(vi(j), xi(j - 1), K_SEG / M_SEG)
            put(vi(j), vi(j - 1), D_SEG / M_SEG)
        put(vi(j), xi(j), -links * K_SEG / M_SEG)
        put(vi(j), vi(j), -links * D_SEG / M_SEG)
        if j + 1 < n:
            put(vi(j), xi(j + 1), K_SEG / M_SEG)
            put(vi(j), vi(j + 1), D_SEG / M_SEG)
    A = sp.csc_matrix((vals, (rows, cols)), shape=(s, s))
    b = np.zeros(s)
    b[0] = 1 / I_SEG
    return A, b


def grid():
    k = int(round(T_END / DT_OUT))
    return np.arange(k + 1) * DT_OUT


def write(path, sol):
    if path:
        np.ascontiguousarray(sol, dtype="<f8").tofile(path)


def report(**kw):
    kw["maxrss_kib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps(kw))
