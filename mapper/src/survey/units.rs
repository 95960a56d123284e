//! Length units of a LAS file's coordinate reference system, from its OGC WKT VLR
//! or its GeoTIFF keys (pure parsing; no I/O).
//!
//! WKT (1 and 2): the linear unit of the projected CRS (`UNIT`/`LENGTHUNIT` of
//! `PROJCS`/`PROJCRS`, not those of its base geographic CRS, datum or conversion
//! parameters) and of a vertical CRS (`VERT_CS`/`VERTCRS`) if there is one.
//! GeoTIFF: `ProjLinearUnitsGeoKey` (3076) and `VerticalUnitsGeoKey` (4099) with
//! the EPSG unit codes 9001 metre, 9002 foot, 9003 US survey foot. A geographic
//! CRS (degrees) is refused; a projected CRS given only by an EPSG code has no
//! unit we can read (we carry no CRS database) and counts as undetermined.

use std::fmt;

/// A length unit: its name and metres per unit.
#[derive(Debug, Clone, PartialEq)]
pub struct LengthUnit {
    /// Name as the file (or flag) gives it.
    pub name: String,
    /// Metres per unit (1, 0.3048, 1200/3937, …).
    pub metres: f64,
}

/// Metres per international foot.
pub const FOOT_M: f64 = 0.3048;
/// Metres per US survey foot (1200/3937).
pub const US_SURVEY_FOOT_M: f64 = 1200.0 / 3937.0;

impl LengthUnit {
    /// The metre.
    pub fn metre() -> Self {
        Self {
            name: "metre".into(),
            metres: 1.0,
        }
    }
    /// The international foot.
    pub fn foot() -> Self {
        Self {
            name: "foot".into(),
            metres: FOOT_M,
        }
    }
    /// The US survey foot.
    pub fn us_survey_foot() -> Self {
        Self {
            name: "US survey foot".into(),
            metres: US_SURVEY_FOOT_M,
        }
    }

    /// The unit of a `--units` flag: `m`, `ft` or `us-ft`.
    pub fn from_flag(s: &str) -> Result<Self, String> {
        match s {
            "m" | "metre" | "meter" => Ok(Self::metre()),
            "ft" | "foot" => Ok(Self::foot()),
            "us-ft" | "us-foot" | "ftUS" => Ok(Self::us_survey_foot()),
            _ => Err(format!("unknown unit `{s}` (m, ft or us-ft)")),
        }
    }

    /// The unit of an EPSG unit code (9001, 9002, 9003).
    pub fn from_epsg(code: u16) -> Option<Self> {
        match code {
            9001 => Some(Self::metre()),
            9002 => Some(Self::foot()),
            9003 => Some(Self::us_survey_foot()),
            _ => None,
        }
    }

    /// Whether two units have the same length (to 1e-9 relative).
    pub fn same_length(&self, other: &LengthUnit) -> bool {
        (self.metres - other.metres).abs() <= 1e-9 * self.metres.max(other.metres)
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({} m)", self.name, self.metres)
    }
}

/// Horizontal and vertical units of a CRS.
#[derive(Debug, Clone, PartialEq)]
pub struct CrsUnits {
    /// Unit of x and y.
    pub horizontal: LengthUnit,
    /// Unit of z (the horizontal one when the CRS declares no vertical unit).
    pub vertical: LengthUnit,
    /// Whether `vertical` was declared (false: taken from the horizontal unit).
    pub vertical_declared: bool,
}

/// What a CRS record says about units.
#[derive(Debug, Clone, PartialEq)]
pub enum UnitsFound {
    /// Units determined.
    Units(CrsUnits),
    /// The CRS is geographic (degrees): not a metric map frame.
    Geographic,
    /// The record names no unit we can read.
    Undetermined(String),
}

/// A node of a WKT tree: `KEYWORD[arg, arg, …]`.
#[derive(Debug, Clone, PartialEq)]
enum Wkt {
    Node(String, Vec<Wkt>),
    Text(String),
    Number(f64),
}

/// Deepest WKT nesting accepted (a hostile file cannot recurse without bound).
const MAX_WKT_DEPTH: usize = 64;

fn parse_wkt(s: &str) -> Result<Wkt, String> {
    let b = s.as_bytes();
    let mut pos = 0;
    let node = parse_node(b, &mut pos, 0)?;
    Ok(node)
}

fn skip_ws(b: &[u8], pos: &mut usize) {
    while *pos < b.len() && (b[*pos].is_ascii_whitespace() || b[*pos] == 0) {
        *pos += 1;
    }
}

fn parse_node(b: &[u8], pos: &mut usize, depth: usize) -> Result<Wkt, String> {
    if depth > MAX_WKT_DEPTH {
        return Err(format!("WKT nested deeper than {MAX_WKT_DEPTH} levels"));
    }
    skip_ws(b, pos);
    let start = *pos;
    while *pos < b.len() && (b[*pos].is_ascii_alphanumeric() || b[*pos] == b'_') {
        *pos += 1;
    }
    if *pos == start {
        return Err(format!("WKT: expected a keyword at byte {start}"));
    }
    let keyword = String::from_utf8_lossy(&b[start..*pos]).to_ascii_uppercase();
    skip_ws(b, pos);
    let close = match b.get(*pos) {
        Some(b'[') => b']',
        Some(b'(') => b')',
        _ => return Ok(Wkt::Node(keyword, Vec::new())),
    };
    *pos += 1;
    let mut args = Vec::new();
    loop {
        skip_ws(b, pos);
        match b.get(*pos) {
            None => return Err("WKT: unterminated bracket".into()),
            Some(&c) if c == close => {
                *pos += 1;
                return Ok(Wkt::Node(keyword, args));
            }
            Some(b',') => *pos += 1,
            Some(b'"') => {
                *pos += 1;
                let s0 = *pos;
                // "" inside a quoted string is an escaped quote.
                let mut text = Vec::new();
                loop {
                    match b.get(*pos) {
                        None => return Err("WKT: unterminated string".into()),
                        Some(b'"') if b.get(*pos + 1) == Some(&b'"') => {
                            text.push(b'"');
                            *pos += 2;
                        }
                        Some(b'"') => {
                            *pos += 1;
                            break;
                        }
                        Some(&c) => {
                            text.push(c);
                            *pos += 1;
                        }
                    }
                }
                let _ = s0;
                args.push(Wkt::Text(String::from_utf8_lossy(&text).into_owned()));
            }
            Some(c) if c.is_ascii_digit() || *c == b'-' || *c == b'+' || *c == b'.' => {
                let s0 = *pos;
                while *pos < b.len() && (b[*pos].is_ascii_digit() || b"+-.eE".contains(&b[*pos])) {
                    *pos += 1;
                }
                let t = String::from_utf8_lossy(&b[s0..*pos]);
                let v: f64 = t
                    .parse()
                    .map_err(|_| format!("WKT: bad number `{t}` at byte {s0}"))?;
                args.push(Wkt::Number(v));
            }
            Some(_) => args.push(parse_node(b, pos, depth + 1)?),
        }
    }
}

const PROJECTED: &[&str] = &["PROJCS", "PROJCRS", "PROJECTEDCRS"];
const GEOGRAPHIC: &[&str] = &[
    "GEOGCS",
    "GEOGCRS",
    "GEOGRAPHICCRS",
    "GEODCRS",
    "GEODETICCRS",
];
const VERTICAL: &[&str] = &["VERT_CS", "VERTCS", "VERTCRS", "VERTICALCRS"];
/// Subtrees whose units are not the CRS's axis units.
const NOT_AXIS_UNITS: &[&str] = &[
    "GEOGCS",
    "GEOGCRS",
    "BASEGEOGCRS",
    "BASEGEODCRS",
    "GEODCRS",
    "DATUM",
    "VERT_DATUM",
    "VDATUM",
    "CONVERSION",
    "DERIVINGCONVERSION",
    "METHOD",
    "PARAMETER",
    "SPHEROID",
    "ELLIPSOID",
    "PRIMEM",
    "TOWGS84",
];

fn find<'a>(w: &'a Wkt, names: &[&str]) -> Option<&'a Wkt> {
    let Wkt::Node(k, args) = w else { return None };
    if names.contains(&k.as_str()) {
        return Some(w);
    }
    args.iter().find_map(|a| find(a, names))
}

/// The first UNIT/LENGTHUNIT of `w`'s own axes (not inside [`NOT_AXIS_UNITS`]).
fn axis_unit(w: &Wkt, top: bool) -> Option<LengthUnit> {
    let Wkt::Node(k, args) = w else { return None };
    if !top && NOT_AXIS_UNITS.contains(&k.as_str()) {
        return None;
    }
    if !top && (k == "UNIT" || k == "LENGTHUNIT") {
        let name = match args.first() {
            Some(Wkt::Text(t)) => t.clone(),
            _ => String::new(),
        };
        let metres = match args.get(1) {
            Some(Wkt::Number(v)) => *v,
            _ => return None,
        };
        return Some(LengthUnit { name, metres });
    }
    args.iter().find_map(|a| axis_unit(a, false))
}

fn check_unit(u: LengthUnit, what: &str) -> Result<LengthUnit, String> {
    if u.metres.is_finite() && (1e-4..=1e4).contains(&u.metres) {
        Ok(u)
    } else {
        Err(format!(
            "{what} unit `{}` has an implausible length of {} m",
            u.name, u.metres
        ))
    }
}

/// Units from an OGC WKT CRS string.
pub fn units_from_wkt(wkt: &str) -> UnitsFound {
    let tree = match parse_wkt(wkt.trim_end_matches('\0')) {
        Ok(t) => t,
        Err(e) => return UnitsFound::Undetermined(e),
    };
    let vertical = find(&tree, VERTICAL).and_then(|v| axis_unit(v, true));
    let Some(proj) = find(&tree, PROJECTED) else {
        if find(&tree, GEOGRAPHIC).is_some() {
            return UnitsFound::Geographic;
        }
        return UnitsFound::Undetermined("the WKT has no projected CRS".into());
    };
    let Some(h) = axis_unit(proj, true) else {
        return UnitsFound::Undetermined("the WKT's projected CRS names no linear unit".into());
    };
    let h = match check_unit(h, "horizontal") {
        Ok(u) => u,
        Err(e) => return UnitsFound::Undetermined(e),
    };
    let (vertical, declared) = match vertical.map(|v| check_unit(v, "vertical")) {
        Some(Ok(v)) => (v, true),
        Some(Err(e)) => return UnitsFound::Undetermined(e),
        None => (h.clone(), false),
    };
    UnitsFound::Units(CrsUnits {
        horizontal: h,
        vertical,
        vertical_declared: declared,
    })
}

/// GeoTIFF keys of the unit lookup.
pub mod geokeys {
    /// GTModelTypeGeoKey (1 projected, 2 geographic, 3 geocentric).
    pub const MODEL_TYPE: u16 = 1024;
    /// ProjLinearUnitsGeoKey.
    pub const PROJ_LINEAR_UNITS: u16 = 3076;
    /// VerticalUnitsGeoKey.
    pub const VERTICAL_UNITS: u16 = 4099;
}

/// Units from GeoTIFF keys given as (key ID, short value) pairs.
pub fn units_from_geokeys(keys: &[(u16, u16)]) -> UnitsFound {
    let get = |id: u16| keys.iter().find(|k| k.0 == id).map(|k| k.1);
    if get(geokeys::MODEL_TYPE) == Some(2) {
        return UnitsFound::Geographic;
    }
    let Some(code) = get(geokeys::PROJ_LINEAR_UNITS) else {
        return UnitsFound::Undetermined(
            "the GeoTIFF keys have no ProjLinearUnitsGeoKey (3076)".into(),
        );
    };
    let Some(h) = LengthUnit::from_epsg(code) else {
        return UnitsFound::Undetermined(format!(
            "ProjLinearUnitsGeoKey {code} is not metre (9001), foot (9002) or US survey foot (9003)"
        ));
    };
    let (vertical, declared) = match get(geokeys::VERTICAL_UNITS) {
        Some(v) => match LengthUnit::from_epsg(v) {
            Some(u) => (u, true),
            None => {
                return UnitsFound::Undetermined(format!(
                "VerticalUnitsGeoKey {v} is not metre (9001), foot (9002) or US survey foot (9003)"
            ))
            }
        },
        None => (h.clone(), false),
    };
    UnitsFound::Units(CrsUnits {
        horizontal: h,
        vertical,
        vertical_declared: declared,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const NEBRASKA_FT: &str = r#"PROJCS["NAD83_2011_Nebraska_ft",GEOGCS["GCS_NAD_1983_2011",DATUM["D_NAD83_NATIONAL_SPATIAL_REFERENCE_SYSTEM_2011",SPHEROID["GRS_1980",6378137,298.257222101]],PRIMEM["Greenwich",0],UNIT["Degree",0.017453292519943295]],PROJECTION["Lambert_Conformal_Conic"],PARAMETER["false_easting",1640416.666666667],UNIT["Foot_US",0.30480060960121924]]"#;

    #[test]
    fn wkt1_projected_feet() {
        let UnitsFound::Units(u) = units_from_wkt(NEBRASKA_FT) else {
            panic!("no units")
        };
        assert!(u.horizontal.same_length(&LengthUnit::us_survey_foot()));
        assert!(!u.vertical_declared);
        assert_eq!(u.vertical, u.horizontal);
    }

    #[test]
    fn wkt_compound_vertical_and_wkt2() {
        let wkt = format!(
            r#"COMPD_CS["x",{NEBRASKA_FT},VERT_CS["NAVD88",VERT_DATUM["NAVD88",2005],UNIT["metre",1]]]"#
        );
        let UnitsFound::Units(u) = units_from_wkt(&wkt) else {
            panic!()
        };
        assert_eq!(u.vertical.metres, 1.0);
        assert!(u.vertical_declared);
        let wkt2 = r#"PROJCRS["WGS 84 / UTM zone 33N",BASEGEOGCRS["WGS 84",DATUM["World Geodetic System 1984",ELLIPSOID["WGS 84",6378137,298.257223563,LENGTHUNIT["metre",1]]],ANGLEUNIT["degree",0.0174532925199433]],CONVERSION["UTM zone 33N",PARAMETER["False easting",500000,LENGTHUNIT["foot",0.3048]]],CS[Cartesian,2],AXIS["(E)",east],AXIS["(N)",north],LENGTHUNIT["metre",1]]"#;
        let UnitsFound::Units(u) = units_from_wkt(wkt2) else {
            panic!()
        };
        assert_eq!(u.horizontal.metres, 1.0);
        assert_eq!(
            units_from_wkt(
                r#"GEOGCS["WGS 84",DATUM["x",SPHEROID["a",1,2]],UNIT["degree",0.01745]]"#
            ),
            UnitsFound::Geographic
        );
        assert!(matches!(
            units_from_wkt("PROJCS[\"broken\""),
            UnitsFound::Undetermined(_)
        ));
        let deep = "A[".repeat(1000);
        assert!(matches!(units_from_wkt(&deep), UnitsFound::Undetermined(_)));
    }

    #[test]
    fn geokeys() {
        let UnitsFound::Units(u) = units_from_geokeys(&[(1024, 1), (3076, 9003), (4099, 9001)])
        else {
            panic!()
        };
        assert!(u.horizontal.same_length(&LengthUnit::us_survey_foot()));
        assert_eq!(u.vertical.metres, 1.0);
        assert_eq!(units_from_geokeys(&[(1024, 2)]), UnitsFound::Geographic);
        assert!(matches!(
            units_from_geokeys(&[(3072, 32104)]),
            UnitsFound::Undetermined(_)
        ));
    }
}
