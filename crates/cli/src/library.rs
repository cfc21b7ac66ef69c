//! `kirchhoff library`: the component types (built in, and the definitions
//! of the files given with `--with`), as a list, one reference page, JSON,
//! or the markdown pages.

use std::path::{Path, PathBuf};

use indexmap::IndexMap;
use kirchhoff_components::{docs, Library};
use kirchhoff_netlist::Definition;
use kirchhoff_sim::component_json;

use crate::CliError;

/// The definitions of `--with` files: a definition file gives its own
/// (and its bases'), a netlist those it uses.
fn user_definitions(files: &[PathBuf]) -> Result<IndexMap<String, Definition>, CliError> {
    let mut out = IndexMap::new();
    for f in files {
        let text = std::fs::read_to_string(f).map_err(|e| CliError::Io {
            path: f.display().to_string(),
            message: e.to_string(),
        })?;
        let is_definition = serde_json::from_str::<serde_json::Value>(&text)
            .is_ok_and(|v| v.get("component").is_some());
        let defs = if is_definition {
            // a netlist naming the file loads it with its bases
            let dir = f.parent().unwrap_or(Path::new("."));
            let name = f.file_name().map(|n| n.to_string_lossy().into_owned());
            let wrapper = serde_json::json!({"format": "kirchhoff/1", "library": [name]});
            kirchhoff_netlist::load_str(&wrapper.to_string(), &dir.join("(library).json"))?
                .definitions
        } else {
            kirchhoff_netlist::load_file(f)?.definitions
        };
        out.extend(defs);
    }
    Ok(out)
}

pub fn command(
    type_name: Option<String>,
    json: bool,
    markdown: Option<PathBuf>,
    with: &[PathBuf],
) -> Result<(), CliError> {
    let lib = Library::with_definitions(&user_definitions(with)?)
        .map_err(kirchhoff_flatten::FlattenError::from)?;
    let all = lib.components();
    if let Some(dir) = markdown {
        std::fs::create_dir_all(&dir).map_err(|e| CliError::Io {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
        let write = |name: String, text: String| {
            let p = dir.join(name);
            crate::output::write_file(&p, text)
        };
        write("README.md".into(), docs::index())?;
        for c in &all {
            write(format!("{}.md", c.spec().type_name), docs::page(*c))?;
        }
        return Ok(());
    }
    match type_name {
        Some(t) => {
            let c = lib.lookup(&t).ok_or_else(|| CliError::Flag {
                flag: "TYPE".into(),
                message: format!("no component type `{t}` (see `kirchhoff library`)"),
            })?;
            if json {
                let v = component_json(c, &lib);
                crate::output::outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default())?;
            } else {
                crate::output::out!("{}", docs::page(c))?;
            }
        }
        None if json => {
            let v = kirchhoff_sim::library_json(&lib);
            crate::output::outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default())?;
        }
        None => {
            for c in &all {
                let s = c.spec();
                let from = match c.definition() {
                    Some(d) if lib.is_user(s.type_name) => format!("  [{}]", d.path),
                    _ => String::new(),
                };
                crate::output::outln!("{:34} {}{from}", s.type_name, s.summary)?;
            }
        }
    }
    Ok(())
}
