//! Issue 18, items 13 (flattening scaling) and 10 (stack depth).
//!
//! Scaling is asserted without timing: the pool's node count and its count of
//! nodes entered by substitutions and derivatives (`Pool::rebuilt`) are the
//! same on every machine, and a pass that is quadratic in a connection's
//! degree or a line's number of modes makes them grow with n per port,
//! where a linear one keeps them flat. Each shape is also checked against
//! its analytic natural frequency, so that a fast but wrong flattening fails.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use kirchhoff::flatten::{flatten, Dae};
use kirchhoff::netlist::{load_file, load_str, NetlistError, MAX_FILE_DEPTH};

use crate::common::brake::modes_of;

// shared with benches/flatten_shapes.rs, which also times the chain shape
#[allow(dead_code)]
#[path = "../../benches/shapes/netlists.rs"]
mod shapes;
use shapes::{modal, parallel, series, star, K, M};

fn flat(json: &str) -> Dae {
    let m = load_str(json, Path::new("generated.json")).expect("the generated netlist loads");
    flatten(&m).expect("the generated netlist flattens")
}

/// The one mode of a mass on a spring of stiffness `k`, in Hz.
fn single_mode_hz(dae: &Dae) -> f64 {
    let modes = modes_of(dae);
    assert_eq!(modes.len(), 1, "a mass on springs has one mode: {modes:?}");
    modes[0].freq_hz
}

fn per(dae: &Dae, n: usize) -> (f64, f64) {
    (
        dae.pool.len() as f64 / n as f64,
        dae.pool.rebuilt() as f64 / n as f64,
    )
}

/// Springs in parallel add their stiffnesses: f = √(n·k/m)/2π. Each of the
/// two connections joins n + 1 ports; before the fix every spring's
/// elimination rebuilt and re-registered the whole connection sum (5000
/// ports: > 60 s and 1.9 GB), so the nodes per spring grew with n.
#[test]
fn issue18_13_connections_of_many_ports_flatten_in_linear_work() {
    let (small, large) = (40, 4000);
    let a = flat(&parallel(small));
    let b = flat(&parallel(large));
    for (dae, n) in [(&a, small), (&b, large)] {
        let f = single_mode_hz(dae);
        let exact = (n as f64 * K / M).sqrt() / (2.0 * PI);
        assert!(
            (f - exact).abs() < 1e-9 * exact,
            "{n} springs in parallel: {f} Hz, expected {exact} Hz"
        );
    }
    let (pa, ra) = per(&a, small);
    let (pb, rb) = per(&b, large);
    assert!(
        pb < 1.5 * pa && rb < 1.5 * ra + 10.0,
        "nodes per spring {pa:.1} → {pb:.1}, rebuilt per spring {ra:.1} → {rb:.1} from {small} to {large} springs"
    );
    // one connection of n + 1 ports (springs with free far ends carry no
    // force: the mass is free, its two states all that is left)
    let a = flat(&star(small));
    let b = flat(&star(large));
    assert_eq!((a.states.len(), b.states.len()), (2, 2));
    let (pa, ra) = per(&a, small);
    let (pb, rb) = per(&b, large);
    assert!(
        pb < 1.5 * pa && rb < 1.5 * ra + 10.0,
        "nodes per port {pa:.1} → {pb:.1}, rebuilt per port {ra:.1} → {rb:.1} from {small} to {large} ports"
    );
}

/// Massless springs in series: 1/k_eff = n/k, f = √(k/(n·m))/2π. The chain
/// of aliases f₁ = f₂ = … = fₙ was rewritten in full at every step.
#[test]
fn issue18_13_a_massless_series_of_springs_has_the_series_stiffness() {
    for n in [16, 256] {
        let dae = flat(&series(n));
        let f = single_mode_hz(&dae);
        let exact = (K / (n as f64 * M)).sqrt() / (2.0 * PI);
        assert!(
            (f - exact).abs() < 1e-9 * exact,
            "{n} springs in series: {f} Hz, expected {exact} Hz"
        );
    }
}

/// A modal line has a rigid column and two states per mode; its port flows
/// are sums over every mode. The Jacobian entry of each mode differentiated
/// the whole sum (a left fold whose 64-bit leaf summaries are full), n² in
/// all: 30 000 modes took over a minute.
#[test]
fn issue18_13_a_modal_line_flattens_in_linear_work_in_its_modes() {
    let (small, large) = (40, 4000);
    let a = flat(&modal(small));
    let b = flat(&modal(large));
    assert_eq!(
        b.states.len() - a.states.len(),
        2 * (large - small),
        "two states per mode"
    );
    let (pa, ra) = per(&a, small);
    let (pb, rb) = per(&b, large);
    assert!(
        pb < 1.5 * pa && rb < 1.5 * ra,
        "nodes per mode {pa:.1} → {pb:.1}, rebuilt per mode {ra:.1} → {rb:.1} from {small} to {large} modes"
    );
}

/// A modal line of 10⁵ modes (its documented limit) flattens: the
/// substitutions and derivatives are iterative, where the recursive ones
/// overflowed the stack on the sums over all modes.
#[test]
fn issue18_10_a_modal_line_at_its_limit_flattens_on_a_small_stack() {
    let n = 100_000;
    // a spawned thread has 2 MiB of stack, a quarter of the main thread's
    let dae = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || flat(&modal(n)))
        .expect("a thread")
        .join()
        .expect("flattening 10⁵ modes does not overflow a 2 MiB stack");
    assert_eq!(
        dae.states.len(),
        2 * n + 2,
        "rigid column, two states per mode, volume"
    );
}

fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "kirchhoff-issue18-scaling-{test}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `base0.json` a mass on a spring, `base{i}.json` extends `base{i-1}.json`
/// (each level overrides the mass parameter); returns the outermost file.
fn extends_chain(dir: &Path, levels: usize) -> PathBuf {
    let base = series(1)
        .replacen(
            r#"{ "format": "kirchhoff/1","#,
            &format!(r#"{{ "format": "kirchhoff/1", "parameters": {{ "m_mass": {M} }},"#),
            1,
        )
        .replace(&format!(r#""m": {M}"#), r#""m": "=m_mass""#);
    assert!(
        base.contains("=m_mass") && base.contains(r#""m_mass": 2"#),
        "{base}"
    );
    std::fs::write(dir.join("base0.json"), base).unwrap();
    for i in 1..=levels {
        let text = format!(
            r#"{{ "format": "kirchhoff/1", "extends": "base{}.json", "parameters": {{ "m_mass": {} }} }}"#,
            i - 1,
            M + i as f64
        );
        std::fs::write(dir.join(format!("base{i}.json")), text).unwrap();
    }
    dir.join(format!("base{levels}.json"))
}

/// `sub0.json` a spring as a super-component with ports a and b,
/// `sub{i}.json` wraps `sub{i-1}.json`; the model hangs the mass on the
/// outermost.
fn super_chain(dir: &Path, levels: usize) -> PathBuf {
    let sub = |inner: &str| {
        format!(
            r#"{{ "format": "kirchhoff/1", "ports": {{ "a": "x.a", "b": "x.b" }}, "components": {{ "x": {{ "type": "{inner}" }} }} }}"#
        )
    };
    let leaf = format!(
        r#"{{ "format": "kirchhoff/1", "ports": {{ "a": "x.a", "b": "x.b" }}, "components": {{ "x": {{ "type": "translational.Spring", "params": {{ "k": {K} }} }} }} }}"#
    );
    std::fs::write(dir.join("sub0.json"), leaf).unwrap();
    for i in 1..=levels {
        std::fs::write(
            dir.join(format!("sub{i}.json")),
            sub(&format!("sub{}.json", i - 1)),
        )
        .unwrap();
    }
    // one spring in series, that spring being the nest of super-components
    let model = series(1).replace(
        r#""type": "translational.Spring", "params": { "k": 1000 }"#,
        &format!(r#""type": "sub{levels}.json""#),
    );
    assert!(model.contains("sub"), "the spring is replaced: {model}");
    let file = dir.join("model.json");
    std::fs::write(&file, model).unwrap();
    file
}

/// Load on a 2 MiB thread (a spawned thread's stack), as the Python package
/// and the sweeps do.
fn load_small_stack(file: PathBuf) -> Result<kirchhoff::netlist::Model, NetlistError> {
    std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || load_file(&file))
        .expect("a thread")
        .join()
        .expect("loading does not overflow the stack")
}

/// Files nest up to [`MAX_FILE_DEPTH`] deep; one more is refused with an
/// error naming where and the limit, not a stack overflow (an `extends`
/// chain of 5000 files, 2000 nested super-components aborted the process).
/// Inside the limit the model is the one the files describe: the outermost
/// mass wins, and a spring wrapped in 63 super-components is still k.
#[test]
fn issue18_10_file_nesting_is_bounded_with_a_clear_error() {
    let dir = scratch("nesting");
    // the model file itself is level 1
    let deepest = MAX_FILE_DEPTH - 1;

    let ok = load_small_stack(extends_chain(&dir, deepest)).expect("63 extends levels load");
    let dae = flatten(&ok).unwrap();
    let m = M + deepest as f64;
    let exact = (K / m).sqrt() / (2.0 * PI);
    let f = single_mode_hz(&dae);
    assert!(
        (f - exact).abs() < 1e-9 * exact,
        "{f} Hz, expected {exact} Hz (m = {m} kg)"
    );

    for levels in [deepest + 1, 5000] {
        let err = load_small_stack(extends_chain(&dir, levels)).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(
                err,
                NetlistError::FilesTooDeep {
                    limit: MAX_FILE_DEPTH,
                    ..
                }
            ) && msg.contains(&format!(
                "extends: files nest more than {MAX_FILE_DEPTH} deep"
            )) && msg.contains(&format!(
                "outermost: `{}`",
                dir.join(format!("base{levels}.json")).display()
            )),
            "{levels} extends levels: {msg}"
        );
    }

    let ok =
        load_small_stack(super_chain(&dir, deepest - 1)).expect("62 nested super-components load");
    let f = single_mode_hz(&flatten(&ok).unwrap());
    let exact = (K / M).sqrt() / (2.0 * PI);
    assert!(
        (f - exact).abs() < 1e-9 * exact,
        "{f} Hz, expected {exact} Hz"
    );
    let err = load_small_stack(super_chain(&dir, 2000)).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, NetlistError::FilesTooDeep { .. }) && msg.contains(".type: "),
        "2000 nested super-components: {msg}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
