//! What the archive's `resources/` carries, and the GUID derived from it.
//!
//! * `resources/model.json`: the netlist text, as given to the exporter;
//! * `resources/settings.json`: `{"guid": "{…}", "set": [["name", value], …]}`, the
//!   parameter overrides of the export (`--set`, in SI units), applied after flattening.
//!
//! The GUID is a 128-bit FNV-1a hash of the model text and the overrides, so the same model
//! exported with the same settings has the same GUID, and any change to either changes it.

use std::path::{Path, PathBuf};

use kirchhoff_flatten::Dae;
use kirchhoff_netlist::Model;

use crate::FmuError;

pub const MODEL_FILE: &str = "model.json";
pub const SETTINGS_FILE: &str = "settings.json";

/// FNV-1a, 128 bits (offset basis and prime from the FNV reference).
fn fnv1a128(bytes: &[u8]) -> u128 {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013B;
    bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ u128::from(b)).wrapping_mul(PRIME))
}

/// The GUID of a model text with its overrides, in the registry form `{8-4-4-4-12}`.
pub fn guid(model_text: &str, set: &[(String, f64)]) -> String {
    let mut bytes = model_text.as_bytes().to_vec();
    for (n, v) in set {
        bytes.push(0);
        bytes.extend_from_slice(n.as_bytes());
        bytes.push(b'=');
        bytes.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    let h = format!("{:032x}", fnv1a128(&bytes));
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// The settings file's text.
pub fn settings_json(guid: &str, set: &[(String, f64)]) -> String {
    let set: Vec<serde_json::Value> = set.iter().map(|(n, v)| serde_json::json!([n, v])).collect();
    serde_json::to_string_pretty(&serde_json::json!({ "guid": guid, "set": set }))
        .expect("plain JSON values serialise")
}

/// A model read back from an FMU's resources folder.
pub struct Loaded {
    pub guid: String,
    pub model: Model,
    pub dae: Dae,
}

fn read(dir: &Path, file: &'static str) -> Result<String, FmuError> {
    let path = dir.join(file);
    if !path.is_file() {
        return Err(FmuError::MissingResource {
            dir: dir.to_path_buf(),
            file,
        });
    }
    std::fs::read_to_string(&path).map_err(|source| FmuError::Io { path, source })
}

fn parse_settings(text: &str) -> Result<(String, Vec<(String, f64)>), FmuError> {
    let bad = |message: &str| FmuError::Settings {
        message: message.to_string(),
    };
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| bad(&format!("not JSON: {e}")))?;
    let guid = v["guid"]
        .as_str()
        .ok_or_else(|| bad("expected a string `guid`"))?
        .to_string();
    let mut set = Vec::new();
    for (i, pair) in v["set"]
        .as_array()
        .ok_or_else(|| bad("expected an array `set`"))?
        .iter()
        .enumerate()
    {
        match (pair[0].as_str(), pair[1].as_f64()) {
            (Some(n), Some(x)) => set.push((n.to_string(), x)),
            _ => return Err(bad(&format!("set[{i}]: expected [name, number]"))),
        }
    }
    Ok((guid, set))
}

/// Flatten a model text with overrides (the exporter's and the instance's common path).
pub fn build(text: &str, origin: &Path, set: &[(String, f64)]) -> Result<(Model, Dae), FmuError> {
    let model = kirchhoff_netlist::load_str(text, origin).map_err(kirchhoff_sim::SimError::from)?;
    let mut dae = kirchhoff_flatten::flatten(&model).map_err(kirchhoff_sim::SimError::from)?;
    if !set.is_empty() {
        dae.set_params(set).map_err(kirchhoff_sim::SimError::from)?;
    }
    Ok((model, dae))
}

/// Read and flatten the model of an FMU's resources folder.
pub fn load(dir: &Path) -> Result<Loaded, FmuError> {
    if !dir.is_dir() {
        return Err(FmuError::MissingResource {
            dir: dir.to_path_buf(),
            file: MODEL_FILE,
        });
    }
    let text = read(dir, MODEL_FILE)?;
    let (guid, set) = parse_settings(&read(dir, SETTINGS_FILE)?)?;
    let origin: PathBuf = dir.join(MODEL_FILE);
    let (model, dae) = build(&text, &origin, &set)?;
    Ok(Loaded { guid, model, dae })
}

/// The folder a `file://` URI names (`file:///a/b`, `file:/a/b`, percent-escapes decoded).
pub fn uri_to_path(location: &str) -> Result<PathBuf, FmuError> {
    let bad = || FmuError::ResourceUri {
        location: location.to_string(),
    };
    let rest = location
        .strip_prefix("file://localhost")
        .or_else(|| location.strip_prefix("file://"))
        .or_else(|| location.strip_prefix("file:"))
        .ok_or_else(bad)?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = rest.get(i + 1..i + 3).ok_or_else(bad)?;
            out.push(u8::from_str_radix(hex, 16).map_err(|_| bad())?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out).map_err(|_| bad())?;
    if !s.starts_with('/') {
        return Err(bad());
    }
    Ok(PathBuf::from(s))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The GUID is a function of the model text and the overrides, and changes with either.
    #[test]
    fn issue16_guid_follows_the_model_and_its_overrides() {
        let a = guid("{}", &[]);
        assert_eq!(a, guid("{}", &[]));
        assert_eq!(a.len(), 38);
        assert_ne!(a, guid("{ }", &[]));
        assert_ne!(a, guid("{}", &[("k".into(), 1.0)]));
        assert_ne!(
            guid("{}", &[("k".into(), 1.0)]),
            guid("{}", &[("k".into(), 2.0)])
        );
    }

    /// Importers write the resources folder as file:///path, file:/path or with escapes.
    #[test]
    fn issue16_resource_uris_name_their_folder() {
        for (uri, path) in [
            ("file:///tmp/x/resources", "/tmp/x/resources"),
            ("file:/tmp/x/resources/", "/tmp/x/resources/"),
            ("file:///tmp/a%20b/resources", "/tmp/a b/resources"),
        ] {
            assert_eq!(uri_to_path(uri).unwrap(), PathBuf::from(path));
        }
        assert!(matches!(
            uri_to_path("http://x/resources"),
            Err(FmuError::ResourceUri { .. })
        ));
    }

    /// The settings written by the exporter read back to the same GUID and overrides.
    #[test]
    fn issue16_settings_round_trip() {
        let set = vec![("k".to_string(), 4e4), ("m".to_string(), 0.5)];
        let g = guid("text", &set);
        let (g2, set2) = parse_settings(&settings_json(&g, &set)).unwrap();
        assert_eq!((g2, set2), (g, set));
    }
}
