//! The compared cost formulations of Table I (docs/design.md §4).

use crate::CostError;
use std::fmt;
use std::str::FromStr;

/// A compared method. All share the hard constraints; they differ in finite costs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Method {
    /// K = 1 (distance only).
    Baseline,
    /// Directional attitude F only (w_s = w_u = 0).
    NoSurface,
    /// Heading-independent F from the gradient magnitude; no surface term.
    SlopeMagnitude,
    /// Mean of the eight directional F at the cell; surface at the contacts.
    HeadingAverage,
    /// Slope-magnitude F; surface read at the cell centre for every wheel.
    CenterCell,
    /// Directional F; surface read at the cell centre for every wheel.
    CenterSurface,
    /// Directional F + RB-TRG-style body cost; surface at the cell centre.
    BodyCenter,
    /// Directional F + RB-TRG-style body cost; surface at the contacts.
    BodyContacts,
    /// Directional F; surface at the loaded contacts (the paper's method).
    #[default]
    Vctp,
}

/// Which attitude term a method uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttitudeTerm {
    /// No attitude term (F = 0).
    None,
    /// The pair's own directional F.
    Directional,
    /// F from the gradient magnitude (heading-independent).
    Slope,
    /// Mean of the eight directional F of the cell.
    Mean,
}

/// Where a method reads surface ID and confidence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceQuery {
    /// No surface term (T = U = 0).
    None,
    /// The cell centre, for every wheel.
    Centre,
    /// The cell under each contact.
    Contacts,
}

impl Method {
    /// All methods, in Table I order.
    pub const ALL: [Method; 9] = [
        Method::Baseline,
        Method::NoSurface,
        Method::SlopeMagnitude,
        Method::HeadingAverage,
        Method::CenterCell,
        Method::CenterSurface,
        Method::BodyCenter,
        Method::BodyContacts,
        Method::Vctp,
    ];

    /// The command-line name.
    pub const fn name(self) -> &'static str {
        match self {
            Method::Baseline => "baseline",
            Method::NoSurface => "no-surface",
            Method::SlopeMagnitude => "slope-magnitude",
            Method::HeadingAverage => "heading-average",
            Method::CenterCell => "center-cell",
            Method::CenterSurface => "center-surface",
            Method::BodyCenter => "body-center",
            Method::BodyContacts => "body-contacts",
            Method::Vctp => "vctp",
        }
    }

    /// The attitude term.
    pub const fn attitude(self) -> AttitudeTerm {
        match self {
            Method::Baseline => AttitudeTerm::None,
            Method::SlopeMagnitude | Method::CenterCell => AttitudeTerm::Slope,
            Method::HeadingAverage => AttitudeTerm::Mean,
            _ => AttitudeTerm::Directional,
        }
    }

    /// Where the surface term is read.
    pub const fn surface(self) -> SurfaceQuery {
        match self {
            Method::Baseline | Method::NoSurface | Method::SlopeMagnitude => SurfaceQuery::None,
            Method::CenterCell | Method::CenterSurface | Method::BodyCenter => SurfaceQuery::Centre,
            Method::HeadingAverage | Method::BodyContacts | Method::Vctp => SurfaceQuery::Contacts,
        }
    }

    /// Whether the RB-TRG-style body cost is added to K.
    pub const fn body_cost(self) -> bool {
        matches!(self, Method::BodyCenter | Method::BodyContacts)
    }

    /// Whether a pair's value depends on the support fits of the cell's other
    /// headings (then a cell is always recomputed with all eight headings).
    pub const fn couples_headings(self) -> bool {
        matches!(self.attitude(), AttitudeTerm::Slope | AttitudeTerm::Mean)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = CostError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| CostError::UnknownMethod(s.to_string()))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for m in Method::ALL {
            assert_eq!(m.to_string().parse::<Method>().unwrap(), m);
        }
        assert!("center".parse::<Method>().is_err());
    }
}
