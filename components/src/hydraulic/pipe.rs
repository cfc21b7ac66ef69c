//! Hydraulic line models: `hydraulic.Pipe` with `model` = `c`, `rcr`,
//! `ircir`, `distributed` (a ladder of N cells) or `modal` (a truncated
//! modal expansion of the transmission line), each with a choice of wall
//! friction (`none`, `laminar`, `fdf`, `turbulent`) and wall compliance
//! (`rigid`, `elastic`, `hose`). The physics and its derivations are in
//! docs/theory/lines.md.
//!
//! Totals are exact under segmentation: the cells' volumes sum to A·L, their
//! inertances to ρL/A and their laminar resistances to 128μL/(πD⁴). The
//! ladder is the staggered (centred) grid: capacitive ends carry half a
//! cell's volume and inertive ends half a cell's inertance, so the modes
//! converge as 1/N² (see [`ladder`]).

use crate::*;

/// An exponential-sum approximation `W(τ) ≈ Σ m_k e^{−n_k τ}` of Zielke's
/// weighting function for laminar frequency-dependent friction (τ = ν t / R²).
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    pub name: &'static str,
    pub m: &'static [f64],
    pub n: &'static [f64],
}

/// Schohl, G. A. (1993), "Improved approximate method for simulating
/// frequency-dependent friction in transient laminar flow", J. Fluids Eng.
/// 115(3), 420–424: five terms, within 5.5 % of Zielke's W for
/// 1e-5 ≤ τ ≤ 0.2 (worst near τ = 5e-3; checked by a unit test below).
pub const SCHOHL_1993: Kernel = Kernel {
    name: "schohl",
    m: &[1.051, 2.358, 9.021, 29.47, 79.55],
    n: &[26.65, 100.0, 669.6, 6497.0, 57990.0],
};

/// Trikha, A. K. (1975), "An efficient method for simulating
/// frequency-dependent friction in transient liquid flow", J. Fluids Eng.
/// 97(1), 97–105: three terms, coarser (up to 38 % off Zielke's W for
/// 1e-4 ≤ τ ≤ 0.2, worst near τ = 5e-3).
pub const TRIKHA_1975: Kernel = Kernel {
    name: "trikha",
    m: &[40.0, 8.1, 1.0],
    n: &[8000.0, 200.0, 26.4],
};

/// Zielke's (1968) weighting function W(τ) for laminar unsteady wall shear,
/// τ = ν t / R² (series for τ ≤ 0.02, five Bessel-zero exponentials above).
pub fn zielke_weighting(tau: f64) -> f64 {
    if tau <= 0.02 {
        0.282095 / tau.sqrt() - 1.25
            + 1.057855 * tau.sqrt()
            + 0.9375 * tau
            + 0.396696 * tau.powf(1.5)
            - 0.351563 * tau * tau
    } else {
        [26.3744f64, 70.8493, 135.0198, 218.9216, 322.5544]
            .iter()
            .map(|n| (-n * tau).exp())
            .sum()
    }
}

/// Which kind of element sits at a line end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// Capacitive: the end is a pressure node (half a cell's volume); the
    /// port pressure is the node's state.
    C,
    /// Resistive–inertive: the end is a flow branch (half a cell's length);
    /// the port flow is the branch's state.
    IR,
}

/// One element of a ladder, from port a to port b, with its share of the
/// line: a node's share of the volume or a branch's share of the length
/// (so of the inertance and of the laminar resistance).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    Node(f64),
    Branch(f64),
}

/// The staggered ladder of `n ≥ 1` cells between ends `a` and `b`.
///
/// Nodes and branches alternate. Interior elements have the full share Δ,
/// the two end elements half of it, so that the grid is centred: node i
/// sits at x = i·Δ·L from its capacitive end, or (i − ½)·Δ·L from an
/// inertive one, and every boundary falls exactly at x = 0 and x = L.
/// IR–IR: n nodes, n + 1 branches, Δ = 1/n (Amesim's IR-C-IR-…-C-IR).
/// C–C: n + 1 nodes, n branches, Δ = 1/n. C–IR and IR–C: n nodes and n
/// branches, Δ = 1/(n − ½). The node shares and the branch shares each sum to 1.
pub fn ladder(a: End, b: End, n: usize) -> Vec<Cell> {
    assert!(n >= 1, "a ladder has at least one cell");
    let (count, delta) = if a == b {
        (2 * n + 1, 1.0 / n as f64)
    } else {
        (2 * n, 1.0 / (n as f64 - 0.5))
    };
    (0..count)
        .map(|k| {
            let share = if k == 0 || k + 1 == count {
                delta / 2.0
            } else {
                delta
            };
            let node = (k % 2 == 0) == (a == End::C);
            if node {
                Cell::Node(share)
            } else {
                Cell::Branch(share)
            }
        })
        .collect()
}

/// Σ_{j>n} 1/j² and Σ_{j>n} (−1)^j/j²: the modes a truncated modal line leaves out.
pub fn modal_tails(n: usize) -> (f64, f64) {
    let pi2 = std::f64::consts::PI * std::f64::consts::PI;
    let mut s1 = pi2 / 6.0;
    let mut s2 = -pi2 / 12.0;
    for j in 1..=n {
        let jj = (j * j) as f64;
        s1 -= 1.0 / jj;
        s2 -= if j % 2 == 0 { 1.0 } else { -1.0 } / jj;
    }
    (s1, s2)
}

const MODELS: &[&str] = &["c", "rcr", "ircir", "distributed", "modal"];
const FRICTIONS: &[&str] = &["none", "laminar", "fdf", "turbulent"];
const WALLS: &[&str] = &["rigid", "elastic", "hose"];
const ENDS: &[&str] = &["ir-ir", "c-c", "c-ir", "ir-c"];
const KERNELS: &[&str] = &["schohl", "trikha"];

const fn choice(
    name: &'static str,
    options: &'static [&'static str],
    default: &'static str,
    doc: &'static str,
) -> ParamSpec {
    ParamSpec {
        name,
        kind: ParamKind::Choice(options),
        dim: Dimension::NONE,
        default: DefaultValue::Text(default),
        doc,
        bounds: Bounds::ANY,
    }
}

/// A hydraulic line.
pub struct Pipe;
static PIPE: ComponentSpec = ComponentSpec {
    type_name: "hydraulic.Pipe",
    summary: "Hydraulic line: C, R-C-R, IR-C-IR, distributed (N cells) or modal, with laminar, frequency-dependent or turbulent friction and a rigid, elastic or hose wall.",
    doc: "A circular line of length L and bore D (A = πD²/4) filled with the fluid (ρ, K, μ). Totals: \
          capacitance C = A·L/K + C_wall with C_wall = 0 (`rigid`), A·L·D/(E·e) (`elastic`, thin-wall \
          Korteweg) or expansion·L (`hose`), so K_eff = A·L/C and the wave speed is c = √(K_eff/ρ); \
          inertance I = ρL/A; laminar resistance R = 128μL/(πD⁴). Ladder nodes take the fluid's capacitance law (V_i/K, or \
          the entrained-air mixture law of `hydraulic.Volume` when the fluid has `air_fraction`); `modal` \
          uses the pure liquid's K. \
          `model`: `c` one node, `C·der(p) = q_a + q_b`, p_a = p_b = p (no friction, no inertia; \
          `friction`, `ends` and `segments` are ignored); `rcr` one cell without inertia (R/2–C–R/2 for \
          `ends` = `ir-ir`, C/2–R–C/2 for `c-c`: Amesim's compressibility + friction line); `ircir` one \
          cell with inertia (I/2,R/2–C–I/2,R/2: Amesim's simple wave-equation line; `rcr` and `ircir` \
          ignore `segments`); `distributed` N = `segments` \
          cells of the staggered ladder: nodes `C_i·der(p[i]) = q_in − q_out`, branches \
          `I_j·der(q[j]) + Δp_f(q[j]) = p_up − p_down`, interior cells full, the end elements half (half \
          volumes at capacitive ends, half inertances and resistances at inertive ends), so the shares \
          sum exactly to C, I and R and the modes converge as 1/N²; `ends` chooses the end elements \
          (`ir-ir`: flow states at both ports, to sit between pressure-imposing parts; `c-c`: pressure \
          states, half volumes; `c-ir`, `ir-c` mixed; C–C: N + 1 nodes, IR–IR: N + 1 branches, mixed: N \
          of each with Δ = L/(N − ½)). `modal` is the truncated modal expansion of the admittance of the \
          uniform line (pressures in, flows out), segments = number of modes n: a rigid column \
          `I·der(q[0]) + Δp_f(q[0]) = p_a − p_b` and per mode j the oscillator `der(v[j]) = w[j]`, \
          `I·der(w[j]) + Δp_f(w[j]) + I·ω_j²·v[j] = 2·(p_a − (−1)^j·p_b)` with ω_j = jπc/L, \
          `q_a = q[0] + Σ w[j] + C·(s1·der(p_a) − s2·der(p_b))·2/π²`, \
          `q_b = −q[0] − Σ (−1)^j w[j] + C·(s1·der(p_b) − s2·der(p_a))·2/π²` where s1 = Σ_{j>n} 1/j², \
          s2 = Σ_{j>n} (−1)^j/j² restore the compliance of the truncated modes (static volume exact); \
          exact for the uniform R-L-C line (the modal approximation of Hullender et al. and Mäkinen, Piché & \
          Ellman 2000; `ends` is ignored: the residual compliance makes either end safe next to anything). \
          `friction` Δp_f per branch or mode: `none` 0; `laminar` R_j·q; `fdf` laminar plus Zielke's \
          unsteady wall shear, its weighting function approximated by Σ m_k e^{−n_k τ} (`fdf_kernel`: \
          Schohl 1993, 5 terms, or Trikha 1975, 3 terms): `Δp_f = R_j·q + (R_j/2)·Σ_k (z_k + m_k·q)`, \
          `der(z_k) = −a_k·(z_k + m_k·q)`, a_k = n_k·4μ/(ρD²), one state z per term and branch, zero \
          at steady flow (no resistance beyond laminar); `turbulent` quasi-steady Darcy–Weisbach \
          `Δp_f = R_j·q·g(Re)`, Re = 4ρ|q|/(πDμ), g = 1 (laminar, f = 64/Re) below `Re_laminar`, \
          Blasius g = 0.3164·Re^{3/4}/64 above `Re_turbulent`, a C¹ smoothstep blend between (for \
          `modal` the factor of the mean flow q[0] scales every mode). `c` ignores `friction`. \
          Port flows are positive into the line; p_a, p_b, q_a, q_b name the port values. Derivations, \
          tests and when to use which model: docs/theory/lines.md.",
    ports: &[port("a", HYD, "end a"), port("b", HYD, "end b")],
    params: &[
        real("length", Dimension::LENGTH, Required, "length L").positive(),
        real("diameter", Dimension::LENGTH, Required, "inner diameter D").positive(),
        ParamSpec { name: "fluid", kind: ParamKind::Fluid, dim: Dimension::NONE, default: Optional, doc: "name of one of the model's fluids (default: the only one)", bounds: Bounds::ANY },
        choice("model", MODELS, "distributed", "line model"),
        ParamSpec { name: "segments", kind: ParamKind::Integer, dim: Dimension::NONE, default: Default(10.0), doc: "cells (`distributed`, ≥ 1) or modes (`modal`, ≥ 0)", bounds: Bounds::ANY },
        choice("ends", ENDS, "ir-ir", "end elements a-b of the ladder models (rcr, ircir, distributed): ir = resistive–inertive (flow state), c = capacitive (pressure state)"),
        choice("friction", FRICTIONS, "laminar", "wall friction"),
        choice("fdf_kernel", KERNELS, "schohl", "exponential-sum approximation of Zielke's weighting function (friction fdf)"),
        real("Re_laminar", Dimension::NONE, Default(2000.0), "end of the laminar range (friction turbulent)"),
        real("Re_turbulent", Dimension::NONE, Default(4000.0), "start of the Blasius range (friction turbulent)"),
        choice("wall", WALLS, "rigid", "wall compliance"),
        real("E", Dimension::PRESSURE, Default(2.1e11), "Young's modulus of the wall (wall elastic; default steel)").positive(),
        real("thickness", Dimension::LENGTH, Optional, "wall thickness e (wall elastic)").positive(),
        real("expansion", Dimension::HYD_EXPANSION, Optional, "volumetric expansion of a hose per length and pressure dV/(dp·L) (wall hose)").non_negative(),
    ],
    vars: &[
        var("p_a", Dimension::PRESSURE, "pressure at end a"),
        var("p_b", Dimension::PRESSURE, "pressure at end b"),
        var("q_a", Dimension::FLOW, "flow into the line at end a"),
        var("q_b", Dimension::FLOW, "flow into the line at end b"),
    ],
};

/// The line's totals and friction settings as expressions.
struct Line<'a> {
    /// total capacitance A·L/K + C_wall [m³/Pa] of the pure liquid
    c: Ex<'a>,
    /// the line's volume A·L and its wall compliance C_wall
    volume: Ex<'a>,
    c_wall: Ex<'a>,
    fluid: FluidParams,
    /// total inertance ρL/A
    i: Ex<'a>,
    /// total laminar resistance 128μL/(πD⁴)
    r: Ex<'a>,
    /// Re per unit |q|: 4ρ/(πDμ)
    re_per_q: Ex<'a>,
    /// ν/R² = 4μ/(ρD²), the rate unit of the fdf kernel
    nu_r2: Ex<'a>,
    friction: Friction,
    kernel: Kernel,
    re_lam: Ex<'a>,
    re_turb: Ex<'a>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Friction {
    None,
    Laminar,
    Fdf,
    Turbulent,
}

impl<'a> Line<'a> {
    /// g(Re) of the turbulent blend at flow q (1 in the laminar range).
    fn turbulence_factor(&self, q: Ex<'a>) -> Ex<'a> {
        let re = self.re_per_q * q.abs();
        let s = ((re - self.re_lam) / (self.re_turb - self.re_lam))
            .max(0.0)
            .min(1.0);
        let h = s * s * (3.0 - 2.0 * s);
        let blasius = 0.3164 / 64.0 * re.max(self.re_lam).powf(0.75);
        1.0 + h * (blasius - 1.0)
    }

    /// The friction pressure drop of an element with share `share` of the
    /// line carrying flow `q`; `g` is the turbulence factor to use (its own
    /// flow's, or the mean flow's for modal lines). `tag` names the fdf states.
    fn drop(
        &self,
        s: &mut Scope<'a>,
        share: f64,
        q: Ex<'a>,
        g: Option<Ex<'a>>,
        tag: &str,
    ) -> Ex<'a> {
        let r = self.r * share;
        match self.friction {
            Friction::None => s.num(0.0),
            Friction::Laminar => r * q,
            Friction::Turbulent => r * q * g.unwrap_or_else(|| self.turbulence_factor(q)),
            Friction::Fdf => {
                let mut unsteady = s.num(0.0);
                for (k, (&m, &n)) in self.kernel.m.iter().zip(self.kernel.n).enumerate() {
                    let z = s.new_var(&format!("z[{tag}][{}]", k + 1), Dimension::FLOW, true);
                    let y = z + m * q;
                    let dz = s.der(z);
                    s.eq(dz, -(self.nu_r2 * n) * y);
                    unsteady = unsteady + y;
                }
                r * q + r * 0.5 * unsteady
            }
        }
    }
}

impl Component for Pipe {
    fn spec(&self) -> &'static ComponentSpec {
        &PIPE
    }
    fn equations(&self, s: &mut Scope) -> Result<(), ComponentError> {
        let (pa, pb, qa, qb) = (s.v("p_a"), s.v("p_b"), s.v("q_a"), s.v("q_b"));
        s.eq(pa, s.across("a"));
        s.eq(pb, s.across("b"));
        s.eq(qa, s.through("a"));
        s.eq(qb, s.through("b"));

        let fluid = s.fluid("fluid");
        let (rho, k, mu) = (
            s.leaf(fluid.density),
            s.leaf(fluid.bulk_modulus),
            s.leaf(fluid.viscosity),
        );
        let (len, d) = (s.p("length"), s.p("diameter"));
        let area = std::f64::consts::PI / 4.0 * d * d;
        let c_wall = match s.text("wall") {
            "rigid" => s.num(0.0),
            "elastic" => {
                let e = s.p_opt("thickness").ok_or_else(|| {
                    s.bad_param("thickness", "the wall thickness [m] (wall elastic)")
                })?;
                area * len * d / (s.p("E") * e)
            }
            _ => {
                s.p_opt("expansion").ok_or_else(|| {
                    s.bad_param(
                        "expansion",
                        "the hose's volumetric expansion [m³/(Pa·m)] (wall hose)",
                    )
                })? * len
            }
        };
        let friction = match s.text("friction") {
            "none" => Friction::None,
            "laminar" => Friction::Laminar,
            "fdf" => Friction::Fdf,
            _ => Friction::Turbulent,
        };
        let line = Line {
            c: area * len / k + c_wall,
            volume: area * len,
            c_wall,
            fluid,
            i: rho * len / area,
            r: 128.0 * mu * len / (std::f64::consts::PI * d * d * d * d),
            re_per_q: 4.0 * rho / (std::f64::consts::PI * d * mu),
            nu_r2: 4.0 * mu / (rho * d * d),
            friction,
            kernel: if s.text("fdf_kernel") == "trikha" {
                TRIKHA_1975
            } else {
                SCHOHL_1993
            },
            re_lam: s.p("Re_laminar"),
            re_turb: s.p("Re_turbulent"),
        };
        let model = s.text("model").to_string();
        let segments = s.int("segments");
        // a bound far above any useful discretisation, so a typo cannot exhaust memory
        const MAX_SEGMENTS: i64 = 100_000;
        if segments > MAX_SEGMENTS {
            return Err(s.bad_param(
                "segments",
                format!("at most {MAX_SEGMENTS}, got {segments}"),
            ));
        }
        if model == "modal" {
            if segments < 0 {
                return Err(
                    s.bad_param("segments", format!("a number of modes ≥ 0, got {segments}"))
                );
            }
            return modal(s, &line, segments as usize, [pa, pb, qa, qb]);
        }
        let cells = match model.as_str() {
            "c" => vec![Cell::Node(1.0)],
            "distributed" if segments < 1 => {
                return Err(s.bad_param("segments", format!("at least 1 cell, got {segments}")))
            }
            other => {
                let ends = match s.text("ends") {
                    "c-c" => (End::C, End::C),
                    "c-ir" => (End::C, End::IR),
                    "ir-c" => (End::IR, End::C),
                    _ => (End::IR, End::IR),
                };
                ladder(
                    ends.0,
                    ends.1,
                    if other == "distributed" {
                        segments as usize
                    } else {
                        1
                    },
                )
            }
        };
        let inertia = model == "ircir" || model == "distributed";
        let line = if model == "c" {
            Line {
                friction: Friction::None,
                ..line
            }
        } else {
            line
        };
        ladder_equations(s, &line, &cells, inertia, [pa, pb, qa, qb]);
        Ok(())
    }
}

/// Nodes and branches of a ladder, from port a to port b.
fn ladder_equations<'a>(
    s: &mut Scope<'a>,
    line: &Line<'a>,
    cells: &[Cell],
    inertia: bool,
    ports: [Ex<'a>; 4],
) {
    let [pa, pb, qa, qb] = ports;
    // variables first: p[1..] for nodes, q[1..] for branches, in order from a to b
    let mut vars = Vec::with_capacity(cells.len());
    let (mut nodes, mut branches) = (0, 0);
    for cell in cells {
        vars.push(match cell {
            Cell::Node(_) => {
                nodes += 1;
                s.new_var(&format!("p[{nodes}]"), Dimension::PRESSURE, true)
            }
            Cell::Branch(_) => {
                branches += 1;
                s.new_var(&format!("q[{branches}]"), Dimension::FLOW, inertia)
            }
        });
    }
    let last = cells.len() - 1;
    let mut branch = 0;
    for (k, cell) in cells.iter().enumerate() {
        match *cell {
            Cell::Node(share) => {
                let p = vars[k];
                let inflow = if k == 0 {
                    s.eq(p, pa);
                    qa
                } else {
                    vars[k - 1]
                };
                let outflow = if k == last {
                    s.eq(p, pb);
                    -qb
                } else {
                    vars[k + 1]
                };
                // the fluid's capacitance (pressure-dependent with entrained air) plus the wall's
                let c = super::fluid_capacitance(s, &line.fluid, line.volume * share, p)
                    + line.c_wall * share;
                let dp = s.der(p);
                s.eq(c * dp, inflow - outflow);
            }
            Cell::Branch(share) => {
                branch += 1;
                let q = vars[k];
                let up = if k == 0 {
                    s.eq(q, qa);
                    pa
                } else {
                    vars[k - 1]
                };
                let down = if k == last {
                    s.eq(q, -qb);
                    pb
                } else {
                    vars[k + 1]
                };
                if inertia {
                    let drop = line.drop(s, share, q, None, &branch.to_string());
                    let dq = s.der(q);
                    s.eq(line.i * share * dq + drop, up - down);
                } else if line.friction == Friction::Laminar {
                    // conductance form, so that alias elimination never trades a node's pressure
                    // state for this flow (see UNIT_COEFFICIENT in elements.rs)
                    s.eq(q, (up - down) / (line.r * share));
                } else {
                    let drop = line.drop(s, share, q, None, &branch.to_string());
                    s.eq(drop, up - down);
                }
            }
        }
    }
}

/// The truncated modal admittance line with `n` modes.
fn modal<'a>(
    s: &mut Scope<'a>,
    line: &Line<'a>,
    n: usize,
    ports: [Ex<'a>; 4],
) -> Result<(), ComponentError> {
    let [pa, pb, qa, qb] = ports;
    let pi = std::f64::consts::PI;
    // rigid column
    let q0 = s.new_var("q[0]", Dimension::FLOW, true);
    let g = (line.friction == Friction::Turbulent).then(|| line.turbulence_factor(q0));
    let drop = line.drop(s, 1.0, q0, g, "0");
    let dq0 = s.der(q0);
    s.eq(line.i * dq0 + drop, pa - pb);
    // the port flows are sums over every mode: balanced trees (`Scope::sum`),
    // not left folds, so that the expression is log n deep and each mode's
    // Jacobian entry is a path of log n sums (a left fold of 10⁵ modes made
    // flattening quadratic, issue 18.13)
    let mut flow_a = vec![q0];
    let mut flow_b = vec![-q0];
    for j in 1..=n {
        let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
        let v = s.new_var(&format!("v[{j}]"), Dimension::VOLUME, true);
        let w = s.new_var(&format!("w[{j}]"), Dimension::FLOW, true);
        let dv = s.der(v);
        s.eq(dv, w);
        // I·ω_j² = j²π²/C
        let stiffness = (j * j) as f64 * pi * pi / line.c;
        let drop = line.drop(s, 1.0, w, g, &j.to_string());
        let dw = s.der(w);
        s.eq(line.i * dw + drop + stiffness * v, 2.0 * (pa - sign * pb));
        flow_a.push(w);
        flow_b.push(-sign * w);
    }
    // compliance of the modes left out: q_a += s·(c1·p_a − c2·p_b), q_b += s·(c1·p_b − c2·p_a)
    let (t1, t2) = modal_tails(n);
    let (c1, c2) = (
        line.c * (2.0 * t1 / (pi * pi)),
        line.c * (2.0 * t2 / (pi * pi)),
    );
    let (dpa, dpb) = (s.der(pa), s.der(pb));
    let (flow_a, flow_b) = (s.sum(&flow_a), s.sum(&flow_b));
    s.eq(qa, flow_a + c1 * dpa - c2 * dpb);
    s.eq(qb, flow_b + c1 * dpb - c2 * dpa);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{check_jacobian, Isolated};

    #[test]
    fn ladder_shares_sum_to_one_for_every_layout() {
        for (a, b) in [
            (End::IR, End::IR),
            (End::C, End::C),
            (End::C, End::IR),
            (End::IR, End::C),
        ] {
            for n in [1, 2, 3, 7, 40] {
                let cells = ladder(a, b, n);
                let vol: f64 = cells
                    .iter()
                    .map(|c| if let Cell::Node(x) = c { *x } else { 0.0 })
                    .sum();
                let len: f64 = cells
                    .iter()
                    .map(|c| if let Cell::Branch(x) = c { *x } else { 0.0 })
                    .sum();
                assert!(
                    (vol - 1.0).abs() < 1e-14 && (len - 1.0).abs() < 1e-14,
                    "{a:?}-{b:?} n={n}: {vol} {len}"
                );
                assert_eq!(matches!(cells[0], Cell::Node(_)), a == End::C);
                assert_eq!(matches!(cells[cells.len() - 1], Cell::Node(_)), b == End::C);
            }
        }
        assert_eq!(
            ladder(End::IR, End::IR, 2),
            vec![
                Cell::Branch(0.25),
                Cell::Node(0.5),
                Cell::Branch(0.5),
                Cell::Node(0.5),
                Cell::Branch(0.25)
            ]
        );
    }

    #[test]
    fn kernels_approximate_zielke() {
        for k in 0..=40 {
            let tau = 10f64.powf(-5.0 + k as f64 * (5.0 - 0.7) / 40.0);
            let w = zielke_weighting(tau);
            let schohl: f64 = SCHOHL_1993
                .m
                .iter()
                .zip(SCHOHL_1993.n)
                .map(|(m, n)| m * (-n * tau).exp())
                .sum();
            assert!(
                (schohl / w - 1.0).abs() < 0.055,
                "τ = {tau}: Schohl {schohl} vs Zielke {w}"
            );
            let trikha: f64 = TRIKHA_1975
                .m
                .iter()
                .zip(TRIKHA_1975.n)
                .map(|(m, n)| m * (-n * tau).exp())
                .sum();
            if tau > 1e-4 {
                assert!(
                    (trikha / w - 1.0).abs() < 0.4,
                    "τ = {tau}: Trikha {trikha} vs Zielke {w}"
                );
            }
        }
        // the two branches of Zielke's W meet at τ = 0.02
        assert!((zielke_weighting(0.02) / zielke_weighting(0.020001) - 1.0).abs() < 2e-3);
    }

    #[test]
    fn modal_tails_are_the_missing_series() {
        let (a, b) = modal_tails(0);
        assert!(
            (a - std::f64::consts::PI.powi(2) / 6.0).abs() < 1e-15
                && (b + std::f64::consts::PI.powi(2) / 12.0).abs() < 1e-15
        );
        let (a, b) = modal_tails(3);
        let direct: (f64, f64) = (4..200000u64).fold((0.0, 0.0), |(x, y), j| {
            let jj = (j * j) as f64;
            (x + 1.0 / jj, y + if j % 2 == 0 { 1.0 } else { -1.0 } / jj)
        });
        assert!((a - direct.0).abs() < 1e-5 && (b - direct.1).abs() < 1e-9);
    }

    #[test]
    fn every_model_and_friction_has_exact_derivatives() {
        for model in MODELS {
            for friction in FRICTIONS {
                let texts = [("model", *model), ("friction", *friction), ("ends", "c-ir")];
                let c = Isolated::with_text(
                    &Pipe,
                    &[
                        ("length", 3.0),
                        ("diameter", 3.2e-3),
                        ("segments", 3.0),
                        ("Re_laminar", 1e6),
                        ("Re_turbulent", 5e7),
                    ],
                    &texts,
                )
                .unwrap_or_else(|e| panic!("{model}/{friction}: {e}"));
                check_jacobian(&c);
            }
        }
    }

    #[test]
    fn walls_need_their_parameters() {
        let e = Isolated::with_text(
            &Pipe,
            &[("length", 1.0), ("diameter", 0.01)],
            &[("wall", "elastic")],
        )
        .err()
        .unwrap();
        assert_eq!(e.param, "thickness");
        let e = Isolated::with_text(
            &Pipe,
            &[("length", 1.0), ("diameter", 0.01)],
            &[("wall", "hose")],
        )
        .err()
        .unwrap();
        assert_eq!(e.param, "expansion");
        let e = Isolated::with_text(
            &Pipe,
            &[("length", 1.0), ("diameter", 0.01), ("segments", 0.0)],
            &[],
        )
        .err()
        .unwrap();
        assert_eq!(e.param, "segments");
    }
}
