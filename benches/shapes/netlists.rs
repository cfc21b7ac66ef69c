//! Netlists of the flattening shapes of issue 18.13, generated at any size:
//! shared by `benches/flatten_shapes.rs` (times) and the integration test
//! `issue18_scaling` (work counts and physics), so that both measure the same
//! models.

/// Stiffness of every spring, N/m.
pub const K: f64 = 1000.0;
/// The mass, kg.
pub const M: f64 = 2.0;

fn netlist(comps: &[String], conns: &[String]) -> String {
    format!(
        r#"{{ "format": "kirchhoff/1", "components": {{ {} }}, "connections": [ {} ] }}"#,
        comps.join(", "),
        conns.join(", ")
    )
}

fn spring(i: usize) -> String {
    format!(r#""s{i}": {{ "type": "translational.Spring", "params": {{ "k": {K} }} }}"#)
}

fn ports(n: usize, port: &str) -> String {
    let v: Vec<String> = (0..n).map(|i| format!(r#""s{i}.{port}""#)).collect();
    v.join(", ")
}

/// A wall and a mass displaced by 1 mm.
fn ends() -> Vec<String> {
    vec![
        r#""wall": { "type": "translational.Fixed" }"#.to_string(),
        format!(
            r#""mass": {{ "type": "translational.Mass", "params": {{ "m": {M} }}, "init": {{ "x": 0.001 }} }}"#
        ),
    ]
}

/// One connection of n + 1 ports: a mass on n springs whose other ends are
/// free (they carry no force: the mass is free).
pub fn star(n: usize) -> String {
    let mut comps = ends()[1..].to_vec();
    comps.extend((0..n).map(spring));
    netlist(&comps, &[format!(r#"["mass.a", {}]"#, ports(n, "a"))])
}

/// n springs side by side between a wall and a mass: two connections of
/// n + 1 ports each; one mode at √(n·k/m)/2π.
pub fn parallel(n: usize) -> String {
    let mut comps = ends();
    comps.extend((0..n).map(spring));
    let conns = [
        format!(r#"["wall.flange", {}]"#, ports(n, "a")),
        format!(r#"["mass.a", {}]"#, ports(n, "b")),
    ];
    netlist(&comps, &conns)
}

/// n massless springs in series between a wall and a mass; one mode at
/// √(k/(n·m))/2π.
pub fn series(n: usize) -> String {
    let mut comps = ends();
    comps.extend((0..n).map(spring));
    let mut conns = vec![r#"["wall.flange", "s0.a"]"#.to_string()];
    conns.extend((1..n).map(|i| format!(r#"["s{}.b", "s{i}.a"]"#, i - 1)));
    conns.push(format!(r#"["s{}.b", "mass.a"]"#, n - 1));
    netlist(&comps, &conns)
}

/// A modal line of n modes (1 m, 10 mm bore) from a constant pressure
/// source to a closed 10 cm³ volume: 2n + 2 states.
pub fn modal(n: usize) -> String {
    format!(
        r#"{{ "format": "kirchhoff/1",
  "fluids": {{ "oil": {{ "density": "850 kg/m^3", "bulk_modulus": "1.5 GPa", "viscosity": "10 mPa*s" }} }},
  "components": {{
    "p": {{ "type": "signal.Constant", "params": {{ "k": 1e5 }} }},
    "src": {{ "type": "hydraulic.PressureSource" }},
    "line": {{ "type": "hydraulic.Pipe", "params": {{ "length": 1, "diameter": 0.01, "model": "modal", "segments": {n} }} }},
    "v": {{ "type": "hydraulic.Volume", "params": {{ "V": 1e-5 }} }}
  }},
  "connections": [ ["p.y", "src.p_set"], ["src.port", "line.a"], ["line.b", "v.port"] ] }}"#
    )
}

/// n masses joined by springs, fixed at one end (the reference shape: every
/// connection joins two or three ports).
pub fn chain(n: usize) -> String {
    let mut comps = ends()[..1].to_vec();
    let mut conns = Vec::new();
    for i in 0..n {
        comps.push(spring(i));
        comps.push(format!(
            r#""m{i}": {{ "type": "translational.Mass", "params": {{ "m": {M} }} }}"#
        ));
        let left = if i == 0 {
            "wall.flange".to_string()
        } else {
            format!("m{}.b", i - 1)
        };
        conns.push(format!(r#"["{left}", "s{i}.a"]"#));
        conns.push(format!(r#"["s{i}.b", "m{i}.a"]"#));
    }
    netlist(&comps, &conns)
}
