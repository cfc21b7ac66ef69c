//! docs/components/ is generated from the library (`kirchhoff library
//! --markdown docs/components`). This test regenerates every page in memory
//! and fails when the committed pages differ, or a page is missing or extra,
//! so the reference can never drift from the components it describes.

use std::collections::BTreeMap;
use std::path::Path;

use kirchhoff::components::{docs, registry};

const STALE: &str =
    "docs/components is stale: run `cargo run -- library --markdown docs/components`";

/// File name → text, exactly as `kirchhoff library --markdown` writes them,
/// and the components whose page could not be generated (with the panic message).
fn expected_pages() -> (BTreeMap<String, String>, Vec<String>) {
    let mut pages = BTreeMap::new();
    let mut panicked = Vec::new();
    pages.insert("README.md".to_string(), docs::index());
    // a panicking page is reported with the others, not as a backtrace each
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for c in registry() {
        let name = c.spec().type_name;
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| docs::page(*c))) {
            Ok(text) => {
                assert!(
                    pages.insert(format!("{name}.md"), text).is_none(),
                    "two components write `{name}.md`"
                );
            }
            Err(payload) => {
                let msg = payload
                    .downcast_ref::<String>()
                    .map(String::as_str)
                    .or_else(|| payload.downcast_ref::<&str>().copied())
                    .unwrap_or("(no message)");
                panicked.push(format!("{name}: {msg}"));
            }
        }
    }
    std::panic::set_hook(hook);
    (pages, panicked)
}

#[test]
fn component_reference_pages_are_up_to_date() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/components");
    let (expected, panicked) = expected_pages();
    assert!(
        panicked.is_empty(),
        "docs::page panics (so `kirchhoff library --markdown` does too) for:\n  {}",
        panicked.join("\n  ")
    );

    let mut problems = Vec::new();
    let mut on_disk = BTreeMap::new();
    match std::fs::read_dir(&dir) {
        Err(e) => problems.push(format!("cannot read {}: {e}", dir.display())),
        Ok(entries) => {
            for entry in entries {
                let entry = entry.expect("readable directory entry");
                let name = entry.file_name().to_string_lossy().into_owned();
                match std::fs::read_to_string(entry.path()) {
                    Ok(text) => {
                        on_disk.insert(name, text);
                    }
                    Err(e) => problems.push(format!("{name}: cannot be read as text: {e}")),
                }
            }
        }
    }

    for (name, text) in &expected {
        match on_disk.get(name) {
            None => problems.push(format!("{name}: missing")),
            Some(disk) if disk != text => {
                let line = disk
                    .lines()
                    .zip(text.lines())
                    .position(|(a, b)| a != b)
                    .map_or_else(
                        || disk.lines().count().min(text.lines().count()) + 1,
                        |i| i + 1,
                    );
                problems.push(format!(
                    "{name}: differs from the library (first at line {line})"
                ));
            }
            Some(_) => {}
        }
    }
    for name in on_disk.keys() {
        if !expected.contains_key(name) {
            problems.push(format!("{name}: extra (no component writes it)"));
        }
    }

    assert!(problems.is_empty(), "{STALE}\n  {}", problems.join("\n  "));
}
