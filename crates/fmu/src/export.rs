//! Writing the FMU archive: `modelDescription.xml`, the shared library under
//! `binaries/linux64/`, the model under `resources/`.

use std::io::Write;
use std::path::{Path, PathBuf};

use kirchhoff_netlist::NetlistError;
use kirchhoff_sim::{resolve_overrides, ParamValue, SimRequest};
use zip::write::SimpleFileOptions;

use crate::bundle::{self, MODEL_FILE, SETTINGS_FILE};
use crate::description::{model_description, Header};
use crate::variables::Exposed;
use crate::FmuError;

/// Which interfaces the FMU offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FmuKind {
    ModelExchange,
    CoSimulation,
    #[default]
    Both,
}

impl FmuKind {
    pub fn model_exchange(self) -> bool {
        self != FmuKind::CoSimulation
    }
    pub fn co_simulation(self) -> bool {
        self != FmuKind::ModelExchange
    }
}

/// What to export.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportOptions {
    /// FMI version: 2 (3 is refused with [`FmuError::UnsupportedVersion`] for now).
    pub fmi: u8,
    pub kind: FmuKind,
    /// Parameter overrides, as `--set` takes them; they become the FMU's start values.
    pub set: Vec<(String, ParamValue)>,
    /// The shared library to put in the archive (see [`default_library`]).
    pub library: PathBuf,
}

/// What was exported.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportReport {
    pub identifier: String,
    pub guid: String,
    pub parameters: usize,
    pub variables: usize,
    pub states: usize,
    pub event_indicators: usize,
}

/// The file name of the FMU library cargo builds (`cargo build --release -p kirchhoff-fmu`).
pub const LIBRARY_FILE: &str = "libkirchhoff_fmu.so";

/// Where the exporter looks for the shared library: `KIRCHHOFF_FMU_LIB` when set, else
/// `libkirchhoff_fmu.so` beside the running executable, else in the `release` folder beside
/// the executable's folder (a debug `kirchhoff` binary of the same checkout).
pub fn default_library() -> PathBuf {
    if let Some(p) = std::env::var_os("KIRCHHOFF_FMU_LIB") {
        return PathBuf::from(p);
    }
    let exe_dir = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
        .unwrap_or_default();
    let beside = exe_dir.join(LIBRARY_FILE);
    if beside.is_file() {
        return beside;
    }
    let release = exe_dir.join("../release").join(LIBRARY_FILE);
    if release.is_file() {
        return release;
    }
    beside
}

/// A C identifier from the model's name (the standard requires one for the library's name).
fn identifier(name: &str) -> String {
    let mut id: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert(0, '_');
    }
    id
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> FmuError + '_ {
    move |source| FmuError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Export the netlist at `model_path` as an FMU at `out`.
pub fn export_fmu(
    model_path: &Path,
    out: &Path,
    opts: &ExportOptions,
) -> Result<ExportReport, FmuError> {
    if opts.fmi != 2 {
        return Err(FmuError::UnsupportedVersion { version: opts.fmi });
    }
    let text = std::fs::read_to_string(model_path).map_err(|source| {
        FmuError::from(kirchhoff_sim::SimError::Netlist(NetlistError::Io {
            file: model_path.to_path_buf(),
            source,
        }))
    })?;
    let (model, dae) = bundle::build(&text, model_path, &[])?;
    // the FMU carries this one file: a model that reads others cannot load inside it
    let alone = Path::new("/nonexistent/kirchhoff-fmu").join(MODEL_FILE);
    if let Err(e) = kirchhoff_netlist::load_str(&text, &alone) {
        return Err(FmuError::ExternalFile {
            message: e.to_string(),
        });
    }
    let set = resolve_overrides(&dae, &opts.set)?;
    let (model, dae) = if set.is_empty() {
        (model, dae)
    } else {
        bundle::build(&text, model_path, &set)?
    };
    let exposed = Exposed::of(&model, &dae);
    let guid = bundle::guid(&text, &set);
    let id = identifier(&model.name);
    let run = SimRequest::default().resolve(&model, &dae).ok();
    let header = Header {
        model_name: &model.name,
        description: model.description.as_deref(),
        identifier: &id,
        guid: &guid,
        kind: opts.kind,
        event_indicators: dae.relations.len(),
        stop_time: run.as_ref().map(|r| r.t_end),
        step_size: run.as_ref().map(|r| r.output_interval),
        tolerance: run.as_ref().map_or(1e-6, |r| r.rtol),
    };
    let xml = model_description(&header, &exposed, &dae.y0()[..dae.n_diff]);
    if !opts.library.is_file() {
        return Err(FmuError::LibraryNotFound {
            path: opts.library.clone(),
        });
    }
    let lib = std::fs::read(&opts.library).map_err(io(&opts.library))?;
    let file = std::fs::File::create(out).map_err(io(out))?;
    let zerr = |source| FmuError::Zip {
        path: out.to_path_buf(),
        source,
    };
    let settings = bundle::settings_json(&guid, &set);
    let mut zip = zip::ZipWriter::new(file);
    let deflate = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let entries: [(String, &[u8]); 4] = [
        ("modelDescription.xml".into(), xml.as_bytes()),
        (format!("binaries/linux64/{id}.so"), &lib),
        (format!("resources/{MODEL_FILE}"), text.as_bytes()),
        (format!("resources/{SETTINGS_FILE}"), settings.as_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name, deflate).map_err(zerr)?;
        zip.write_all(bytes).map_err(io(out))?;
    }
    zip.finish().map_err(zerr)?;
    Ok(ExportReport {
        identifier: id,
        guid,
        parameters: exposed.params.len(),
        variables: exposed.vars.len(),
        states: dae.n_diff,
        event_indicators: dae.relations.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The library's name is a C identifier whatever the model is called.
    #[test]
    fn issue16_identifier_is_a_c_name() {
        assert_eq!(identifier("brake_line_rcr"), "brake_line_rcr");
        assert_eq!(identifier("2dof model-a"), "_2dof_model_a");
    }
}
