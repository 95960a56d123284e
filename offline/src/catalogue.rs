//! `vctp catalogue`: every surface of the catalogue with its Bekker coefficients, its
//! source and what it means for the configured vehicle — sinkage z and the
//! normalised sinkage cost c = clip(z/R, 0, 1) of Eq. 3 (docs/design.md §9).

use clap::Args as ClapArgs;
use serde::Serialize;
use std::path::PathBuf;
use terrain::catalogue::vehicle_sinkage;
use terrain::config_files::{load_catalogue, load_vehicle};
use terrain::{SurfaceCatalogue, VehicleParams};

/// Arguments of `vctp catalogue`.
#[derive(ClapArgs)]
pub struct Args {
    /// Vehicle TOML file (default: the built-in Table II vehicle).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Surface catalogue TOML file (default: the built-in catalogue).
    #[arg(long)]
    pub surfaces: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// One catalogue row as printed.
#[derive(Debug, Serialize, PartialEq)]
pub struct Row {
    /// Surface ID.
    pub id: u8,
    /// Name.
    pub name: String,
    /// Rigid (no sinkage).
    pub rigid: bool,
    /// Sinkage exponent n.
    pub n: f64,
    /// k_c, kN/m^(n+1).
    pub k_c: f64,
    /// k_φ, kN/m^(n+2).
    pub k_phi: f64,
    /// Not a published value.
    pub placeholder: bool,
    /// Where the values come from.
    pub source: String,
    /// Load-share-weighted sinkage of the vehicle's contacts, m.
    pub z_m: f64,
    /// Load-share-weighted sinkage cost c (the T of Eq. 3 with every contact on it).
    pub c: f64,
    /// c of the most heavily loaded contact.
    pub c_max: f64,
}

/// The rows of `cat` for `vehicle`, by ID.
pub fn rows(cat: &SurfaceCatalogue, vehicle: &VehicleParams) -> Vec<Row> {
    cat.iter()
        .map(|s| {
            let k = vehicle_sinkage(s, vehicle);
            Row {
                id: s.id,
                name: s.name.clone(),
                rigid: s.rigid,
                n: s.n,
                k_c: s.k_c,
                k_phi: s.k_phi,
                placeholder: s.placeholder,
                source: s.source.clone(),
                z_m: k.z_m,
                c: k.c,
                c_max: k.c_max,
            }
        })
        .collect()
}

/// The human-readable table.
pub fn to_text(rows: &[Row], vehicle: &VehicleParams) -> String {
    use std::fmt::Write;
    let loads = vehicle.wheel_loads_kn();
    let (lo, hi) = loads
        .iter()
        .fold((f64::MAX, 0.0f64), |(lo, hi), &l| (lo.min(l), hi.max(l)));
    let mut s = String::new();
    let _ = writeln!(
        s,
        "vehicle: {} kg on {} contacts (F_z {:.3}–{:.3} kN), wheel R {} m, b {} m",
        vehicle.mass_kg,
        loads.len(),
        lo,
        hi,
        vehicle.wheel_radius_m,
        vehicle.wheel_width_m
    );
    let _ = writeln!(
        s,
        "{:>3}  {:<20} {:>5} {:>8} {:>9} {:>8} {:>6}  source",
        "id", "name", "n", "k_c", "k_phi", "z (m)", "c"
    );
    for r in rows {
        let coeffs = if r.rigid {
            format!("{:>5} {:>8} {:>9}", "rigid", "-", "-")
        } else {
            format!("{:>5.2} {:>8.2} {:>9.2}", r.n, r.k_c, r.k_phi)
        };
        let mark = if r.placeholder { " [placeholder]" } else { "" };
        let _ = writeln!(
            s,
            "{:>3}  {:<20} {} {:>8.4} {:>6.3}  {}{}",
            r.id, r.name, coeffs, r.z_m, r.c, r.source, mark
        );
    }
    let _ = writeln!(
        s,
        "z and c are load-share-weighted over the contacts (c = clip(z/R, 0, 1), Eq. 3); \
         k_c in kN/m^(n+1), k_phi in kN/m^(n+2)."
    );
    s
}

/// Prints the catalogue for the configured vehicle.
pub fn run(args: Args) -> Result<(), crate::CommandError> {
    let vehicle = load_vehicle(args.vehicle.as_deref())?;
    let cat = load_catalogue(args.surfaces.as_deref())?;
    let rows = rows(&cat, &vehicle);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print!("{}", to_text(&rows, &vehicle));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn builtin_rows_carry_the_calibrated_costs() {
        let v = VehicleParams::default();
        let rows = rows(&SurfaceCatalogue::builtin(), &v);
        let c = |id: u8| rows.iter().find(|r| r.id == id).unwrap().c;
        assert_eq!(c(1), 0.0);
        assert!((c(2) - 0.147).abs() < 0.001 && (c(4) - 0.083).abs() < 0.001);
        assert!((c(5) - 0.17).abs() < 0.005 && (c(7) - 0.90).abs() < 0.01);
        let text = to_text(&rows, &v);
        assert!(
            text.contains("gravel") && text.contains("[placeholder]"),
            "{text}"
        );
        assert!(text.contains("0.147") && text.contains("rigid"), "{text}");
        // A heavier vehicle sinks more.
        let heavy = VehicleParams {
            mass_kg: 1400.0,
            ..v.clone()
        };
        let rows_heavy = super::rows(&SurfaceCatalogue::builtin(), &heavy);
        assert!(rows_heavy[1].c > rows[1].c);
    }
}
