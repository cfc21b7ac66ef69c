//! hydraulic.Pipe through the real pipeline (netlist → flatten → DAE →
//! Jacobian or transient), against the formulas of docs/theory/lines.md.

use crate::common;

use std::f64::consts::PI;
use std::path::Path;

use kirchhoff::flatten::Dae;
use kirchhoff::sim::{InitialMode, SimOptions, SimResult};
use kirchhoff::solve::Method;
use nalgebra::DMatrix;

// brake fluid in a steel brake tube
const RHO: f64 = 1050.0;
const K: f64 = 1.5e9;
const MU: f64 = 0.01;

fn fluid() -> String {
    format!(
        r#""fluids": {{ "oil": {{ "density": {RHO}, "bulk_modulus": {K}, "viscosity": {MU} }} }}"#
    )
}

fn flatten(json: &str) -> Dae {
    let model = kirchhoff::netlist::load_str(json, Path::new("x.json"))
        .unwrap_or_else(|e| panic!("{e}\n{json}"));
    kirchhoff::flatten::flatten(&model).unwrap_or_else(|e| panic!("{e}\n{json}"))
}

fn simulate(dae: &Dae, t_end: f64, dt: f64, vars: &[&str]) -> SimResult {
    let setup = SimOptions {
        t_end,
        output_interval: dt,
        rtol: 1e-8,
        atol: 1e-10,
        solver: Method::Esdirk34,
        outputs: vars.iter().map(|v| v.to_string()).collect(),
        initial: InitialMode::Given,
    };
    kirchhoff::sim::simulate(dae, &setup).unwrap()
}

/// The DAE's Jacobian dF/dy at (t, y), dense.
fn jacobian(dae: &Dae, t: f64, y: &[f64]) -> DMatrix<f64> {
    let n = dae.size();
    let pattern = dae.jacobian_pattern();
    let mut regs = vec![0.0; dae.scratch_len().max(1)];
    let mut vals = vec![0.0; pattern.len()];
    dae.jacobian(t, y, &dae.p, None, &mut regs, &mut vals);
    let mut j = DMatrix::zeros(n, n);
    for (&(r, c), v) in pattern.iter().zip(vals) {
        j[(r, c)] += v;
    }
    j
}

/// The state matrix of the linearised DAE `y_d' = A y_d + B y_a, 0 = C y_d + D y_a`:
/// the Schur complement `A − B D⁻¹ C`.
fn state_matrix(dae: &Dae, t: f64, y: &[f64]) -> DMatrix<f64> {
    let j = jacobian(dae, t, y);
    let (n, nd) = (dae.size(), dae.n_diff);
    let a = j.view((0, 0), (nd, nd)).into_owned();
    if n == nd {
        return a;
    }
    let b = j.view((0, nd), (nd, n - nd)).into_owned();
    let c = j.view((nd, 0), (n - nd, nd)).into_owned();
    let d = j.view((nd, nd), (n - nd, n - nd)).into_owned();
    let dc = d.lu().solve(&c).expect("the algebraic part is regular");
    a - b * dc
}

/// Parlett–Reinsch balancing: a diagonal similarity (powers of 2) that
/// makes row and column norms comparable, in place.
fn balance(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    let mut converged = false;
    while !converged {
        converged = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 {
                f *= 2.0;
                cc *= 2.0;
                rr /= 2.0;
            }
            while cc >= rr * 2.0 {
                f /= 2.0;
                cc /= 2.0;
                rr *= 2.0;
            }
            if (cc + rr) < 0.95 * s {
                converged = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
    }
}

/// Eigenvalues of the linearised DAE at its start state.
fn eigenvalues(dae: &Dae) -> Vec<nalgebra::Complex<f64>> {
    let mut a = state_matrix(dae, 0.0, &dae.y0());
    balance(&mut a);
    a.complex_eigenvalues().iter().copied().collect()
}

/// Undamped natural frequencies ω > 0 [rad/s], ascending (eigenvalues with
/// |λ| below `floor` count as zero and are dropped).
fn natural_frequencies(dae: &Dae, floor: f64) -> Vec<f64> {
    let mut w: Vec<f64> = eigenvalues(dae)
        .iter()
        .filter(|l| l.im > 0.0 && l.norm() > floor)
        .map(|l| l.norm())
        .collect();
    w.sort_by(|a, b| a.partial_cmp(b).unwrap());
    w
}

/// Values of named variables at (t, y).
fn values(dae: &Dae, t: f64, y: &[f64], names: &[&str]) -> Vec<f64> {
    let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
    let tape = dae
        .output_tape(&names)
        .unwrap_or_else(|n| panic!("no variable {n}"));
    let mut regs = vec![0.0; tape.n_registers().max(dae.scratch_len()).max(1)];
    let mut out = vec![0.0; names.len()];
    tape.eval(t, y, &dae.p, None, &mut regs, &mut out);
    out
}

fn rhs(dae: &Dae, t: f64, y: &[f64]) -> Vec<f64> {
    let mut regs = vec![0.0; dae.scratch_len().max(1)];
    let mut out = vec![0.0; dae.size()];
    dae.rhs(t, y, &dae.p, None, &mut regs, &mut out);
    out
}

/// The particular solution y = y₀ + y₁·t of a linear DAE `M·y' = J·y + b₀ + b₁·t`
/// (inputs ramping in time): `J·y₁ = −b₁`, `J·y₀ = M·y₁ − b₀`.
fn ramp_solution(dae: &Dae) -> (Vec<f64>, Vec<f64>) {
    let n = dae.size();
    if n == 0 {
        return (Vec::new(), Vec::new());
    }
    let zero = vec![0.0; n];
    let j = jacobian(dae, 0.0, &zero);
    let b0 = nalgebra::DVector::from_vec(rhs(dae, 0.0, &zero));
    let b1 = nalgebra::DVector::from_vec(rhs(dae, 1.0, &zero)) - &b0;
    let lu = j.lu();
    let y1 = lu.solve(&(-b1)).expect("regular Jacobian");
    let mut m_y1 = y1.clone();
    for k in dae.n_diff..n {
        m_y1[k] = 0.0;
    }
    let y0 = lu.solve(&(m_y1 - b0)).expect("regular Jacobian");
    (y0.iter().copied().collect(), y1.iter().copied().collect())
}

/// Steady state by Newton's method on F(0, y) = 0 from y = 0.
fn steady_state(dae: &Dae) -> Vec<f64> {
    let mut y = vec![0.0; dae.size()];
    if y.is_empty() {
        return y;
    }
    for _ in 0..60 {
        let f = nalgebra::DVector::from_vec(rhs(dae, 0.0, &y));
        let dy = jacobian(dae, 0.0, &y)
            .lu()
            .solve(&(-f))
            .expect("regular Jacobian");
        for (yi, di) in y.iter_mut().zip(dy.iter()) {
            *yi += di;
        }
        if dy
            .iter()
            .zip(&y)
            .all(|(d, yi)| d.abs() <= 1e-13 * (yi.abs() + 1e-20))
        {
            break;
        }
    }
    y
}

fn area(d: f64) -> f64 {
    PI * d * d / 4.0
}

const LEN: f64 = 3.0;
const D: f64 = 3.2e-3;

/// A netlist: the fluid, the given components (JSON object members) and connections.
fn netlist(components: &str, connections: &str) -> String {
    format!(
        r#"{{ "format": "kirchhoff/1", "name": "line", {}, "components": {{ {components} }}, "connections": [{connections}] }}"#,
        fluid()
    )
}

/// A pipe instance `pipe` with the given extra parameters (JSON members).
fn pipe(params: &str) -> String {
    format!(
        r#""pipe": {{ "type": "hydraulic.Pipe", "params": {{ "length": {LEN}, "diameter": {D}, {params} }} }}"#
    )
}

/// 1/K_eff of the wall variants used below (steel tube, rubber hose).
fn wall(kind: &str) -> (&'static str, f64) {
    match kind {
        "elastic" => (
            r#""wall": "elastic", "E": 2.1e11, "thickness": 0.7e-3"#,
            1.0 / K + D / (2.1e11 * 0.7e-3),
        ),
        "hose" => (
            r#""wall": "hose", "expansion": 1.5e-13"#,
            1.0 / K + 1.5e-13 / area(D),
        ),
        _ => (r#""wall": "rigid""#, 1.0 / K),
    }
}

/// Discrete dispersion relation of the lossless ladder, docs/theory/lines.md §2.1.
fn ladder_omega(c: f64, dx: f64, kappa: f64) -> f64 {
    2.0 * c / dx * (kappa * dx / 2.0).sin()
}

fn cell(ends: &str, n: usize) -> f64 {
    if ends == "c-ir" || ends == "ir-c" {
        LEN / (n as f64 - 0.5)
    } else {
        LEN / n as f64
    }
}

#[test]
fn closed_closed_ladder_modes_follow_the_discrete_dispersion_relation() {
    let c = (K / RHO).sqrt();
    for (ends, n) in [("c-c", 6), ("ir-ir", 6), ("c-ir", 5), ("ir-c", 9)] {
        let json = netlist(
            &pipe(&format!(
                r#""model": "distributed", "segments": {n}, "friction": "none", "ends": "{ends}""#
            )),
            "",
        );
        let w = natural_frequencies(&flatten(&json), 1.0);
        let modes = if ends == "c-c" { n } else { n - 1 };
        assert_eq!(w.len(), modes, "{ends} N={n}: {w:?}");
        for (k, wk) in w.iter().enumerate() {
            let exact = ladder_omega(c, cell(ends, n), (k + 1) as f64 * PI / LEN);
            assert!(
                (wk / exact - 1.0).abs() < 1e-6,
                "{ends} N={n} mode {}: {wk} vs {exact}",
                k + 1
            );
        }
    }
}

/// A closed-end line driven by a pressure source at a: the quarter-wave
/// line. Its modes are the discrete dispersion relation at
/// κ_k = (2k − 1)π/(2L) for every layout and wall, and the first is within
/// 1 % of c/(4L) from N = 4 cells on.
#[test]
fn quarter_wave_modes_follow_the_discrete_dispersion_relation() {
    for wall_kind in ["rigid", "elastic", "hose"] {
        let (wall_params, compressibility) = wall(wall_kind);
        let c = (1.0 / (compressibility * RHO)).sqrt();
        for ends in ["ir-ir", "ir-c", "c-c", "c-ir"] {
            for n in [3, 4, 10, 25] {
                let json = netlist(
                    &format!(
                        r#"{}, "src": {{ "type": "hydraulic.PressureSource", "params": {{ "p": 0 }} }}"#,
                        pipe(&format!(
                            r#""model": "distributed", "segments": {n}, "friction": "none", "ends": "{ends}", {wall_params}"#
                        ))
                    ),
                    r#"["src.port", "pipe.a"]"#,
                );
                let w = natural_frequencies(&flatten(&json), 1.0);
                let free_nodes = if ends == "c-ir" { n - 1 } else { n };
                assert_eq!(
                    w.len(),
                    free_nodes,
                    "{wall_kind} {ends} N={n}: one mode per node free to move: {w:?}"
                );
                let dx = cell(ends, n);
                for (k, wk) in w.iter().enumerate() {
                    let kappa = (2 * k + 1) as f64 * PI / (2.0 * LEN);
                    let exact = ladder_omega(c, dx, kappa);
                    assert!(
                        (wk / exact - 1.0).abs() < 1e-6,
                        "{wall_kind} {ends} N={n} mode {}: {wk} vs {exact}",
                        k + 1
                    );
                }
                let f1 = w[0] / (2.0 * PI);
                let quarter = c / (4.0 * LEN);
                let err = f1 / quarter - 1.0;
                if wall_kind == "rigid" {
                    println!("{ends:>5} N={n:>2}: f1 = {f1:.3} Hz, c/4L = {quarter:.3} Hz, error {:+.3} %", 100.0 * err);
                }
                assert_eq!(
                    err.abs() < 0.01,
                    n >= 4,
                    "{wall_kind} {ends} N={n}: f1 {f1} vs c/4L {quarter}"
                );
            }
        }
    }
}

/// Water hammer: a reservoir feeds a frictionless line carrying q₀; the
/// valve at its end closes in t_c ≪ 2L/c (the flow drawn falls to zero
/// along a half cosine). The valve pressure jumps by ρ·c·Δv and rings with
/// period 4L/c (docs/theory/lines.md §2.2).
#[test]
fn water_hammer_follows_joukowsky_and_rings_at_4l_over_c() {
    let (n, p0, v0) = (100, 20e5, 0.5);
    let q0 = v0 * area(D);
    let (t0, tc) = (1e-3, 0.5e-3);
    let c = (K / RHO).sqrt();
    for ends in ["ir-c", "ir-ir"] {
        // ir-c: N branches and N nodes; ir-ir: one branch more
        let branches = if ends == "ir-ir" { n + 1 } else { n };
        let mut init: Vec<String> = (1..=branches)
            .map(|i| format!(r#""q[{i}]": {q0}"#))
            .collect();
        init.extend((1..=n).map(|i| format!(r#""p[{i}]": {p0}"#)));
        let json = netlist(
            &format!(
                r#""pipe": {{ "type": "hydraulic.Pipe", "params": {{ "length": {LEN}, "diameter": {D}, "model": "distributed",
                       "segments": {n}, "friction": "none", "ends": "{ends}" }}, "init": {{ {} }} }},
                   "tank": {{ "type": "hydraulic.Tank", "params": {{ "p": {p0} }} }},
                   "valve": {{ "type": "hydraulic.FlowSource" }},
                   "closing": {{ "type": "signal.Expression", "params": {{
                       "expr": "=-{q0}*if(t < {t0}, 1, if(t < {t1}, (1 + cos(pi*(t - {t0})/{tc}))/2, 0))" }} }}"#,
                init.join(", "),
                t1 = t0 + tc
            ),
            r#"["tank.port", "pipe.a"], ["pipe.b", "valve.port"], ["closing.y", "valve.q_set"]"#,
        );
        let dae = flatten(&json);
        let period = 4.0 * LEN / c;
        let r = simulate(&dae, t0 + 2.7 * period, 2e-6, &["pipe.p_b", "pipe.q_b"]);
        let (t, p) = (&r.time, r.column("pipe.p_b").unwrap());
        let joukowsky = RHO * c * v0;
        // the plateau: from the end of the closure to just before the relief wave returns
        let plateau: Vec<f64> = t
            .iter()
            .zip(p)
            .filter(|(&ti, _)| ti > t0 + tc + 0.2e-3 && ti < t0 + period / 2.0 - 0.2e-3)
            .map(|(_, &pi)| pi - p0)
            .collect();
        let mean = plateau.iter().sum::<f64>() / plateau.len() as f64;
        // the highest pressure before the relief wave returns
        let peak = t
            .iter()
            .zip(p)
            .filter(|(&ti, _)| ti < t0 + period / 2.0)
            .fold(f64::MIN, |m, (_, &x)| m.max(x))
            - p0;
        // after the closure the valve pressure swings between p0 ± ρcΔv: its crossings of p0
        // (up and down) each recur with the period 4L/c
        let crossings = |up: bool| -> Vec<f64> {
            (1..t.len())
                .filter(|&k| {
                    t[k] > t0 + tc
                        && ((p[k - 1] < p0 && p[k] >= p0) == up)
                        && ((p[k - 1] >= p0 && p[k] < p0) != up)
                })
                .map(|k| t[k - 1] + (p0 - p[k - 1]) / (p[k] - p[k - 1]) * (t[k] - t[k - 1]))
                .collect()
        };
        let (rises, falls) = (crossings(true), crossings(false));
        println!(
            "{ends}: ρcΔv = {:.4} bar, plateau {:.4} bar ({:+.3} %), peak {:.4} bar; crossings of p0 up {rises:?} down {falls:?}, 4L/c = {period:.6} s",
            joukowsky / 1e5,
            mean / 1e5,
            100.0 * (mean / joukowsky - 1.0),
            peak / 1e5
        );
        assert!(
            (mean / joukowsky - 1.0).abs() < 0.03,
            "{ends}: plateau {mean} vs ρcΔv {joukowsky}"
        );
        assert!(
            (peak / joukowsky - 1.0).abs() < 0.03,
            "{ends}: peak {peak} vs ρcΔv {joukowsky}"
        );
        assert!(
            rises.len() >= 2 && falls.len() >= 2,
            "{ends}: crossings up {rises:?} down {falls:?}"
        );
        for w in rises.windows(2).chain(falls.windows(2)) {
            let err = (w[1] - w[0]) / period - 1.0;
            println!(
                "{ends}: period {:.6} s ({:+.3} %)",
                w[1] - w[0],
                100.0 * err
            );
            assert!(
                err.abs() < 0.02,
                "{ends}: period {} vs 4L/c {period}",
                w[1] - w[0]
            );
        }
    }
}

/// The totals C = A·L/K + C_wall, I = ρL/A and R = 128μL/(πD⁴) seen at the
/// ports, for every ladder model and layout, several N, and the modal line
/// (docs/theory/lines.md §2.3).
#[test]
fn totals_are_exact_under_segmentation() {
    let (wall_params, compressibility) = wall("elastic");
    let a = area(D);
    let c_total = a * LEN * compressibility;
    let i_total = RHO * LEN / a;
    let r_total = 128.0 * MU * LEN / (PI * D.powi(4));
    let k = 1e5; // Pa/s and m³/s²
    let mut cases: Vec<(String, &str)> = Vec::new();
    for ends in ["ir-ir", "c-c", "c-ir", "ir-c"] {
        for n in [1, 2, 5, 17] {
            cases.push((
                format!(r#""model": "distributed", "segments": {n}, "ends": "{ends}""#),
                "ladder",
            ));
        }
        cases.push((format!(r#""model": "rcr", "ends": "{ends}""#), "no inertia"));
        cases.push((format!(r#""model": "ircir", "ends": "{ends}""#), "ladder"));
    }
    cases.push((r#""model": "c""#.into(), "c"));
    for n in [0, 1, 4, 12] {
        cases.push((format!(r#""model": "modal", "segments": {n}"#), "modal"));
    }
    for (params, kind) in &cases {
        // capacitance: pressure ramp k·t at a, b closed: q_a = k·C
        let ramp = r#""src": { "type": "hydraulic.PressureSource" }, "ramp": { "type": "signal.Expression", "params": { "expr": "=1e5*t" } }"#;
        let json = netlist(
            &format!("{}, {ramp}", pipe(&format!("{params}, {wall_params}"))),
            r#"["src.port", "pipe.a"], ["ramp.y", "src.p_set"]"#,
        );
        let dae = flatten(&json);
        let (y0, y1) = ramp_solution(&dae);
        let y: Vec<f64> = y0.iter().zip(&y1).map(|(a, b)| a + 0.5 * b).collect();
        let qa = values(&dae, 0.5, &y, &["pipe.q_a"])[0];
        assert!(
            (qa / (k * c_total) - 1.0).abs() < 1e-9,
            "{params}: capacitance {} vs {c_total}",
            qa / k
        );

        // resistance: Δp across, steady flow Δp/R (laminar and fdf with both kernels)
        if *kind != "c" {
            for friction in [
                r#""friction": "laminar""#,
                r#""friction": "fdf""#,
                r#""friction": "fdf", "fdf_kernel": "trikha""#,
            ] {
                let json = netlist(
                    &format!(
                        r#"{}, "hi": {{ "type": "hydraulic.Tank", "params": {{ "p": 1e6 }} }}, "lo": {{ "type": "hydraulic.Tank" }}"#,
                        pipe(&format!("{params}, {friction}, {wall_params}"))
                    ),
                    r#"["hi.port", "pipe.a"], ["pipe.b", "lo.port"]"#,
                );
                let dae = flatten(&json);
                let y = steady_state(&dae);
                let q = values(&dae, 0.0, &y, &["pipe.q_a", "pipe.q_b"]);
                assert!(
                    (q[0] * r_total / 1e6 - 1.0).abs() < 1e-9,
                    "{params} {friction}: steady resistance {} vs {r_total}",
                    1e6 / q[0]
                );
                assert!(
                    (q[0] + q[1]).abs() < 1e-12 * q[0].abs(),
                    "{params} {friction}: continuity {q:?}"
                );
            }
        }

        // inertance: flow ramp k·t into a, b at zero pressure, no friction: p_a = k·I
        if *kind == "ladder" || *kind == "modal" {
            let ramp = r#""src": { "type": "hydraulic.FlowSource" }, "ramp": { "type": "signal.Expression", "params": { "expr": "=1e-5*t" } }, "tank": { "type": "hydraulic.Tank" }"#;
            let json = netlist(
                &format!(
                    "{}, {ramp}",
                    pipe(&format!(r#"{params}, "friction": "none", {wall_params}"#))
                ),
                r#"["src.port", "pipe.a"], ["ramp.y", "src.q_set"], ["pipe.b", "tank.port"]"#,
            );
            let dae = flatten(&json);
            let (y0, y1) = ramp_solution(&dae);
            let y: Vec<f64> = y0.iter().zip(&y1).map(|(a, b)| a + 0.5 * b).collect();
            let pa = values(&dae, 0.5, &y, &["pipe.p_a"])[0];
            assert!(
                (pa / (1e-5 * i_total) - 1.0).abs() < 1e-9,
                "{params}: inertance {} vs {i_total}",
                pa / 1e-5
            );
        }
    }
}

/// Between two pressure-held ends the modal line's poles are exactly its
/// modes: ω_j = jπc/L lossless, λ = −R/(2I) ± i·√(ω_j² − (R/2I)²) with
/// laminar friction (docs/theory/lines.md §4), for any number of modes.
#[test]
fn modal_line_between_held_pressures_has_the_exact_modes() {
    let c = (K / RHO).sqrt();
    let damping = 128.0 * MU * LEN / (PI * D.powi(4)) / (2.0 * RHO * LEN / area(D));
    for friction in ["none", "laminar"] {
        for n in [1, 3, 8] {
            let json = netlist(
                &format!(
                    r#"{}, "hi": {{ "type": "hydraulic.Tank" }}, "lo": {{ "type": "hydraulic.Tank" }}"#,
                    pipe(&format!(
                        r#""model": "modal", "segments": {n}, "friction": "{friction}""#
                    ))
                ),
                r#"["hi.port", "pipe.a"], ["pipe.b", "lo.port"]"#,
            );
            let mut l: Vec<_> = eigenvalues(&flatten(&json))
                .into_iter()
                .filter(|l| l.im > 0.0)
                .collect();
            l.sort_by(|a, b| a.im.partial_cmp(&b.im).unwrap());
            assert_eq!(l.len(), n, "{friction} n={n}: {l:?}");
            let sigma = if friction == "none" { 0.0 } else { damping };
            for (j, lj) in l.iter().enumerate() {
                let w = (j + 1) as f64 * PI * c / LEN;
                let exact = nalgebra::Complex::new(-sigma, (w * w - sigma * sigma).sqrt());
                assert!(
                    (lj - exact).norm() < 1e-9 * w,
                    "{friction} n={n} mode {}: {lj} vs {exact}",
                    j + 1
                );
            }
        }
    }
}

/// Quasi-steady turbulent friction: the steady flow between two reservoirs
/// follows Darcy–Weisbach with f = 64/Re (laminar), Blasius
/// f = 0.3164·Re^(−1/4) (turbulent) and the documented smoothstep between.
#[test]
fn turbulent_friction_follows_darcy_weisbach_with_blasius() {
    let (rho, mu) = (1000.0, 1e-3);
    let a = area(D);
    let law = |q: f64| -> f64 {
        let re = 4.0 * rho * q / (PI * D * mu);
        let g_blasius = 0.3164 * re.max(2000.0).powf(0.75) / 64.0;
        let s = ((re - 2000.0) / 2000.0).clamp(0.0, 1.0);
        let g = 1.0 + s * s * (3.0 - 2.0 * s) * (g_blasius - 1.0);
        128.0 * mu * LEN / (PI * D.powi(4)) * q * g
    };
    for (re_target, expect_blasius) in [
        (1000.0, false),
        (3000.0, false),
        (10000.0, true),
        (50000.0, true),
    ] {
        let q_target = re_target * PI * D * mu / (4.0 * rho);
        let dp = law(q_target);
        for model in [
            r#""model": "distributed", "segments": 4"#,
            r#""model": "rcr""#,
            r#""model": "modal", "segments": 2"#,
        ] {
            let json = format!(
                r#"{{ "format": "kirchhoff/1", "name": "turb", "fluids": {{ "water": {{ "density": {rho}, "bulk_modulus": 2.2e9, "viscosity": {mu} }} }},
                   "components": {{ {}, "hi": {{ "type": "hydraulic.Tank", "params": {{ "p": {dp} }} }}, "lo": {{ "type": "hydraulic.Tank" }} }},
                   "connections": [["hi.port", "pipe.a"], ["pipe.b", "lo.port"]] }}"#,
                pipe(&format!(r#"{model}, "friction": "turbulent""#))
            );
            let dae = flatten(&json);
            let q = values(&dae, 0.0, &steady_state(&dae), &["pipe.q_a"])[0];
            assert!(
                (q / q_target - 1.0).abs() < 1e-9,
                "{model} Re {re_target}: q {q} vs {q_target}"
            );
            if expect_blasius {
                let v = q / a;
                let f = 0.3164 * (rho * v * D / mu).powf(-0.25);
                let darcy = f * LEN / D * rho * v * v / 2.0;
                assert!(
                    (dp / darcy - 1.0).abs() < 1e-9,
                    "Re {re_target}: {dp} vs Blasius {darcy}"
                );
            }
        }
    }
}

/// The example brake-line circuits (Liette 2009, Table 1, plus `c` and
/// `modal`) all settle at p_max; the models with fluid inertia overshoot
/// (the fluid column on the caliper compliance, ≈ 19 Hz), those without do
/// not; and, as the thesis found, IR-C-IR with frequency-dependent friction
/// follows the most complex model (20 cells with fdf) closely, as does the
/// modal line with fdf.
#[test]
fn brake_line_examples_agree_where_the_thesis_says() {
    let p_max = 100e5;
    let run = |name: &str| -> (Vec<f64>, f64, f64) {
        let path = common::workspace_path(&format!("models/hydraulic/brake_line_{name}.json"));
        let start = std::time::Instant::now();
        let r = common::simulate_file(&path, None, None, Some(&["caliper.p"]))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let cpu = start.elapsed().as_secs_f64();
        let p = r.column("caliper.p").unwrap().to_vec();
        let peak = p.iter().fold(f64::MIN, |m, &x| m.max(x));
        (p, peak, cpu)
    };
    let (reference, ref_peak, ref_cpu) = run("distributed_fdf");
    println!(
        "distributed_fdf: peak {:.2} bar, {ref_cpu:.3} s",
        ref_peak / 1e5
    );
    for (name, inertia, agrees) in [
        ("c", false, None),
        ("rcr", false, None),
        ("ircir", true, None),
        ("ircir_fdf", true, Some(0.01)),
        ("distributed", true, None),
        ("modal", true, Some(1e-3)),
    ] {
        let (p, peak, cpu) = run(name);
        assert_eq!(p.len(), reference.len(), "{name}: same output grid");
        let dev = p
            .iter()
            .zip(&reference)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / p_max;
        println!("{name:>15}: peak {:.2} bar, final {:.3} bar, max |p − p_ref|/p_max {dev:.2e}, {cpu:.3} s", peak / 1e5, p[p.len() - 1] / 1e5);
        assert!(
            (p[p.len() - 1] / p_max - 1.0).abs() < 0.01,
            "{name}: settles at p_max"
        );
        if inertia {
            assert!(
                peak > 1.3 * p_max,
                "{name}: the fluid column overshoots ({peak})"
            );
        } else {
            assert!(
                peak < 1.001 * p_max,
                "{name}: no overshoot without fluid inertia ({peak})"
            );
        }
        if let Some(tol) = agrees {
            assert!(dev < tol, "{name}: {dev} from the most complex model");
        }
    }
}

/// Lines in series merge their end elements: two IR-C-IR lines meet
/// inertance to inertance (the two half inertances share one flow), two C-C
/// ladders capacitance to capacitance, a Volume sits straight on a `c` line.
/// Each circuit has the modes of the one longer line (or node) it equals.
#[test]
fn lines_in_series_equal_the_longer_line() {
    let source = r#""src": { "type": "hydraulic.PressureSource", "params": { "p": 0 } }"#;
    let line = |name: &str, len: f64, params: &str| {
        format!(
            r#""{name}": {{ "type": "hydraulic.Pipe", "params": {{ "length": {len}, "diameter": {D}, {params} }} }}"#
        )
    };
    let freqs = |json: String| natural_frequencies(&flatten(&json), 1.0);
    let same = |a: &[f64], b: &[f64], what: &str| {
        assert_eq!(a.len(), b.len(), "{what}: {a:?} vs {b:?}");
        for (x, y) in a.iter().zip(b) {
            assert!((x / y - 1.0).abs() < 1e-9, "{what}: {a:?} vs {b:?}");
        }
    };
    for (one, parts) in [
        (
            r#""model": "distributed", "segments": 2, "friction": "none""#,
            r#""model": "ircir", "friction": "none""#,
        ),
        (
            r#""model": "distributed", "segments": 6, "ends": "c-c", "friction": "none""#,
            r#""model": "distributed", "segments": 3, "ends": "c-c", "friction": "none""#,
        ),
    ] {
        let long = freqs(netlist(
            &format!("{source}, {}", line("l", 2.0 * LEN, one)),
            r#"["src.port", "l.a"]"#,
        ));
        let series = freqs(netlist(
            &format!(
                "{source}, {}, {}",
                line("l1", LEN, parts),
                line("l2", LEN, parts)
            ),
            r#"["src.port", "l1.a"], ["l1.b", "l2.a"]"#,
        ));
        same(&series, &long, parts);
    }
    // a Volume on a `c` line is one node of the summed capacitance: with an
    // inertance-free rcr feed the pole is real, −1/(R·C_sum)
    let json = netlist(
        &format!(
            r#"{source}, {}, {}, "vol": {{ "type": "hydraulic.Volume", "params": {{ "V": 5e-6 }} }}"#,
            line(
                "feed",
                LEN,
                r#""model": "rcr", "friction": "laminar", "ends": "ir-c""#
            ),
            line("c", LEN, r#""model": "c""#)
        ),
        r#"["src.port", "feed.a"], ["feed.b", "c.a"], ["c.b", "vol.port"]"#,
    );
    let l = eigenvalues(&flatten(&json));
    let c_line = area(D) * LEN / K;
    let r = 128.0 * MU * LEN / (PI * D.powi(4));
    let exact = -1.0 / (r * (2.0 * c_line + 5e-6 / K));
    assert_eq!(l.len(), 1, "{l:?}");
    assert!(
        (l[0].re / exact - 1.0).abs() < 1e-9 && l[0].im == 0.0,
        "{l:?} vs {exact}"
    );
}

/// Modified Bessel functions I0(z), I1(z) of a complex argument (power series).
fn bessel_i01(z: nalgebra::Complex<f64>) -> (nalgebra::Complex<f64>, nalgebra::Complex<f64>) {
    let q = z * z / 4.0;
    let (mut t0, mut t1) = (nalgebra::Complex::new(1.0, 0.0), z / 2.0);
    let (mut i0, mut i1) = (t0, t1);
    for m in 1..400 {
        let m = m as f64;
        t0 *= q / (m * m);
        t1 *= q / (m * (m + 1.0));
        i0 += t0;
        i1 += t1;
        if t0.norm() < 1e-17 * i0.norm() && t1.norm() < 1e-17 * i1.norm() {
            break;
        }
    }
    (i0, i1)
}

/// |p_b/p_a| of a line closed at b, exact laminar dissipative model
/// (Zielke; D'Souza & Oldenburger): series impedance per length
/// Z = (ρs/A)/(1 − 2·I1(κ)/(κ·I0(κ))), κ = r·√(s/ν), shunt admittance A·s/K,
/// p_b/p_a = 1/cosh(Γ·L), Γ = √(Z·Y).
fn exact_blocked_line(w: f64, c: f64) -> f64 {
    let s = nalgebra::Complex::new(0.0, w);
    let (r, nu, a) = (D / 2.0, MU / RHO, area(D));
    let kappa = (s / nu).sqrt() * r;
    let (i0, i1) = bessel_i01(kappa);
    let z = s * (RHO / a) / (1.0 - 2.0 * i1 / (kappa * i0));
    let y = s * a / (RHO * c * c);
    let gamma = (z * y).sqrt();
    1.0 / (gamma * LEN).cosh().norm()
}

/// The linearised DAE `M·y' = J·y + B·u`, output `p_b = C·y`, with the
/// input u the source pressure `src.p`.
struct Descriptor {
    j: DMatrix<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    n_diff: usize,
}

impl Descriptor {
    fn new(dae: &Dae) -> Self {
        let n = dae.size();
        let y = vec![0.0; n];
        let k = dae.params.by_name["src.p"] as usize;
        let mut p = dae.p.clone();
        let mut regs = vec![0.0; dae.scratch_len().max(1)];
        let (mut f0, mut f1) = (vec![0.0; n], vec![0.0; n]);
        dae.rhs(0.0, &y, &p, None, &mut regs, &mut f0);
        p[k] += 1.0;
        dae.rhs(0.0, &y, &p, None, &mut regs, &mut f1);
        let names = vec!["pipe.p_b".to_string()];
        let tape = dae.output_tape(&names).unwrap();
        let mut regs = vec![0.0; tape.n_registers().max(1)];
        let mut out = [0.0];
        let c = (0..n)
            .map(|i| {
                let mut e = y.clone();
                e[i] = 1.0;
                tape.eval(0.0, &e, &dae.p, None, &mut regs, &mut out);
                out[0]
            })
            .collect();
        Self {
            j: jacobian(dae, 0.0, &y),
            b: f1.iter().zip(&f0).map(|(a, b)| a - b).collect(),
            c,
            n_diff: dae.n_diff,
        }
    }

    /// |p_b/p_a|(ω) = |C·(iωM − J)⁻¹·B|.
    fn gain(&self, w: f64) -> f64 {
        use nalgebra::Complex;
        let n = self.b.len();
        let mut m = self.j.map(|x| Complex::new(-x, 0.0));
        for r in 0..self.n_diff {
            m[(r, r)] += Complex::new(0.0, w);
        }
        let b = nalgebra::DVector::from_iterator(n, self.b.iter().map(|&x| Complex::new(x, 0.0)));
        let x = m.lu().solve(&b).expect("regular");
        x.iter()
            .zip(&self.c)
            .map(|(xi, ci)| xi * *ci)
            .sum::<Complex<f64>>()
            .norm()
    }
}

/// The largest |H| near ω0 (golden-section search on ±15 %), and where.
fn peak(h: &dyn Fn(f64) -> f64, w0: f64) -> (f64, f64) {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (0.85 * w0, 1.15 * w0);
    for _ in 0..30 {
        let (x1, x2) = (b - g * (b - a), a + g * (b - a));
        if h(x1) > h(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let w = (a + b) / 2.0;
    (w, h(w))
}

/// A blocked brake line driven by a pressure source: the resonance peaks of
/// `distributed` + `fdf` (Schohl's kernel) match the exact laminar
/// dissipative line (Bessel-function form) within 5 % in height at the
/// first three quarter-wave resonances; laminar friction alone does not.
#[test]
fn fdf_frequency_response_matches_the_exact_dissipative_line() {
    let c = (K / RHO).sqrt();
    let mut report = Vec::new();
    for friction in ["fdf", "laminar"] {
        let json = netlist(
            &format!(
                r#"{}, "src": {{ "type": "hydraulic.PressureSource", "params": {{ "p": 0 }} }}"#,
                pipe(&format!(
                    r#""model": "distributed", "segments": 32, "friction": "{friction}""#
                ))
            ),
            r#"["src.port", "pipe.a"]"#,
        );
        let line = Descriptor::new(&flatten(&json));
        // laminar friction alone: the first peak suffices to show it far off
        let peaks = if friction == "fdf" { 3 } else { 1 };
        for k in 1..=peaks {
            let w0 = (2 * k - 1) as f64 * PI * c / (2.0 * LEN);
            let (w_exact, h_exact) = peak(&|w| exact_blocked_line(w, c), w0);
            let (w_dae, h_dae) = peak(&|w| line.gain(w), w0);
            report.push(format!(
                "{friction} peak {k}: exact {:.2} Hz |H| {h_exact:.3}, model {:.2} Hz |H| {h_dae:.3} ({:+.2} %)",
                w_exact / (2.0 * PI),
                w_dae / (2.0 * PI),
                100.0 * (h_dae / h_exact - 1.0)
            ));
            let agrees =
                (h_dae / h_exact - 1.0).abs() < 0.05 && (w_dae / w_exact - 1.0).abs() < 0.01;
            assert_eq!(agrees, friction == "fdf", "{}", report.last().unwrap());
        }
    }
    println!("{}", report.join("\n"));
}
