//! Loading: files → raw netlists → `extends` merged → super-components
//! expanded → values parsed and names checked → [`Model`].

use std::collections::HashMap;
use std::fs;
use std::path::{Component, Path, PathBuf};
use std::rc::Rc;

use indexmap::IndexMap;

use crate::definition::{Definition, RawDefinition};
use crate::error::NetlistError;
use crate::expr::{is_identifier, is_reserved_name, parse_expr, DimOrAny};
use crate::model::{
    check_dim, infer_param_dims, locate, Connection, Experiment, Fluid, Initial, Instance, Located,
    Model, PortRef, Value,
};
use crate::raw::{parse_raw_labeled, RawComponent, RawFluid, RawInitial, RawNetlist, RawValue};
use crate::units::{looks_numeric, parse_quantity, split_quantity, Dimension};

/// Load a netlist file.
pub fn load_file(path: &Path) -> Result<Model, NetlistError> {
    let text = fs::read_to_string(path).map_err(|source| NetlistError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    load_str(&text, path)
}

/// Load a netlist from text. `origin` is the file it came from: it names
/// the file in messages, and relative paths (`extends`, super-component
/// types) resolve against its parent directory.
pub fn load_str(json: &str, origin: &Path) -> Result<Model, NetlistError> {
    let mut l = Loader::default();
    l.stack.push((file_key(origin), origin.to_path_buf()));
    let doc = l.doc(json, origin, "")?;
    let mut model = l.build(doc)?;
    model.sources = std::iter::once(origin.to_path_buf())
        .chain(l.read)
        .collect();
    Ok(model)
}

// ------------------------------------------------------------ file naming

/// Lexically normalised path (`a/./b/../c` → `a/c`).
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                let last_is_normal =
                    matches!(out.components().next_back(), Some(Component::Normal(_)));
                if last_is_normal {
                    out.pop();
                } else {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// Identity of a file for cycle detection and caching.
fn file_key(p: &Path) -> PathBuf {
    fs::canonicalize(p).unwrap_or_else(|_| normalize(p))
}

fn resolve_rel(dir: &Path, rel: &str) -> PathBuf {
    normalize(&dir.join(rel))
}

/// Whether a component `type` names a netlist file.
pub fn is_netlist_type(type_name: &str) -> bool {
    type_name.ends_with(".json") || type_name.contains('/') || type_name.contains('\\')
}

/// Closest candidate by edit distance (at most 2, or a case-only
/// difference), for "did you mean" hints.
pub(crate) fn closest<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a String>,
) -> Option<String> {
    let mut best: Option<(usize, &String)> = None;
    for c in candidates {
        let d = if c.eq_ignore_ascii_case(name) {
            0
        } else {
            edit_distance(name, c)
        };
        if d <= 2 && d < name.chars().count() && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c.clone())
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

// ---------------------------------------------------------- merged documents

/// Where an entry was written: the file label for paths and the directory
/// its relative paths resolve against.
struct FileCtx {
    label: String,
    dir: PathBuf,
}

struct Item<T> {
    v: T,
    /// located JSON path (`file: components.x`)
    path: String,
    ctx: Rc<FileCtx>,
}

/// A netlist with its `extends` chain merged, before expansion.
struct Doc {
    file: PathBuf,
    name: Option<String>,
    description: Option<String>,
    parameters: IndexMap<String, Item<RawValue>>,
    fluids: IndexMap<String, Item<RawFluid>>,
    components: IndexMap<String, Item<RawComponent>>,
    connections: Vec<(String, Vec<(String, String)>)>,
    outputs: Option<Vec<(String, String)>>,
    initial: Option<(RawInitial, String)>,
    t_end: Option<(RawValue, String)>,
    output_interval: Option<(RawValue, String)>,
    rtol: Option<(f64, String)>,
    atol: Option<(f64, String)>,
    solver: Option<(String, String)>,
    ports: Option<IndexMap<String, (String, String)>>,
    p_atm: Option<(RawValue, String)>,
    /// `library` files: (relative path, JSON path of the entry, directory it resolves against).
    library: Vec<(String, String, PathBuf)>,
    /// Inline `definitions`: (raw, JSON path, directory its `extends` resolves against).
    definitions: IndexMap<String, (RawDefinition, String, PathBuf)>,
}

impl Doc {
    fn empty(file: &Path) -> Self {
        Doc {
            file: file.to_path_buf(),
            name: None,
            description: None,
            parameters: IndexMap::new(),
            fluids: IndexMap::new(),
            components: IndexMap::new(),
            connections: Vec::new(),
            outputs: None,
            initial: None,
            t_end: None,
            output_interval: None,
            rtol: None,
            atol: None,
            solver: None,
            ports: None,
            p_atm: None,
            library: Vec::new(),
            definitions: IndexMap::new(),
        }
    }
}

/// The instance part of a raw port or variable reference (`spring.a` → `spring`).
fn ref_instance(r: &str) -> &str {
    r.split('.').next().unwrap_or(r)
}

// ---------------------------------------------------------------- loader

#[derive(Default)]
struct Loader {
    /// Files being loaded (identity, as named), outermost first.
    stack: Vec<(PathBuf, PathBuf)>,
    /// Super-component models already built, by file identity.
    cache: HashMap<PathBuf, Rc<Model>>,
    /// Definition files already read (with their `extends` files), by file identity.
    def_cache: HashMap<PathBuf, Rc<Vec<Definition>>>,
    /// Every file read besides the model's own, as named, in the order first read.
    read: Vec<PathBuf>,
}

/// Which instances are super-components, and their ports in flat terms.
type SuperPorts = HashMap<String, IndexMap<String, PortRef>>;

/// How deep files may nest: an `extends` base, a super-component or a
/// definition file inside the file that names it counts one level. Loading
/// recurses once per level, so without a bound a generated chain of a few
/// thousand files overflowed the stack (issue 18.10); 64 is far beyond a
/// hand-written model (a few levels) and inside the 2 MiB stack of a
/// spawned thread in a debug build (tested).
pub const MAX_FILE_DEPTH: usize = 64;

impl Loader {
    /// Read a file named at `path` (`extends` or `components.x.type`),
    /// checking for cycles. Returns its text, label and identity.
    fn open(&mut self, file: &Path, path: &str) -> Result<(String, PathBuf), NetlistError> {
        let key = file_key(file);
        if self.stack.iter().any(|(k, _)| *k == key) {
            let start = self.stack.iter().position(|(k, _)| *k == key).unwrap_or(0);
            let mut chain: Vec<PathBuf> =
                self.stack[start..].iter().map(|(_, f)| f.clone()).collect();
            chain.push(file.to_path_buf());
            return Err(NetlistError::FileCycle {
                path: path.to_string(),
                chain,
            });
        }
        if self.stack.len() >= MAX_FILE_DEPTH {
            return Err(NetlistError::FilesTooDeep {
                path: path.to_string(),
                file: file.to_path_buf(),
                outermost: self.stack[0].1.clone(),
                limit: MAX_FILE_DEPTH,
            });
        }
        let text = fs::read_to_string(file).map_err(|source| NetlistError::MissingFile {
            path: path.to_string(),
            file: file.to_path_buf(),
            source,
        })?;
        if !self.read.iter().any(|f| file_key(f) == key) {
            self.read.push(file.to_path_buf());
        }
        Ok((text, key))
    }

    /// Parse one file and merge it onto its `extends` base.
    fn doc(&mut self, json: &str, file: &Path, label: &str) -> Result<Doc, NetlistError> {
        let raw = parse_raw_labeled(json, file, label)?;
        let ctx = Rc::new(FileCtx {
            label: label.to_string(),
            dir: file.parent().map(Path::to_path_buf).unwrap_or_default(),
        });
        let mut doc = match &raw.extends {
            Some(rel) => {
                let target = resolve_rel(&ctx.dir, rel);
                let at = locate(label, "extends");
                let (text, key) = self.open(&target, &at)?;
                self.stack.push((key, target.clone()));
                let base_label = target.display().to_string();
                let base = self.doc(&text, &target, &base_label);
                self.stack.pop();
                let mut base = base?;
                base.file = file.to_path_buf();
                base
            }
            None => Doc::empty(file),
        };
        merge(&mut doc, raw, &ctx)?;
        Ok(doc)
    }

    /// The inline `definitions` and `library` files of a document, into the model.
    fn definitions(&mut self, doc: &Doc, m: &mut Model) -> Result<(), NetlistError> {
        for (k, (raw, path, dir)) in &doc.definitions {
            if let Some(t) = &raw.type_name {
                if t != k {
                    return Err(NetlistError::InvalidValue {
                        path: format!("{path}.type"),
                        found: format!("`{t}`"),
                        expected: "the definition's key (or no `type`)",
                    });
                }
            }
            let d = crate::definition::resolve(raw, k, path)?;
            let d = self.extends_file(d, dir, m)?;
            register(m, d)?;
        }
        for (rel, path, dir) in &doc.library {
            let file = resolve_rel(dir, rel);
            if self.definition_type(&file, path, m)?.is_none() {
                return Err(NetlistError::InvalidValue {
                    path: path.clone(),
                    found: format!("the netlist `{rel}`"),
                    expected: "a component definition file (with a `component` key)",
                });
            }
        }
        Ok(())
    }

    /// If `file` is a definition file, register it (and the definition files
    /// it extends) and give its type name; `None` for a netlist file.
    fn definition_type(
        &mut self,
        file: &Path,
        at: &str,
        m: &mut Model,
    ) -> Result<Option<String>, NetlistError> {
        let key = file_key(file);
        if let Some(defs) = self.def_cache.get(&key).cloned() {
            for d in defs.iter() {
                register(m, d.clone())?;
            }
            return Ok(defs.last().map(|d| d.type_name.clone()));
        }
        let (text, key) = self.open(file, at)?;
        let node = crate::raw::parse_node(&text, file)?;
        if !crate::definition::is_definition(&node) {
            return Ok(None);
        }
        self.stack.push((key.clone(), file.to_path_buf()));
        let label = file.display().to_string();
        let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut sub = empty_model(String::new());
        let r = crate::definition::definition_file(&node, &label)
            .and_then(|d| self.extends_file(d, &dir, &mut sub));
        self.stack.pop();
        let d = r?;
        let name = d.type_name.clone();
        register(&mut sub, d)?;
        let defs: Vec<Definition> = sub.definitions.into_values().collect();
        for d in &defs {
            register(m, d.clone())?;
        }
        self.def_cache.insert(key, Rc::new(defs));
        Ok(Some(name))
    }

    /// A definition whose `extends` names a file: load that file and refer to its type by name.
    fn extends_file(
        &mut self,
        mut d: Definition,
        dir: &Path,
        m: &mut Model,
    ) -> Result<Definition, NetlistError> {
        if let Some(ext) = &mut d.extends {
            if is_netlist_type(&ext.value) {
                let file = resolve_rel(dir, &ext.value);
                match self.definition_type(&file, &ext.path, m)? {
                    Some(t) => ext.value = t,
                    None => {
                        return Err(NetlistError::InvalidValue {
                            path: ext.path.clone(),
                            found: format!("the netlist `{}`", ext.value),
                            expected: "a component definition file (with a `component` key)",
                        })
                    }
                }
            }
        }
        Ok(d)
    }

    /// Load a super-component file (cached).
    fn super_model(&mut self, file: &Path, at: &str) -> Result<Rc<Model>, NetlistError> {
        let key = file_key(file);
        if let Some(m) = self.cache.get(&key) {
            return Ok(m.clone());
        }
        let (text, key) = self.open(file, at)?;
        self.stack.push((key.clone(), file.to_path_buf()));
        let label = file.display().to_string();
        let r = self.doc(&text, file, &label).and_then(|d| self.build(d));
        self.stack.pop();
        let m = Rc::new(r?);
        self.cache.insert(key, m.clone());
        Ok(m)
    }

    /// Expand, convert and check a merged document.
    fn build(&mut self, doc: Doc) -> Result<Model, NetlistError> {
        let name = doc.name.clone().unwrap_or_else(|| {
            doc.file
                .file_stem()
                .map_or_else(|| "model".to_string(), |s| s.to_string_lossy().into_owned())
        });
        let mut m = Model {
            description: doc.description.clone(),
            ..empty_model(name)
        };
        self.definitions(&doc, &mut m)?;

        for (name, item) in &doc.parameters {
            if !is_identifier(name) {
                return Err(NetlistError::InvalidName {
                    path: item.path.clone(),
                    what: "parameter",
                    name: name.clone(),
                    rule: "use a letter or `_` first, then letters, digits and `_`",
                });
            }
            if name == "t" || is_reserved_name(name) {
                return Err(NetlistError::ReservedName {
                    path: item.path.clone(),
                    name: name.clone(),
                });
            }
            let v = scalar(convert(&item.v, &item.path)?, &item.path)?;
            m.parameters
                .insert(name.clone(), Located::new(v, item.path.clone()));
        }

        for (name, item) in &doc.fluids {
            let f = convert_fluid(&item.v, &item.path)?;
            m.fluids
                .insert(name.clone(), Located::new(f, item.path.clone()));
        }

        let mut supers: SuperPorts = HashMap::new();
        // (flat parameter, override location, expected dimension)
        let mut override_dims: Vec<(String, Dimension)> = Vec::new();
        for (name, item) in &doc.components {
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(NetlistError::InvalidName {
                    path: item.path.clone(),
                    what: "instance",
                    name: name.clone(),
                    rule: "use letters, digits and `_`",
                });
            }
            let c = &item.v;
            let def_type = if is_netlist_type(&c.type_name) {
                let file = resolve_rel(&item.ctx.dir, &c.type_name);
                self.definition_type(&file, &format!("{}.type", item.path), &mut m)?
            } else {
                None
            };
            if def_type.is_none() && is_netlist_type(&c.type_name) {
                self.expand_super(name, item, &mut m, &mut supers, &mut override_dims)?;
            } else {
                let type_name = def_type.unwrap_or_else(|| c.type_name.clone());
                let mut params = IndexMap::new();
                for (k, v) in c.params.iter() {
                    let p = format!("{}.params.{k}", item.path);
                    params.insert(k.clone(), Located::new(convert(v, &p)?, p));
                }
                let mut init = IndexMap::new();
                for (k, v) in c.init.iter() {
                    let p = format!("{}.init.{k}", item.path);
                    init.insert(k.clone(), Located::new(convert(v, &p)?, p));
                }
                m.components.insert(
                    name.clone(),
                    Instance {
                        name: name.clone(),
                        type_name: Located::new(type_name, format!("{}.type", item.path)),
                        params,
                        init,
                        path: item.path.clone(),
                    },
                );
            }
        }

        for (cpath, ports) in &doc.connections {
            if ports.len() < 2 {
                return Err(NetlistError::ShortConnection {
                    path: cpath.clone(),
                    count: ports.len(),
                });
            }
            let mut refs = Vec::with_capacity(ports.len());
            for (s, p) in ports {
                refs.push(resolve_port(s, p, &m, &supers)?);
            }
            m.connections.push(Connection {
                ports: refs,
                path: cpath.clone(),
            });
        }

        if let Some(ports) = &doc.ports {
            for (outer, (s, p)) in ports {
                if outer.is_empty() || !outer.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                {
                    return Err(NetlistError::InvalidName {
                        path: p.clone(),
                        what: "port",
                        name: outer.clone(),
                        rule: "use letters, digits and `_`",
                    });
                }
                let r = resolve_port(s, p, &m, &supers)?;
                m.ports.insert(outer.clone(), r);
            }
        }

        m.outputs = doc.outputs.as_ref().map(|o| {
            o.iter()
                .map(|(s, p)| Located::new(s.clone(), p.clone()))
                .collect()
        });
        if let Some((i, p)) = &doc.initial {
            m.initial = Located::new(
                match i {
                    RawInitial::Given => Initial::Given,
                    RawInitial::Equilibrium => Initial::Equilibrium,
                },
                p.clone(),
            );
        }
        let value =
            |o: &Option<(RawValue, String)>| -> Result<Option<Located<Value>>, NetlistError> {
                o.as_ref()
                    .map(|(v, p)| Ok(Located::new(scalar(convert(v, p)?, p)?, p.clone())))
                    .transpose()
            };
        let positive = |o: &Option<(f64, String)>| -> Result<Option<Located<f64>>, NetlistError> {
            o.as_ref()
                .map(|(v, p)| {
                    if v.is_finite() && *v > 0.0 {
                        Ok(Located::new(*v, p.clone()))
                    } else {
                        Err(NetlistError::InvalidValue {
                            path: p.clone(),
                            found: v.to_string(),
                            expected: "a positive number",
                        })
                    }
                })
                .transpose()
        };
        m.experiment = Experiment {
            t_end: value(&doc.t_end)?,
            output_interval: value(&doc.output_interval)?,
            rtol: positive(&doc.rtol)?,
            atol: positive(&doc.atol)?,
            solver: doc
                .solver
                .as_ref()
                .map(|(s, p)| Located::new(s.clone(), p.clone())),
        };
        m.p_atm = value(&doc.p_atm)?;

        check_names(&m)?;
        check_cycles(&m)?;

        let dims = infer_param_dims(&m)?;
        let mut lookup = |n: &str| Some(dims.get(n).copied().unwrap_or(DimOrAny::Any));
        for (name, d) in &override_dims {
            check_dim(&m.parameters[name], *d, &mut lookup)?;
        }
        for f in m.fluids.values() {
            check_dim(&f.value.density, Dimension::DENSITY, &mut lookup)?;
            check_dim(&f.value.bulk_modulus, Dimension::PRESSURE, &mut lookup)?;
            check_dim(&f.value.viscosity, Dimension::VISCOSITY, &mut lookup)?;
        }
        if let Some(p) = &m.p_atm {
            check_dim(p, Dimension::PRESSURE, &mut lookup)?;
        }
        for t in [&m.experiment.t_end, &m.experiment.output_interval]
            .into_iter()
            .flatten()
        {
            check_dim(t, Dimension::TIME, &mut lookup)?;
        }
        Ok(m)
    }

    fn expand_super(
        &mut self,
        outer: &str,
        item: &Item<RawComponent>,
        m: &mut Model,
        supers: &mut SuperPorts,
        override_dims: &mut Vec<(String, Dimension)>,
    ) -> Result<(), NetlistError> {
        let type_at = format!("{}.type", item.path);
        let file = resolve_rel(&item.ctx.dir, &item.v.type_name);
        let inner = self.super_model(&file, &type_at)?;
        if inner.ports.is_empty() {
            return Err(NetlistError::NoPorts {
                path: type_at,
                file,
            });
        }
        for d in inner.definitions.values() {
            register(m, d.clone())?;
        }
        let prefix = |n: &str| format!("{outer}.{n}");
        let mut rename = |n: &str| (n != "t").then(|| prefix(n));
        let renamed = |v: &Located<Value>, rename: &mut dyn FnMut(&str) -> Option<String>| {
            let mut v = v.clone();
            v.value.rename_idents(rename);
            v
        };

        for (p, v) in &inner.parameters {
            m.parameters.insert(prefix(p), renamed(v, &mut rename));
        }
        let inner_dims = infer_param_dims(&inner)?;
        for (p, raw) in item.v.params.iter() {
            let at = format!("{}.params.{p}", item.path);
            if !inner.parameters.contains_key(p) {
                return Err(NetlistError::UnknownSuperParam {
                    path: at,
                    name: p.clone(),
                    file,
                    known: inner.parameters.keys().cloned().collect(),
                });
            }
            let v = scalar(convert(raw, &at)?, &at)?;
            m.parameters.insert(prefix(p), Located::new(v, at));
            if let Some(DimOrAny::Dim(d)) = inner_dims.get(p) {
                override_dims.push((prefix(p), *d));
            }
        }

        for (name, f) in &inner.fluids {
            let mut f = f.clone();
            let fl = &mut f.value;
            for v in [&mut fl.density, &mut fl.bulk_modulus, &mut fl.viscosity]
                .into_iter()
                .chain(fl.extra.values_mut())
            {
                v.value.rename_idents(&mut rename);
            }
            match m.fluids.get(name) {
                Some(existing) => {
                    if !same_fluid(&existing.value, &f.value) {
                        return Err(NetlistError::FluidClash {
                            path: f.path,
                            name: name.clone(),
                            other: existing.path.clone(),
                        });
                    }
                }
                None => {
                    m.fluids.insert(name.clone(), f);
                }
            }
        }

        for (n, inst) in &inner.components {
            let mut inst = inst.clone();
            inst.name = prefix(n);
            for v in inst.params.values_mut().chain(inst.init.values_mut()) {
                v.value.rename_idents(&mut rename);
            }
            m.components.insert(inst.name.clone(), inst);
        }

        for (k, raw) in item.v.init.iter() {
            let at = format!("{}.init.{k}", item.path);
            let target = k
                .rsplit_once('.')
                .map(|(i, var)| (prefix(i), var))
                .filter(|(i, _)| m.components.contains_key(i));
            let Some((inst, var)) = target else {
                let inst_part = k.rsplit_once('.').map_or(k.as_str(), |(i, _)| i);
                return Err(NetlistError::UnknownInstance {
                    path: at,
                    instance: prefix(inst_part),
                    reference: k.clone(),
                    suggestion: None,
                });
            };
            let v = convert(raw, &at)?;
            if let Some(c) = m.components.get_mut(&inst) {
                c.init.insert(var.to_string(), Located::new(v, at));
            }
        }

        for c in &inner.connections {
            let mut c = c.clone();
            for p in &mut c.ports {
                p.instance = prefix(&p.instance);
            }
            m.connections.push(c);
        }

        let ports = inner
            .ports
            .iter()
            .map(|(k, p)| {
                let mut p = p.clone();
                p.instance = prefix(&p.instance);
                (k.clone(), p)
            })
            .collect();
        supers.insert(outer.to_string(), ports);
        Ok(())
    }
}

fn close(x: f64, y: f64) -> bool {
    (x - y).abs() <= 1e-12 * x.abs().max(y.abs())
}

/// Values equal in meaning: numbers and quantities by SI value (to 1e-12, and
/// dimension when both have one), lists element by element.
fn same_value(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Quantity { si: x, dim: d, .. }, Value::Quantity { si: y, dim: e, .. }) => {
            close(*x, *y) && d == e
        }
        (Value::Number(x), Value::Quantity { si: y, .. })
        | (Value::Quantity { si: x, .. }, Value::Number(y))
        | (Value::Number(x), Value::Number(y)) => close(*x, *y),
        (Value::List(x), Value::List(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same_value(p, q))
        }
        _ => a == b,
    }
}

fn same_fluid(a: &Fluid, b: &Fluid) -> bool {
    same_value(&a.density.value, &b.density.value)
        && same_value(&a.bulk_modulus.value, &b.bulk_modulus.value)
        && same_value(&a.viscosity.value, &b.viscosity.value)
        && a.extra.len() == b.extra.len()
        && a.extra.iter().all(|(k, v)| {
            b.extra
                .get(k)
                .is_some_and(|w| same_value(&w.value, &v.value))
        })
}

/// Merge one file's raw netlist onto `doc` (its base, or empty).
fn merge(doc: &mut Doc, raw: RawNetlist, ctx: &Rc<FileCtx>) -> Result<(), NetlistError> {
    let at = |p: &str| locate(&ctx.label, p);
    let item = |v, p: String| Item {
        v,
        path: p,
        ctx: ctx.clone(),
    };
    if raw.name.is_some() {
        doc.name = raw.name;
    }
    if raw.description.is_some() {
        doc.description = raw.description;
    }
    for (i, name) in raw.remove.iter().enumerate() {
        if doc.components.shift_remove(name).is_none() {
            return Err(NetlistError::RemoveUnknown {
                path: at(&format!("remove[{i}]")),
                name: name.clone(),
            });
        }
        for (_, ports) in &mut doc.connections {
            ports.retain(|(r, _)| ref_instance(r) != name);
        }
        doc.connections.retain(|(_, ports)| ports.len() >= 2);
        if let Some(o) = &mut doc.outputs {
            o.retain(|(r, _)| ref_instance(r) != name);
        }
    }
    for (k, v) in raw.parameters.0 {
        let p = at(&format!("parameters.{k}"));
        doc.parameters.insert(k, item(v, p));
    }
    for (k, v) in raw.fluids.0 {
        let p = at(&format!("fluids.{k}"));
        doc.fluids.insert(
            k,
            Item {
                v,
                path: p,
                ctx: ctx.clone(),
            },
        );
    }
    for (k, v) in raw.components.0 {
        let p = at(&format!("components.{k}"));
        doc.components.insert(
            k,
            Item {
                v,
                path: p,
                ctx: ctx.clone(),
            },
        );
    }
    for (i, c) in raw.connections.into_iter().enumerate() {
        let cp = at(&format!("connections[{i}]"));
        let ports = c
            .into_iter()
            .enumerate()
            .map(|(j, s)| (s, format!("{cp}[{j}]")))
            .collect();
        doc.connections.push((cp, ports));
    }
    if let Some(o) = raw.outputs {
        doc.outputs = Some(
            o.into_iter()
                .enumerate()
                .map(|(i, s)| (s, at(&format!("outputs[{i}]"))))
                .collect(),
        );
    }
    if let Some(i) = raw.initial {
        doc.initial = Some((i, at("initial")));
    }
    if let Some(e) = raw.experiment {
        let p = |k: &str| at(&format!("experiment.{k}"));
        if let Some(v) = e.t_end {
            doc.t_end = Some((v, p("t_end")));
        }
        if let Some(v) = e.output_interval {
            doc.output_interval = Some((v, p("output_interval")));
        }
        if let Some(v) = e.rtol {
            doc.rtol = Some((v, p("rtol")));
        }
        if let Some(v) = e.atol {
            doc.atol = Some((v, p("atol")));
        }
        if let Some(v) = e.solver {
            doc.solver = Some((v, p("solver")));
        }
    }
    if let Some(ports) = raw.ports {
        let map = doc.ports.get_or_insert_with(IndexMap::new);
        for (k, v) in ports.0 {
            let p = at(&format!("ports.{k}"));
            map.insert(k, (v, p));
        }
    }
    if let Some(v) = raw.p_atm {
        doc.p_atm = Some((v, at("p_atm")));
    }
    for (i, f) in raw.library.into_iter().enumerate() {
        doc.library
            .push((f, at(&format!("library[{i}]")), ctx.dir.clone()));
    }
    for (k, d) in raw.definitions.0 {
        let p = crate::definition::inline_path(&ctx.label, &k);
        doc.definitions.insert(k, (d, p, ctx.dir.clone()));
    }
    Ok(())
}

fn empty_model(name: String) -> Model {
    Model {
        name,
        description: None,
        parameters: IndexMap::new(),
        fluids: IndexMap::new(),
        components: IndexMap::new(),
        connections: Vec::new(),
        outputs: None,
        initial: Located::new(Initial::Given, "initial"),
        experiment: Experiment::default(),
        p_atm: None,
        ports: IndexMap::new(),
        definitions: IndexMap::new(),
        sources: Vec::new(),
    }
}

/// Add a definition to the model's; the same type defined twice must be the same definition.
fn register(m: &mut Model, d: Definition) -> Result<(), NetlistError> {
    match m.definitions.get(&d.type_name) {
        Some(old) => {
            let same = Definition {
                path: old.path.clone(),
                ..d.clone()
            } == *old;
            if same {
                Ok(())
            } else {
                Err(NetlistError::DefinitionClash {
                    path: d.path.clone(),
                    type_name: d.type_name.clone(),
                    other: old.path.clone(),
                })
            }
        }
        None => {
            m.definitions.insert(d.type_name.clone(), d);
            Ok(())
        }
    }
}

// ---------------------------------------------------------------- values

/// A raw value → a typed one. Strings: `=...` is an expression; a string
/// starting with a number must be a valid quantity; anything else is text.
pub(crate) fn convert(raw: &RawValue, path: &str) -> Result<Value, NetlistError> {
    Ok(match raw {
        RawValue::Number(v) => Value::Number(*v),
        RawValue::Bool(b) => Value::Bool(*b),
        RawValue::String(s) => convert_str(s, path)?,
        RawValue::List(items) => Value::List(
            items
                .iter()
                .enumerate()
                .map(|(i, v)| convert(v, &format!("{path}[{i}]")))
                .collect::<Result<_, _>>()?,
        ),
    })
}

fn convert_str(s: &str, path: &str) -> Result<Value, NetlistError> {
    if let Some(src) = s.strip_prefix('=') {
        return parse_expr(src)
            .map(Value::Expr)
            .map_err(|source| NetlistError::ExprSyntax {
                path: path.to_string(),
                text: src.to_string(),
                source,
            });
    }
    if !looks_numeric(s) {
        return Ok(Value::Text(s.to_string()));
    }
    let (si, dim) = parse_quantity(s).map_err(|source| NetlistError::UnparsableUnit {
        path: path.to_string(),
        source,
    })?;
    let has_unit = split_quantity(s).is_some_and(|(_, u)| !u.is_empty());
    Ok(if has_unit {
        Value::Quantity {
            si,
            dim,
            text: s.trim().to_string(),
        }
    } else {
        Value::Number(si)
    })
}

fn scalar(v: Value, path: &str) -> Result<Value, NetlistError> {
    if v.is_scalar() {
        Ok(v)
    } else {
        Err(NetlistError::NonScalarParameter {
            path: path.to_string(),
            found: v.kind(),
        })
    }
}

fn convert_fluid(f: &RawFluid, path: &str) -> Result<Fluid, NetlistError> {
    let one = |v: &RawValue, k: &str| -> Result<Located<Value>, NetlistError> {
        let p = format!("{path}.{k}");
        Ok(Located::new(convert(v, &p)?, p))
    };
    let mut extra = IndexMap::new();
    for (k, v) in f.extra.iter() {
        extra.insert(k.clone(), one(v, k)?);
    }
    Ok(Fluid {
        density: one(&f.density, "density")?,
        bulk_modulus: one(&f.bulk_modulus, "bulk_modulus")?,
        viscosity: one(&f.viscosity, "viscosity")?,
        extra,
    })
}

// ---------------------------------------------------------------- checks

fn resolve_port(
    s: &str,
    path: &str,
    m: &Model,
    supers: &SuperPorts,
) -> Result<PortRef, NetlistError> {
    let bad = || NetlistError::BadPortRef {
        path: path.to_string(),
        found: s.to_string(),
    };
    let (inst, port) = s.rsplit_once('.').ok_or_else(bad)?;
    if inst.is_empty() || port.is_empty() {
        return Err(bad());
    }
    if let Some(ports) = supers.get(inst) {
        return match ports.get(port) {
            Some(r) => Ok(PortRef {
                path: path.to_string(),
                ..r.clone()
            }),
            None => Err(NetlistError::UnknownSuperPort {
                path: path.to_string(),
                instance: inst.to_string(),
                port: port.to_string(),
                known: ports.keys().cloned().collect(),
            }),
        };
    }
    if m.components.contains_key(inst) {
        return Ok(PortRef {
            instance: inst.to_string(),
            port: port.to_string(),
            path: path.to_string(),
        });
    }
    let names: Vec<String> = m
        .components
        .keys()
        .filter(|k| !k.contains('.'))
        .chain(supers.keys())
        .cloned()
        .collect();
    Err(NetlistError::UnknownInstance {
        path: path.to_string(),
        instance: inst.to_string(),
        reference: s.to_string(),
        suggestion: closest(inst, &names),
    })
}

/// Every name in an expression must be a model parameter, `t` (only in
/// component parameters and start values), or `<instance>.<parameter>`
/// of an existing instance.
fn check_names(m: &Model) -> Result<(), NetlistError> {
    let check = |v: &Located<Value>, allow_t: bool| -> Result<(), NetlistError> {
        check_value_names(&v.value, &v.path, allow_t, m)
    };
    for v in m.parameters.values() {
        check(v, false)?;
    }
    for f in m.fluids.values() {
        let f = &f.value;
        for v in [&f.density, &f.bulk_modulus, &f.viscosity]
            .into_iter()
            .chain(f.extra.values())
        {
            check(v, false)?;
        }
    }
    for c in m.components.values() {
        for v in c.params.values().chain(c.init.values()) {
            check(v, true)?;
        }
    }
    for v in [&m.experiment.t_end, &m.experiment.output_interval, &m.p_atm]
        .into_iter()
        .flatten()
    {
        check(v, false)?;
    }
    Ok(())
}

fn check_value_names(v: &Value, path: &str, allow_t: bool, m: &Model) -> Result<(), NetlistError> {
    match v {
        Value::Expr(e) => {
            for n in e.idents() {
                if n == "t" {
                    if allow_t {
                        continue;
                    }
                    return Err(NetlistError::TimeNotAllowed {
                        path: path.to_string(),
                    });
                }
                if m.parameters.contains_key(&n) {
                    continue;
                }
                if n.rsplit_once('.')
                    .is_some_and(|(i, _)| m.components.contains_key(i))
                {
                    continue;
                }
                return Err(NetlistError::UnknownName {
                    path: path.to_string(),
                    text: e.to_string(),
                    suggestion: closest(&n, m.parameters.keys()),
                    name: n,
                });
            }
            Ok(())
        }
        Value::List(items) => {
            for (i, x) in items.iter().enumerate() {
                check_value_names(x, &format!("{path}[{i}]"), allow_t, m)?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// No parameter may depend on itself, through model parameters or explicit
/// component parameters.
fn check_cycles(m: &Model) -> Result<(), NetlistError> {
    fn def<'m>(m: &'m Model, name: &str) -> Option<&'m Located<Value>> {
        if let Some(v) = m.parameters.get(name) {
            return Some(v);
        }
        let (i, p) = name.rsplit_once('.')?;
        m.components.get(i)?.params.get(p)
    }
    fn visit(
        m: &Model,
        name: &str,
        state: &mut HashMap<String, bool>, // false: on the stack, true: done
        stack: &mut Vec<String>,
    ) -> Result<(), NetlistError> {
        match state.get(name) {
            Some(true) => return Ok(()),
            Some(false) => {
                let start = stack.iter().position(|s| s == name).unwrap_or(0);
                let mut chain = stack[start..].to_vec();
                chain.push(name.to_string());
                let path = def(m, &chain[0])
                    .map(|d| d.path.clone())
                    .unwrap_or_default();
                return Err(NetlistError::ParameterCycle { path, chain });
            }
            None => {}
        }
        let Some(d) = def(m, name) else {
            return Ok(());
        };
        state.insert(name.to_string(), false);
        stack.push(name.to_string());
        for n in d.value.idents() {
            visit(m, &n, state, stack)?;
        }
        stack.pop();
        state.insert(name.to_string(), true);
        Ok(())
    }
    let mut state = HashMap::new();
    let mut stack = Vec::new();
    for name in m.parameters.keys() {
        visit(m, name, &mut state, &mut stack)?;
    }
    for c in m.components.values() {
        for p in c.params.keys() {
            visit(m, &format!("{}.{p}", c.name), &mut state, &mut stack)?;
        }
    }
    Ok(())
}

#[cfg(test)]
#[path = "load_tests.rs"]
mod tests;
