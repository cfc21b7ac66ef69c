#!/usr/bin/env python3
"""Generate models/brakes/chevillot_70dof.json, the 76-DOF multi-stage aircraft
brake after Chevillot, Sinou, Hardouin & Jézéquel (2010), "Nonlinear transient
vibrations and coexistences of multi-instabilities induced by friction in an
aircraft braking system" (Chevillot et al., the seed paper: chevillot-aircraft-brake-...).

    python3 tools/gen_chevillot.py            # writes the model
    python3 tools/gen_chevillot.py --print    # also prints the DOF table and ω_i

The paper's 70 parameters are confidential; the values below are chosen for a
narrow-body-class carbon brake and justified in docs/models/chevillot_70dof.md.
Every number the model uses is a model parameter of the JSON file except the
structural mass and stiffness matrices handed to translational.ModalDamping,
which this script assembles from the same numbers (M: the masses and
inertias; K: every spring and stiffness matrix, the brake rod, and the
tangent of each brake.AnnularContact at the static equilibrium under the
nominal pressure, friction left out — chevillot §2.2.4's "undamped,
non-frictional" basis). Change a parameter here and regenerate, not in the
JSON: ModalDamping reads M and K as numbers at flattening.

Frame (brake.AnnularContact's): X the axle, pressure pushes +X; theta the
rotation about Z (X–Y plane, paired with y: dy/dx = theta), psi about Y (X–Z
plane, paired with z: dz/dx = −psi), phi about +X.
"""
import json
import math
import sys
from pathlib import Path

import numpy as np

# ---------------------------------------------------------------- parameters
P = {
    # hydraulics and friction
    "P": 8e6,          # brake pressure [Pa]
    "A_p": 88e-4,      # total piston area: 7 pistons of 40 mm [m^2]
    "mu": 0.35,        # friction coefficient of each rotor/stator interface
    "w_wheel": 60.0,   # wheel speed [rad/s] (about 25 m/s on a 0.42 m tyre)
    # annulus and cubic contact stress (sinou2006-class carbon stack)
    "Ri": 0.14, "Re": 0.22,
    "K1": 1e9, "K2": 1e12, "K3": 5e15,
    # masses [kg] and inertias [kg m^2]
    "m_H": 25.0, "Jt_H": 0.4, "Jp_H": 0.8,        # piston housing
    "m_P": 3.0,                                 # pistons (+ fluid), tilt from r_p
    "m_T": 6.0, "Jt_T": 0.05,                   # torque-tube node (x3)
    "m_S": 8.0, "m_S0": 9.0, "m_S4": 12.0,      # stators, pressure plate, back plate
    "m_R": 9.0,                                 # rotors
    "m_W": 60.0, "Jt_W": 2.0,                   # wheel rim + tyre share
    "r_T": 0.13,                                # torque-tube radius [m]
    "r_p": 0.18,                                # piston circle radius [m]
    # stiffnesses
    "k_Hx": 5e8, "k_Ht": 2e7,                   # housing on the axle: axial, tilt
    "k_h": 5e8,                                 # piston bore guidance (tilt of the piston ring)
    "k_i": 1e9,                                 # piston insulators
    "EI_T": 3e6, "GJ_T": 2.3e6,                 # slotted torque tube, bending / torsion
    "L_T0": 0.08, "L_T1": 0.07, "L_T2": 0.07,   # tube segments housing-T1-T2-T3 [m]
    "k_ta": 1e9,                                # tube axial (back plate to housing)
    "k_ky": 5e7, "k_kp": 3e6, "k_kt": 1e5,      # stator splines: lateral, torsion, tilt
    "k_by": 5e8, "k_bp": 3e7, "k_bt": 5e7,      # back plate bolted to the tube end
    "k_ry": 5e7, "k_rt": 1e5,                   # rotor drive keys in the wheel
    "k_wy": 3e8, "k_wt": 3e6,                   # wheel bearings on the axle
    "K_rod": 5e7, "alpha": 0.1, "R_rod": 0.3, "d_rod": 0.08,  # torque take-out rod
    # modal damping and the kick that seeds the unstable modes
    "zeta": 0.01,
    "F_kick": 200.0, "t_kick": 2e-3,
}

STATORS = ["S0", "S1", "S2", "S3", "S4"]
ROTORS = ["R1", "R2", "R3", "R4"]
TUBE = ["T1", "T2", "T3"]
KEYED = {"S0": "T1", "S1": "T1", "S2": "T2", "S3": "T3", "S4": "T3"}


def annulus(k):
    return math.pi * (P["Re"] ** k - P["Ri"] ** k)


def static_compression():
    """d solving A2·(K1 d + K2 d² + K3 d³) = P·A_p (every interface carries the stack force)."""
    F = P["P"] * P["A_p"]
    A2 = annulus(2)
    d = F / (A2 * P["K1"])
    for _ in range(100):
        f = A2 * (P["K1"] * d + P["K2"] * d**2 + P["K3"] * d**3) - F
        df = A2 * (P["K1"] + 2 * P["K2"] * d + 3 * P["K3"] * d**2)
        d -= f / df
    return d


# ---------------------------------------------------------------- DOFs
dofs = []  # (name, "x" translational | "r" rotational, inertia)


def dof(name, kind, inertia):
    dofs.append((name, kind, inertia))


def disc_tilt(m):
    return m * (P["Ri"] ** 2 + P["Re"] ** 2) / 4


dof("H_x", "x", P["m_H"]); dof("H_th", "r", P["Jt_H"]); dof("H_ps", "r", P["Jt_H"]); dof("H_ph", "r", P["Jp_H"])
Jt_P = P["m_P"] * P["r_p"] ** 2 / 2
dof("P_x", "x", P["m_P"]); dof("P_th", "r", Jt_P); dof("P_ps", "r", Jt_P)
for t in TUBE:
    dof(f"{t}_y", "x", P["m_T"]); dof(f"{t}_z", "x", P["m_T"])
    dof(f"{t}_th", "r", P["Jt_T"]); dof(f"{t}_ps", "r", P["Jt_T"])
    dof(f"{t}_ph", "r", P["m_T"] * P["r_T"] ** 2)
for s in STATORS:
    m = P["m_S0"] if s == "S0" else P["m_S4"] if s == "S4" else P["m_S"]
    for c in ("x", "y", "z"):
        dof(f"{s}_{c}", "x", m)
    dof(f"{s}_th", "r", disc_tilt(m)); dof(f"{s}_ps", "r", disc_tilt(m)); dof(f"{s}_ph", "r", 2 * disc_tilt(m))
for r in ROTORS:
    m = P["m_R"]
    for c in ("x", "y", "z"):
        dof(f"{r}_{c}", "x", m)
    dof(f"{r}_th", "r", disc_tilt(m)); dof(f"{r}_ps", "r", disc_tilt(m))
dof("W_y", "x", P["m_W"]); dof("W_z", "x", P["m_W"]); dof("W_th", "r", P["Jt_W"]); dof("W_ps", "r", P["Jt_W"])

index = {n: i for i, (n, _, _) in enumerate(dofs)}
N = len(dofs)
K = np.zeros((N, N))
elements = []  # (name, [dof names], local K)


def element(name, names, k):
    k = np.asarray(k, dtype=float)
    elements.append((name, names, k))
    for a, na in enumerate(names):
        for b, nb in enumerate(names):
            K[index[na], index[nb]] += k[a, b]


def spring2(name, a, b, k):
    element(name, [a, b], [[k, -k], [-k, k]])


def ground(name, a, k):
    element(name, [a], [[k]])


def beam(L, EI):
    """Euler–Bernoulli element over (v1, s1, v2, s2), s = dv/dx."""
    c = EI / L**3
    return c * np.array([
        [12, 6 * L, -12, 6 * L],
        [6 * L, 4 * L * L, -6 * L, 2 * L * L],
        [-12, -6 * L, 12, -6 * L],
        [6 * L, 2 * L * L, -6 * L, 4 * L * L],
    ])


# housing on the axle
ground("k_Hx", "H_x", P["k_Hx"]); ground("k_Hth", "H_th", P["k_Ht"]); ground("k_Hps", "H_ps", P["k_Ht"])
# pistons: the pressure is held by the supply, so the fluid adds no axial stiffness (the
# force P·A_p is constant); a tilt of the piston ring in the housing is resisted by the
# bore guidance, k_h per piston line spread on the circle r_p (tilt k·r_p²/2). Insulators
# between pistons and pressure plate: axial k_i, tilt k_i·r_p²/2.
spring2("guide_th", "H_th", "P_th", P["k_h"] * P["r_p"] ** 2 / 2)
spring2("guide_ps", "H_ps", "P_ps", P["k_h"] * P["r_p"] ** 2 / 2)
for nm, a, b, k in (("ins", "P", "S0", P["k_i"]),):
    spring2(f"{nm}_x", f"{a}_x", f"{b}_x", k)
    spring2(f"{nm}_th", f"{a}_th", f"{b}_th", k * P["r_p"] ** 2 / 2)
    spring2(f"{nm}_ps", f"{a}_ps", f"{b}_ps", k * P["r_p"] ** 2 / 2)
# torque tube: root clamped in the housing (lateral on the axle, tilts and torsion the housing's)
seg = [("H", "T1", P["L_T0"]), ("T1", "T2", P["L_T1"]), ("T2", "T3", P["L_T2"])]
flip = np.diag([1.0, -1.0, 1.0, -1.0])  # X–Z plane: slope dz/dx = −psi
for a, b, L in seg:
    kb = beam(L, P["EI_T"])
    kz = flip @ kb @ flip
    if a == "H":  # root lateral displacement is the axle's (0): keep rows/cols 1..3
        element(f"tube_{b}_xy", ["H_th", f"{b}_y", f"{b}_th"], kb[1:, 1:])
        element(f"tube_{b}_xz", ["H_ps", f"{b}_z", f"{b}_ps"], kz[1:, 1:])
    else:
        element(f"tube_{b}_xy", [f"{a}_y", f"{a}_th", f"{b}_y", f"{b}_th"], kb)
        element(f"tube_{b}_xz", [f"{a}_z", f"{a}_ps", f"{b}_z", f"{b}_ps"], kz)
    spring2(f"tube_{b}_ph", f"{a}_ph", f"{b}_ph", P["GJ_T"] / L)
spring2("tube_ax", "H_x", "S4_x", P["k_ta"])
# stator splines / back-plate bolts on the tube
for s in STATORS:
    t = KEYED[s]
    ky, kp, kt = (P["k_by"], P["k_bp"], P["k_bt"]) if s == "S4" else (P["k_ky"], P["k_kp"], P["k_kt"])
    spring2(f"key_{s}_y", f"{s}_y", f"{t}_y", ky)
    spring2(f"key_{s}_z", f"{s}_z", f"{t}_z", ky)
    spring2(f"key_{s}_ph", f"{s}_ph", f"{t}_ph", kp)
    spring2(f"key_{s}_th", f"{s}_th", f"{t}_th", kt)
    spring2(f"key_{s}_ps", f"{s}_ps", f"{t}_ps", kt)
# rotor drive keys in the wheel, wheel bearings
for r in ROTORS:
    spring2(f"key_{r}_y", f"{r}_y", "W_y", P["k_ry"])
    spring2(f"key_{r}_z", f"{r}_z", "W_z", P["k_ry"])
    spring2(f"key_{r}_th", f"{r}_th", "W_th", P["k_rt"])
    spring2(f"key_{r}_ps", f"{r}_ps", "W_ps", P["k_rt"])
ground("brg_y", "W_y", P["k_wy"]); ground("brg_z", "W_z", P["k_wy"])
ground("brg_th", "W_th", P["k_wt"]); ground("brg_ps", "W_ps", P["k_wt"])

# ---------------------------------------------------------------- K for ModalDamping: + rod, + contact tangents
K_struct = K.copy()
Kmd = K.copy()
sa, ca = math.sin(P["alpha"]), math.cos(P["alpha"])
g = {"H_x": sa, "H_th": P["R_rod"] * sa, "H_ps": -P["d_rod"] * ca, "H_ph": P["R_rod"] * ca}
for a, ga in g.items():
    for b, gb in g.items():
        Kmd[index[a], index[b]] += P["K_rod"] * ga * gb
d0 = static_compression()
tangent = P["K1"] + 2 * P["K2"] * d0 + 3 * P["K3"] * d0**2
k_ax, k_tilt = annulus(2) * tangent, annulus(4) / 4 * tangent
stack = ["S0", "R1", "S1", "R2", "S2", "R3", "S3", "R4", "S4"]
interfaces = list(zip(stack[:-1], stack[1:]))
for a, b in interfaces:
    for c, k in (("x", k_ax), ("th", k_tilt), ("ps", k_tilt)):
        i, j = index[f"{a}_{c}"], index[f"{b}_{c}"]
        Kmd[i, i] += k; Kmd[j, j] += k; Kmd[i, j] -= k; Kmd[j, i] -= k

Mdiag = np.array([m for _, _, m in dofs])
lam, _ = np.linalg.eigh(np.diag(Mdiag ** -0.5) @ Kmd @ np.diag(Mdiag ** -0.5))
freqs = np.sqrt(np.maximum(lam, 0)) / (2 * math.pi)


# ---------------------------------------------------------------- netlist
def num(x):
    return float(f"{x:.12g}")


params = {k: num(v) for k, v in P.items()}
units = {"P": "Pa", "A_p": "m^2", "w_wheel": "rad/s", "Ri": "m", "Re": "m", "t_kick": "s", "F_kick": "N",
         "K_rod": "N/m", "R_rod": "m", "d_rod": "m"}
for k, u in units.items():
    params[k] = f"{num(P[k])} {u}"
comps = {}
conns = {n: [] for n, _, _ in dofs}

for n, kind, inertia in dofs:
    if kind == "x":
        comps[n] = {"type": "translational.Mass", "params": {"m": num(inertia)}}
    else:
        comps[n] = {"type": "rotational.Inertia", "params": {"J": num(inertia)}}
    conns[n].append(f"{n}.a")
for name, names, k in elements:
    comps[name] = {"type": "translational.StiffnessMatrix",
                   "params": {"n": len(names), "K": [[num(v) for v in row] for row in k]}}
    for i, d in enumerate(names):
        conns[d].append(f"{name}.p{i + 1}")
comps["ground_t"] = {"type": "translational.Fixed"}
comps["ground_r"] = {"type": "rotational.Fixed"}
# the wheel's spin, shared by the interfaces whose stator sits on the +X side
comps["wheel_speed"] = {"type": "signal.Constant", "params": {"k": "=w_wheel"}}
comps["spin"] = {"type": "rotational.Speed"}
extra = [["wheel_speed.y", "spin.w"]]
spin_node = ["spin.flange"]
for i, (a, b) in enumerate(interfaces):
    c = f"contact{i + 1}"
    comps[c] = {"type": "brake.AnnularContact",
                "params": {"Ri": "=Ri", "Re": "=Re", "K1": "=K1", "K2": "=K2", "K3": "=K3", "mu": "=mu",
                           "w_rotor": "=w_wheel", "x_contact": 0.0}}
    if a.startswith("S"):  # stator on the −X side: the component's own orientation
        s, r = a, b
        lo, hi = s, r
    else:                  # stator on +X: the rotor takes the "stator" ports (the −X body)
        s, r = b, a
        lo, hi = r, s
    for q in ("x", "y", "z"):
        conns[f"{lo}_{q}"].append(f"{c}.stator_{q}")
        conns[f"{hi}_{q}"].append(f"{c}.rotor_{q}")
    conns[f"{lo}_th"].append(f"{c}.stator_theta"); conns[f"{lo}_ps"].append(f"{c}.stator_psi")
    conns[f"{hi}_th"].append(f"{c}.rotor_theta"); conns[f"{hi}_ps"].append(f"{c}.rotor_psi")
    if lo == s:
        conns[f"{s}_ph"].append(f"{c}.stator_phi")   # rotor spins at w_rotor
    else:
        conns[f"{s}_ph"].append(f"{c}.rotor_phi")     # slip w_rel = der(S.phi) − w_wheel
        spin_node.append(f"{c}.stator_phi")
extra.append(spin_node)
comps["rod"] = {"type": "brake.BrakeRod",
                "params": {"K_rod": "=K_rod", "alpha": "=alpha", "R_e": "=R_rod", "d_e": "=d_rod"}}
for q, port in (("x", "housing_x"), ("th", "housing_theta"), ("ps", "housing_psi"), ("ph", "housing_phi")):
    conns[f"H_{q}"].append(f"rod.{port}")
# pressure: +P·A_p on the pistons, −P·A_p on the housing (internal force of the cylinders)
comps["pressure"] = {"type": "signal.Constant", "params": {"k": "=P*A_p"}}
comps["reaction"] = {"type": "signal.Gain", "params": {"k": -1.0}}
comps["push_P"] = {"type": "translational.Force"}
comps["push_H"] = {"type": "translational.Force"}
extra += [["pressure.y", "push_P.f", "reaction.u"], ["reaction.y", "push_H.f"]]
conns["P_x"].append("push_P.flange"); conns["H_x"].append("push_H.flange")
# kick: a half-sine lateral force on the torque-tube end and a torque on stator S2
comps["kick"] = {"type": "signal.Expression",
                 "params": {"expr": "=if(t < t_kick, F_kick*sin(pi*t/t_kick), 0)"}}
comps["kick_y"] = {"type": "translational.Force"}
comps["kick_arm"] = {"type": "signal.Gain", "params": {"k": "=Re"}}
comps["kick_ph"] = {"type": "rotational.Torque"}
extra += [["kick.y", "kick_y.f", "kick_arm.u"], ["kick_arm.y", "kick_ph.tau"]]
conns["T3_y"].append("kick_y.flange"); conns["S2_ph"].append("kick_ph.flange")
# modal damping over every DOF, in the order of the DOF table
comps["modal"] = {"type": "translational.ModalDamping",
                  "params": {"n": N,
                             "M": [[num(Mdiag[i]) if i == j else 0.0 for j in range(N)] for i in range(N)],
                             "K": [[num(v) for v in row] for row in Kmd],
                             "zeta": "=zeta"}}
for i, (n, _, _) in enumerate(dofs):
    conns[n].append(f"modal.p{i + 1}")

connections = [ports for ports in conns.values()] + extra
model = {
    "format": "kirchhoff/1",
    "name": "chevillot_70dof",
    "description": (
        f"{N}-DOF multi-stage aircraft carbon brake after Chevillot et al. 2010 (JSV): piston housing, "
        "pistons, torque tube (3 beam nodes), 5 stators (pressure plate, 3 stators, back plate) and 4 rotors "
        "with axial, tilt and lateral DOFs (stators also torsion), wheel; 8 rotor/stator interfaces "
        "(brake.AnnularContact, cubic contact stress, Coulomb friction), torque take-out rod with offset angle "
        "(brake.BrakeRod), hydraulic force P*A_p between housing and pistons, modal damping zeta on every mode "
        "of the frictionless structure (translational.ModalDamping). Generated by tools/gen_chevillot.py; "
        "see docs/models/chevillot_70dof.md."),
    "parameters": params,
    "components": comps,
    "connections": connections,
    "outputs": ["S2_th.phi", "T3_y.x", "T3_z.x", "H_x.x", "H_ph.phi", "S2_ph.phi", "S2_y.x", "S0_th.phi",
                "contact1.d", "contact1.F_N", "contact1.T_brake", "contact8.d", "rod.F_X"],
    "initial": "equilibrium",
    "experiment": {"t_end": "0.01 s", "output_interval": "0.1 ms"},
}

out = Path(__file__).resolve().parent.parent / "models" / "brakes" / "chevillot_70dof.json"
out.write_text(json.dumps(model, indent=1) + "\n")
if "--print" in sys.argv:
    print(f"{N} DOFs, d0 = {d0 * 1e6:.3f} um, k_ax = {k_ax:.4e} N/m, k_tilt = {k_tilt:.4e} N m/rad")
    print("undamped frictionless frequencies [Hz]:", " ".join(f"{f:.1f}" for f in freqs))
print(f"wrote {out} ({N} DOFs, {len(comps)} components)")
