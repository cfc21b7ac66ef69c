//! `kirchhoff fmu`: export a model as an FMU (the exporter is kirchhoff-fmu's).

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use kirchhoff_fmu::{default_library, export_fmu, ExportOptions, FmuError, FmuKind};
use kirchhoff_sim::ParamValue;

use crate::CliError;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Kind {
    /// Model Exchange: the importer's integrator.
    Me,
    /// Co-Simulation: Kirchhoff's solver steps between communication points.
    Cs,
    /// Both interfaces in one archive.
    Both,
}

#[derive(Args, Debug)]
pub struct FmuArgs {
    pub model: PathBuf,
    /// The FMU file to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// FMI version (2; 3 is not implemented yet).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub fmi: u8,
    #[arg(long, value_enum, default_value_t = Kind::Both)]
    pub kind: Kind,
    /// Parameter start values of the FMU, as `simulate --set` takes them.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// The FMU shared library to pack (default: KIRCHHOFF_FMU_LIB, else
    /// libkirchhoff_fmu.so beside the kirchhoff binary or in ../release).
    #[arg(long, value_name = "FILE")]
    pub library: Option<PathBuf>,
}

pub fn command(args: FmuArgs) -> Result<(), CliError> {
    let mut set = Vec::with_capacity(args.set.len());
    for s in &args.set {
        let (n, v) = s.split_once('=').ok_or_else(|| CliError::Flag {
            flag: format!("--set {s}"),
            message: "expected NAME=VALUE".into(),
        })?;
        set.push((
            n.trim().to_string(),
            ParamValue::Text(v.trim().trim_matches('"').to_string()),
        ));
    }
    let opts = ExportOptions {
        fmi: args.fmi,
        kind: match args.kind {
            Kind::Me => FmuKind::ModelExchange,
            Kind::Cs => FmuKind::CoSimulation,
            Kind::Both => FmuKind::Both,
        },
        set,
        library: args.library.unwrap_or_else(default_library),
    };
    // the archive must not replace a file the model reads (the export refuses models that
    // read other files, so the model file itself is the one to check)
    crate::simulate::refuse_overwrite("--out", &args.out, &args.model)?;
    let r = export_fmu(&args.model, &args.out, &opts).map_err(|e| match e {
        FmuError::Model(e) => CliError::from(*e),
        e => CliError::Fmu(e),
    })?;
    crate::output::outln!(
        "{}: FMI 2.0 FMU `{}` {}: {} parameters, {} variables, {} states, {} event indicators",
        args.out.display(),
        r.identifier,
        r.guid,
        r.parameters,
        r.variables,
        r.states,
        r.event_indicators
    )?;
    Ok(())
}
