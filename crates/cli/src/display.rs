//! Display units: `--units bar,mm,kN` (every variable of that dimension) or
//! `--units chamber.p=bar` (one variable). Factors and dimensions come from
//! the netlist crate's unit table ([`kirchhoff_netlist::parse_unit`]), so a
//! display unit is any unit a model may be written in.

use kirchhoff_netlist::{parse_unit, Dimension};

use crate::CliError;

/// A unit to show values in: `shown = si / factor`.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub dim: Dimension,
}

impl DisplayUnit {
    /// The SI unit of a dimension (the default display).
    pub fn si(dim: Dimension) -> Self {
        Self {
            name: dim.si_name(),
            factor: 1.0,
            dim,
        }
    }

    pub fn show(&self, si: f64) -> f64 {
        si / self.factor
    }

    /// `[bar]`, or nothing for a dimensionless value in SI.
    pub fn bracket(&self) -> String {
        if self.dim.is_none() && self.factor == 1.0 {
            String::new()
        } else {
            format!(" [{}]", self.name)
        }
    }
}

/// What `--units` asked for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UnitChoice {
    by_dim: Vec<DisplayUnit>,
    by_var: Vec<(String, DisplayUnit)>,
}

fn resolve(spec: &str, unit: &str) -> Result<DisplayUnit, CliError> {
    let (factor, dim) = parse_unit(unit).map_err(|e| CliError::Flag {
        flag: format!("--units {spec}"),
        message: e.to_string(),
    })?;
    Ok(DisplayUnit {
        name: unit.trim().to_string(),
        factor,
        dim,
    })
}

impl UnitChoice {
    /// Parse the comma-separated entries of `--units` (clap has split the commas).
    pub fn parse(entries: &[String]) -> Result<Self, CliError> {
        let mut c = Self::default();
        for e in entries.iter().map(|e| e.trim()).filter(|e| !e.is_empty()) {
            match e.split_once('=') {
                Some((var, unit)) => {
                    let u = resolve(e, unit)?;
                    c.by_var.push((var.trim().to_string(), u));
                }
                None => {
                    let u = resolve(e, e)?;
                    if let Some(prev) = c.by_dim.iter().find(|p| p.dim == u.dim) {
                        return Err(CliError::Flag {
                            flag: format!("--units {e}"),
                            message: format!(
                                "`{}` already shows quantities of dimension {}; give one unit per dimension (or VAR=UNIT for one variable)",
                                prev.name,
                                u.dim.si_name()
                            ),
                        });
                    }
                    c.by_dim.push(u);
                }
            }
        }
        Ok(c)
    }

    /// The unit to show `var` (of dimension `dim`) in: its own entry, else the entry
    /// for its dimension, else SI. A per-variable unit of another dimension is an error.
    pub fn for_var(&self, var: &str, dim: Dimension) -> Result<DisplayUnit, CliError> {
        if let Some((_, u)) = self.by_var.iter().find(|(v, _)| v == var) {
            if u.dim != dim {
                return Err(CliError::Flag {
                    flag: format!("--units {var}={}", u.name),
                    message: format!(
                        "`{var}` is in {}, and {} is a unit of {}: expected a unit such as {}",
                        dim.si_name(),
                        u.name,
                        u.dim.si_name(),
                        dim.example_units().join(", ")
                    ),
                });
            }
            return Ok(u.clone());
        }
        Ok(self
            .by_dim
            .iter()
            .find(|u| u.dim == dim)
            .cloned()
            .unwrap_or_else(|| DisplayUnit::si(dim)))
    }

    /// Per-variable entries naming no variable of `known`: an error naming the entry.
    pub fn check_vars<'a>(&self, known: impl Fn(&str) -> bool + 'a) -> Result<(), CliError> {
        for (v, u) in &self.by_var {
            if !known(v) {
                return Err(CliError::Flag {
                    flag: format!("--units {v}={}", u.name),
                    message: format!("`{v}` is not a plotted variable"),
                });
            }
        }
        Ok(())
    }
}

/// Units offered for a dimension (the report's unit menus): SI first, then the
/// netlist table's examples that resolve to the same dimension.
pub fn choices(dim: Dimension) -> Vec<DisplayUnit> {
    let mut out = vec![DisplayUnit::si(dim)];
    for name in dim.example_units() {
        if let Ok((factor, d)) = parse_unit(&name) {
            if d == dim && !out.iter().any(|u| u.name == name || u.factor == factor) {
                out.push(DisplayUnit { name, factor, dim });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand values: 1 bar = 10⁵ Pa; 1 mm = 10⁻³ m; 1 kN = 10³ N;
    /// 1 psi = 1 lbf/in² = 4.4482216152605 N / (0.0254 m)² = 6894.757293168 Pa;
    /// 1 in = 0.0254 m (exact by definition).
    #[test]
    fn issue17_display_units_convert_as_by_hand() {
        let c = UnitChoice::parse(&["bar".into(), "mm".into(), "kN".into()]).unwrap();
        let p = c.for_var("chamber.p", Dimension::PRESSURE).unwrap();
        assert_eq!((p.name.as_str(), p.show(5e6)), ("bar", 50.0));
        let x = c.for_var("piston.x", Dimension::LENGTH).unwrap();
        assert!((x.show(1.5e-4) - 0.15).abs() < 1e-15);
        let f = c.for_var("contact.N", Dimension::FORCE).unwrap();
        assert!((f.show(2500.0) - 2.5).abs() < 1e-15);
        let c = UnitChoice::parse(&["psi".into(), "in".into()]).unwrap();
        let psi = c.for_var("p", Dimension::PRESSURE).unwrap();
        assert!((psi.show(6894.757293168) - 1.0).abs() < 1e-12);
        assert!(
            (psi.show(1e5) - 14.503_773_773).abs() < 1e-8,
            "1 bar in psi"
        );
        let inch = c.for_var("x", Dimension::LENGTH).unwrap();
        assert!((inch.show(0.0254) - 1.0).abs() < 1e-15);
        // what no entry names stays SI
        assert_eq!(c.for_var("v", Dimension::VELOCITY).unwrap().factor, 1.0);
    }

    #[test]
    fn a_variable_entry_wins_and_must_match_the_dimension() {
        let c = UnitChoice::parse(&["bar".into(), "chamber.p=MPa".into()]).unwrap();
        assert_eq!(
            c.for_var("chamber.p", Dimension::PRESSURE)
                .unwrap()
                .show(5e6),
            5.0
        );
        assert_eq!(
            c.for_var("accumulator.p_gas", Dimension::PRESSURE)
                .unwrap()
                .show(5e6),
            50.0
        );
        let bad = UnitChoice::parse(&["chamber.p=mm".into()]).unwrap();
        let e = bad
            .for_var("chamber.p", Dimension::PRESSURE)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--units chamber.p=mm") && e.contains("bar"),
            "{e}"
        );
        assert!(UnitChoice::parse(&["furlong".into()]).is_err());
        assert!(UnitChoice::parse(&["bar".into(), "psi".into()]).is_err());
    }

    #[test]
    fn the_menus_offer_the_tables_units() {
        let names: Vec<String> = choices(Dimension::PRESSURE)
            .into_iter()
            .map(|u| u.name)
            .collect();
        assert_eq!(names, ["Pa", "bar", "MPa", "psi"]);
    }
}
