//! Length units of a LAS file's coordinate reference system, from its OGC WKT VLR
//! or its GeoTIFF keys (pure parsing; no I/O).
//!
//! WKT (1 and 2): the linear unit of the projected CRS (`UNIT`/`LENGTHUNIT` of
//! `PROJCS`/`PROJCRS`, not those of its base geographic CRS, datum or conversion
//! parameters) and of a vertical CRS (`VERT_CS`/`VERTCRS`) if there is one.
//! GeoTIFF: `ProjLinearUnitsGeoKey` (3076) and `VerticalUnitsGeoKey` (4099) with
//! the EPSG unit codes 9001 metre, 9002 foot, 9003 US survey foot. A geographic
//! CRS (degrees) is refused. A projected CRS given only by its EPSG code
//! (`ProjectedCSTypeGeoKey` 3072, or a WKT `ID`/`AUTHORITY` without a unit) takes
//! its unit from [`projected_epsg_unit`], a table of code ranges known to be in
//! metres (we carry no CRS database: other codes stay undetermined and need
//! `--units`); `VerticalCSTypeGeoKey` 4096 likewise from [`vertical_epsg_unit`].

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

/// EPSG projected CRS codes known to be in metres, as inclusive ranges (EPSG
/// registry): WGS 84 / UTM 1N–60N and 1S–60S, WGS 72 / UTM, NAD27 and NAD83 / UTM,
/// NAD83(2011) / UTM, ETRS89 / UTM, RGF93 / Lambert-93 and the CC zones, Web and
/// World Mercator, British National Grid, GDA94 and GDA2020 / MGA, DHDN / Gauss-
/// Krüger, SWEREF99 TM, CH1903 / LV03 and LV95, RD New, ETRS89 / LAEA and LCC
/// Europe.
pub const METRE_PROJECTED_EPSG: &[(u32, u32, &str)] = &[
    (32601, 32660, "WGS 84 / UTM north"),
    (32701, 32760, "WGS 84 / UTM south"),
    (32201, 32260, "WGS 72 / UTM north"),
    (32301, 32360, "WGS 72 / UTM south"),
    (26701, 26722, "NAD27 / UTM"),
    (26901, 26923, "NAD83 / UTM"),
    (6328, 6348, "NAD83(2011) / UTM"),
    (25828, 25838, "ETRS89 / UTM"),
    (2154, 2154, "RGF93 / Lambert-93"),
    (3942, 3950, "RGF93 / CC42–CC50"),
    (3857, 3857, "WGS 84 / Pseudo-Mercator"),
    (3395, 3395, "WGS 84 / World Mercator"),
    (27700, 27700, "OSGB 1936 / British National Grid"),
    (28348, 28358, "GDA94 / MGA"),
    (7846, 7859, "GDA2020 / MGA"),
    (31466, 31469, "DHDN / Gauss-Kruger"),
    (3006, 3006, "SWEREF99 TM"),
    (21781, 21781, "CH1903 / LV03"),
    (2056, 2056, "CH1903+ / LV95"),
    (28992, 28992, "Amersfoort / RD New"),
    (3035, 3035, "ETRS89 / LAEA Europe"),
    (3034, 3034, "ETRS89 / LCC Europe"),
];

/// The length unit of an EPSG projected CRS code, if [`METRE_PROJECTED_EPSG`]
/// knows it (with the table entry's name).
pub fn projected_epsg_unit(code: u32) -> Option<(LengthUnit, &'static str)> {
    METRE_PROJECTED_EPSG
        .iter()
        .find(|(lo, hi, _)| (*lo..=*hi).contains(&code))
        .map(|(_, _, name)| (LengthUnit::metre(), *name))
}

/// The length unit of an EPSG vertical CRS code (heights): NAVD88, EGM96,
/// EGM2008, MSL, NGF-IGN69, AHD, ODN, DHHN92, EVRF2000/2007 in metres; NAVD88 in
/// US survey feet (6360) and international feet (8228).
pub fn vertical_epsg_unit(code: u32) -> Option<LengthUnit> {
    match code {
        5703 | 5773 | 3855 | 5714 | 5720 | 5711 | 5701 | 5783 | 5730 | 9389 => {
            Some(LengthUnit::metre())
        }
        6360 => Some(LengthUnit::us_survey_foot()),
        8228 => Some(LengthUnit::foot()),
        _ => None,
    }
}

/// EPSG geographic CRS codes read as longitude/latitude in degrees on (nearly)
/// the WGS 84 ellipsoid: WGS 84, NAD83 and its realisations, ETRS89, GDA94,
/// GDA2020, WGS 72, NAD27.
pub fn geographic_epsg(code: u32) -> bool {
    matches!(
        code,
        4326 | 4269 | 4152 | 6318 | 4258 | 4283 | 7844 | 4322 | 4267 | 4617 | 4019 | 4171
    )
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

/// The EPSG code of `w` itself: its own `ID["EPSG", n]` or `AUTHORITY["EPSG", "n"]`
/// argument (not one of a nested node).
fn epsg_id(w: &Wkt) -> Option<u32> {
    let Wkt::Node(_, args) = w else { return None };
    args.iter().find_map(|a| match a {
        Wkt::Node(k, v) if k == "ID" || k == "AUTHORITY" => match (v.first(), v.get(1)) {
            (Some(Wkt::Text(auth)), Some(code)) if auth.eq_ignore_ascii_case("EPSG") => {
                match code {
                    Wkt::Number(n) if n.fract() == 0.0 && *n >= 0.0 => Some(*n as u32),
                    Wkt::Text(t) => t.trim().parse().ok(),
                    _ => None,
                }
            }
            _ => None,
        },
        _ => None,
    })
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
    let Some(h) = axis_unit(proj, true)
        .or_else(|| epsg_id(proj).and_then(|code| projected_epsg_unit(code).map(|(u, _)| u)))
    else {
        return UnitsFound::Undetermined(match epsg_id(proj) {
            Some(code) => format!(
                "the WKT's projected CRS (EPSG {code}) names no linear unit and its code \
                 is not in the table of metre CRS codes"
            ),
            None => "the WKT's projected CRS names no linear unit".into(),
        });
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
    /// GTRasterTypeGeoKey (1 pixel is area, 2 pixel is point).
    pub const RASTER_TYPE: u16 = 1025;
    /// GeographicTypeGeoKey (EPSG geographic CRS code).
    pub const GEOGRAPHIC_TYPE: u16 = 2048;
    /// GeogAngularUnitsGeoKey (9102 degree).
    pub const GEOG_ANGULAR_UNITS: u16 = 2054;
    /// ProjectedCSTypeGeoKey (EPSG projected CRS code; 32767 user-defined).
    pub const PROJECTED_CS_TYPE: u16 = 3072;
    /// ProjLinearUnitsGeoKey.
    pub const PROJ_LINEAR_UNITS: u16 = 3076;
    /// VerticalCSTypeGeoKey (EPSG vertical CRS code).
    pub const VERTICAL_CS_TYPE: u16 = 4096;
    /// VerticalUnitsGeoKey.
    pub const VERTICAL_UNITS: u16 = 4099;
    /// The "user-defined" code.
    pub const USER_DEFINED: u16 = 32767;
}

fn unit_code_problem(key: &str, code: u16) -> String {
    format!("{key} {code} is not metre (9001), foot (9002) or US survey foot (9003)")
}

/// Units from GeoTIFF keys given as (key ID, short value) pairs: the model type
/// and geographic/projected CRS codes decide geographic vs projected; the linear
/// unit is `ProjLinearUnitsGeoKey`, else that of the `ProjectedCSTypeGeoKey` code
/// by [`projected_epsg_unit`]; z is `VerticalUnitsGeoKey`, else that of
/// `VerticalCSTypeGeoKey` by [`vertical_epsg_unit`], else the horizontal unit.
pub fn units_from_geokeys(keys: &[(u16, u16)]) -> UnitsFound {
    let get = |id: u16| keys.iter().find(|k| k.0 == id).map(|k| k.1);
    let model = get(geokeys::MODEL_TYPE);
    let projected = get(geokeys::PROJECTED_CS_TYPE);
    if model == Some(2)
        || (model.is_none() && projected.is_none() && get(geokeys::GEOGRAPHIC_TYPE).is_some())
    {
        return UnitsFound::Geographic;
    }
    if model == Some(3) {
        return UnitsFound::Undetermined("the GeoTIFF keys describe a geocentric CRS".into());
    }
    let h = match (get(geokeys::PROJ_LINEAR_UNITS), projected) {
        (Some(code), _) => match LengthUnit::from_epsg(code) {
            Some(u) => u,
            None => {
                return UnitsFound::Undetermined(unit_code_problem("ProjLinearUnitsGeoKey", code))
            }
        },
        (None, Some(code)) if code != geokeys::USER_DEFINED => {
            match projected_epsg_unit(u32::from(code)) {
                Some((u, _)) => u,
                None => {
                    return UnitsFound::Undetermined(format!(
                        "ProjectedCSTypeGeoKey EPSG {code} is not in the table of metre CRS \
                         codes and there is no ProjLinearUnitsGeoKey (3076)"
                    ))
                }
            }
        }
        _ => {
            return UnitsFound::Undetermined(
                "the GeoTIFF keys have no ProjLinearUnitsGeoKey (3076) nor a known \
                 ProjectedCSTypeGeoKey (3072)"
                    .into(),
            )
        }
    };
    let vertical_cs = get(geokeys::VERTICAL_CS_TYPE)
        .filter(|&c| c != geokeys::USER_DEFINED)
        .and_then(|c| vertical_epsg_unit(u32::from(c)));
    let (vertical, declared) = match (get(geokeys::VERTICAL_UNITS), vertical_cs) {
        (Some(v), _) => match LengthUnit::from_epsg(v) {
            Some(u) => (u, true),
            None => return UnitsFound::Undetermined(unit_code_problem("VerticalUnitsGeoKey", v)),
        },
        (None, Some(u)) => (u, true),
        (None, None) => (h.clone(), false),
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

    #[test]
    fn epsg_codes_without_a_unit_key() {
        let metres = |keys: &[(u16, u16)]| match units_from_geokeys(keys) {
            UnitsFound::Units(u) => u.horizontal.metres == 1.0 && u.vertical.metres == 1.0,
            other => panic!("{keys:?}: {other:?}"),
        };
        // The IGN tiles (Lambert-93 alone), UTM north and south, NAD83 UTM, Web Mercator.
        for code in [
            2154, 32601, 32642, 32660, 32701, 32760, 26901, 26912, 26923, 3857,
        ] {
            assert!(metres(&[(3072, code)]), "{code}");
            assert!(metres(&[(1024, 1), (3072, code)]), "{code}");
        }
        for code in [32600, 32661, 26924, 2155] {
            let found = units_from_geokeys(&[(3072, code)]);
            assert!(
                matches!(&found, UnitsFound::Undetermined(w) if w.contains(&code.to_string())),
                "{code}: {found:?}"
            );
        }
        // An explicit linear-units key wins over the table; VerticalCSType gives z.
        let UnitsFound::Units(u) = units_from_geokeys(&[(3072, 32610), (3076, 9002), (4096, 6360)])
        else {
            panic!()
        };
        assert!(u.horizontal.same_length(&LengthUnit::foot()));
        assert!(u.vertical.same_length(&LengthUnit::us_survey_foot()) && u.vertical_declared);
        // Geographic by its code alone; geocentric undetermined.
        assert_eq!(units_from_geokeys(&[(2048, 4326)]), UnitsFound::Geographic);
        assert!(matches!(
            units_from_geokeys(&[(1024, 3)]),
            UnitsFound::Undetermined(_)
        ));
        // WKT naming only its EPSG code.
        let UnitsFound::Units(u) =
            units_from_wkt(r#"PROJCS["RGF93 / Lambert-93",AUTHORITY["EPSG","2154"]]"#)
        else {
            panic!()
        };
        assert_eq!(u.horizontal.metres, 1.0);
        let UnitsFound::Units(u) = units_from_wkt(r#"PROJCRS["x",ID["EPSG",32633]]"#) else {
            panic!()
        };
        assert_eq!(u.horizontal.metres, 1.0);
        assert!(matches!(
            units_from_wkt(r#"PROJCRS["x",ID["EPSG",9999]]"#),
            UnitsFound::Undetermined(w) if w.contains("9999")
        ));
    }

    #[test]
    fn wkt2_feet_and_the_autzen_wkt1() {
        let autzen = r#"PROJCS["NAD_1983_HARN_Lambert_Conformal_Conic",GEOGCS["GCS_North_American_1983_HARN",DATUM["NAD83_High_Accuracy_Regional_Network",SPHEROID["GRS_1980",6378137,298.257222101,AUTHORITY["EPSG","7019"]],AUTHORITY["EPSG","6152"]],PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]],PROJECTION["Lambert_Conformal_Conic_2SP"],PARAMETER["standard_parallel_1",43],PARAMETER["standard_parallel_2",45.5],PARAMETER["latitude_of_origin",41.75],PARAMETER["central_meridian",-120.5],PARAMETER["false_easting",1312335.958005249],PARAMETER["false_northing",0],UNIT["foot",0.3048,AUTHORITY["EPSG","9002"]]]"#;
        let UnitsFound::Units(u) = units_from_wkt(autzen) else {
            panic!()
        };
        assert!(u.horizontal.same_length(&LengthUnit::foot()));
        let wkt2 = r#"PROJCRS["NAD83 / Oregon GIC Lambert (ft)",BASEGEOGCRS["NAD83",DATUM["North American Datum 1983",ELLIPSOID["GRS 1980",6378137,298.257222101,LENGTHUNIT["metre",1]]]],CONVERSION["x",METHOD["Lambert Conic Conformal (2SP)"],PARAMETER["Easting at false origin",1312335.958,LENGTHUNIT["foot",0.3048]]],CS[Cartesian,2],AXIS["easting (X)",east,ORDER[1],LENGTHUNIT["foot",0.3048]],AXIS["northing (Y)",north,ORDER[2],LENGTHUNIT["foot",0.3048]],ID["EPSG",2992]]"#;
        let UnitsFound::Units(u) = units_from_wkt(wkt2) else {
            panic!()
        };
        assert!(u.horizontal.same_length(&LengthUnit::foot()), "{u:?}");
    }
}
