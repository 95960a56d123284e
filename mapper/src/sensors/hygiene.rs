//! Sensor hygiene (docs/design.md §13 "Sensor hygiene"): which returns of a scan are
//! kept, one rule for ROS 2 bags ([`super::ros2`]) and live points ([`super::live`]).
//! Pure: no I/O.
//!
//! Every return is judged in the **sensor frame**, before its transform, and gets
//! exactly one verdict, tried in this order: **non-finite** (x, y or z); **zero**
//! (x = y = z = 0 exactly: organized clouds mark a missing return so, even with
//! `is_dense = true`); **self box** (inside an axis-aligned box around the vehicle's
//! body, in the sensor frame or a body frame such as `base_link`, the caller supplying
//! the sensor → box-frame transform: the bag's tf or the file's `sensor_pose`);
//! **min range** / **max range** from the sensor origin. A crop rectangle in map
//! metres ([`Crop`]) is judged after the transform. Dropped returns are counted per
//! cause ([`DropCounts`]), never an error. The self-box file, field by field:
//! `config/self_box_husky.toml`.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

/// The default minimum range when a self box is given and neither its file nor
/// `--min-range` sets one, m: the near field of a vehicle-mounted lidar (its mount,
/// the body just outside the box).
pub const SELF_BOX_DEFAULT_MIN_RANGE_M: f64 = 1.0;

/// The largest range limit accepted, m.
pub const MAX_RANGE_LIMIT_M: f64 = 10_000.0;

/// The largest |coordinate| of a self box or sensor pose, m.
const MAX_BOX_M: f64 = 100.0;

/// Why hygiene parameters are unusable (the message names the key or flag).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct HygieneError(pub String);

fn bad<T>(msg: String) -> Result<T, HygieneError> {
    Err(HygieneError(msg))
}

/// The frame a self box is given in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BoxFrame {
    /// The cloud's own frame (`frame = "sensor"`).
    Sensor,
    /// A named frame of the vehicle, e.g. `base_link`.
    Named(String),
}

/// An axis-aligned box around the vehicle's own body (returns inside are dropped).
#[derive(Debug, Clone, PartialEq)]
pub struct SelfBox {
    /// The frame of the corners.
    pub frame: BoxFrame,
    /// Lower corner, m.
    pub min_m: [f64; 3],
    /// Upper corner, m.
    pub max_m: [f64; 3],
    /// The minimum range to use with this box unless `--min-range` is given, m
    /// (absent from the file: [`SELF_BOX_DEFAULT_MIN_RANGE_M`]).
    pub min_range_m: f64,
    /// The sensor's pose in `frame` (sensor → frame), when the file gives it: used
    /// where no tf connects the two (live points; a bag without that frame).
    pub sensor_pose: Option<Isometry3<f64>>,
}

fn triple(table: &toml::Table, key: &str, what: &str) -> Result<Option<[f64; 3]>, HygieneError> {
    let Some(v) = table.get(key) else {
        return Ok(None);
    };
    let arr = match v.as_array() {
        Some(a) if a.len() == 3 => a,
        _ => {
            return bad(format!(
                "{what}{key} must be an array of 3 numbers, not {v}"
            ))
        }
    };
    let mut out = [0.0; 3];
    for (o, x) in out.iter_mut().zip(arr) {
        *o = match x {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => return bad(format!("{what}{key}: {other} is not a number")),
        };
        if !(o.is_finite() && o.abs() <= MAX_BOX_M) {
            return bad(format!(
                "{what}{key}: {o} is not a finite number of at most {MAX_BOX_M} m"
            ));
        }
    }
    Ok(Some(out))
}

fn unknown_key(table: &toml::Table, known: &[&str], what: &str) -> Result<(), HygieneError> {
    match table.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => bad(format!(
            "unknown key `{what}{k}` (expected {})",
            known.join(", ")
        )),
        None => Ok(()),
    }
}

impl SelfBox {
    /// A box in `frame` with the default minimum range and no sensor pose.
    pub fn new(frame: BoxFrame, min_m: [f64; 3], max_m: [f64; 3]) -> Result<Self, HygieneError> {
        let b = Self {
            frame,
            min_m,
            max_m,
            min_range_m: SELF_BOX_DEFAULT_MIN_RANGE_M,
            sensor_pose: None,
        };
        b.validate()?;
        Ok(b)
    }

    fn validate(&self) -> Result<(), HygieneError> {
        for axis in 0..3 {
            let (lo, hi) = (self.min_m[axis], self.max_m[axis]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return bad(format!(
                    "min_m[{axis}] = {lo} must be below max_m[{axis}] = {hi}"
                ));
            }
        }
        if !(self.min_range_m.is_finite() && (0.0..=MAX_BOX_M).contains(&self.min_range_m)) {
            return bad(format!(
                "min_range_m = {} must be in [0, {MAX_BOX_M}] m",
                self.min_range_m
            ));
        }
        if let BoxFrame::Named(f) = &self.frame {
            if f.is_empty() {
                return bad("frame must be \"sensor\" or a frame name".to_string());
            }
        }
        Ok(())
    }

    /// Parses a self-box file (the format in the module docs); errors name the key
    /// (the caller adds the file name).
    pub fn from_toml(text: &str) -> Result<Self, HygieneError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| HygieneError(e.to_string()))?;
        unknown_key(
            &table,
            &["frame", "min_m", "max_m", "min_range_m", "sensor_pose"],
            "",
        )?;
        let frame = match table.get("frame") {
            Some(toml::Value::String(s)) if s == "sensor" => BoxFrame::Sensor,
            Some(toml::Value::String(s)) if !s.is_empty() => {
                BoxFrame::Named(s.trim_start_matches('/').to_string())
            }
            Some(other) => {
                return bad(format!(
                    "frame must be \"sensor\" or a frame name such as \"base_link\", not {other}"
                ))
            }
            None => return bad("frame is missing (\"sensor\" or e.g. \"base_link\")".into()),
        };
        let min_m =
            triple(&table, "min_m", "")?.ok_or_else(|| HygieneError("min_m is missing".into()))?;
        let max_m =
            triple(&table, "max_m", "")?.ok_or_else(|| HygieneError("max_m is missing".into()))?;
        let min_range_m = match table.get("min_range_m") {
            None => SELF_BOX_DEFAULT_MIN_RANGE_M,
            Some(toml::Value::Float(f)) => *f,
            Some(toml::Value::Integer(i)) => *i as f64,
            Some(other) => return bad(format!("min_range_m must be a number, not {other}")),
        };
        let sensor_pose = match table.get("sensor_pose") {
            None => None,
            Some(toml::Value::Table(t)) => {
                if frame == BoxFrame::Sensor {
                    return bad("[sensor_pose] makes no sense with frame = \"sensor\"".into());
                }
                unknown_key(t, &["xyz_m", "rpy_deg"], "sensor_pose.")?;
                let xyz = triple(t, "xyz_m", "sensor_pose.")?
                    .ok_or_else(|| HygieneError("sensor_pose.xyz_m is missing".into()))?;
                let rpy = triple(t, "rpy_deg", "sensor_pose.")?.unwrap_or([0.0; 3]);
                let [r, p, y] = rpy.map(f64::to_radians);
                Some(Isometry3::from_parts(
                    Translation3::new(xyz[0], xyz[1], xyz[2]),
                    UnitQuaternion::from_euler_angles(r, p, y),
                ))
            }
            Some(other) => return bad(format!("sensor_pose must be a table, not {other}")),
        };
        let b = Self {
            frame,
            min_m,
            max_m,
            min_range_m,
            sensor_pose,
        };
        b.validate()?;
        Ok(b)
    }

    /// Whether a point given in the box's frame lies inside (bounds included).
    fn contains(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|a| p[a] >= self.min_m[a] && p[a] <= self.max_m[a])
    }
}

/// Range limits from the sensor origin, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeLimits {
    /// Returns nearer than this are dropped (0: off).
    pub min_m: f64,
    /// Returns farther than this are dropped (`f64::INFINITY`: off).
    pub max_m: f64,
}

impl Default for RangeLimits {
    fn default() -> Self {
        Self {
            min_m: 0.0,
            max_m: f64::INFINITY,
        }
    }
}

/// What the user asked for: `--min-range`, `--max-range`, `--self-box`, `--crop`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Hygiene {
    /// `--min-range` (`None`: 0, or the self box's `min_range_m` when a box is given).
    pub min_range_m: Option<f64>,
    /// `--max-range` (`None`: off).
    pub max_range_m: Option<f64>,
    /// `--self-box`.
    pub self_box: Option<SelfBox>,
    /// `--crop`, map frame.
    pub crop: Option<Crop>,
}

impl Hygiene {
    /// The effective range limits, checked (the error names the flag).
    pub fn ranges(&self) -> Result<RangeLimits, HygieneError> {
        let min_m = match (self.min_range_m, &self.self_box) {
            (Some(m), _) => m,
            (None, Some(b)) => b.min_range_m,
            (None, None) => 0.0,
        };
        let max_m = self.max_range_m.unwrap_or(f64::INFINITY);
        if !(min_m.is_finite() && (0.0..=MAX_RANGE_LIMIT_M).contains(&min_m)) {
            return bad(format!(
                "--min-range {min_m}: must be in [0, {MAX_RANGE_LIMIT_M}] m"
            ));
        }
        if self.max_range_m.is_some() && !(max_m > 0.0 && max_m <= MAX_RANGE_LIMIT_M) {
            return bad(format!(
                "--max-range {max_m}: must be in (0, {MAX_RANGE_LIMIT_M}] m"
            ));
        }
        if min_m >= max_m {
            return bad(format!(
                "--min-range {min_m} m must be below --max-range {max_m} m"
            ));
        }
        Ok(RangeLimits { min_m, max_m })
    }

    /// Whether any filter beyond non-finite and zero returns is on.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// The resolved filters of a scan: range limits, self box and crop.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Filters {
    /// Range limits from the sensor origin.
    pub ranges: RangeLimits,
    /// The self box.
    pub self_box: Option<SelfBox>,
    /// The crop rectangle, map frame.
    pub crop: Option<Crop>,
}

impl Hygiene {
    /// The filters these flags describe, checked (the error names the flag).
    pub fn resolve(&self) -> Result<Filters, HygieneError> {
        Ok(Filters {
            ranges: self.ranges()?,
            self_box: self.self_box.clone(),
            crop: self.crop,
        })
    }
}

/// A rectangle in map metres: returns outside it are dropped (after the
/// transform).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crop {
    /// Lower-left x, m.
    pub x0_m: f64,
    /// Lower-left y, m.
    pub y0_m: f64,
    /// Width, m.
    pub width_m: f64,
    /// Height, m.
    pub height_m: f64,
}

impl Crop {
    /// Parses `X0,Y0,W,H` (finite, |v| ≤ 1e7 m, 0 < W, H ≤ 1e5 m); `flag` names
    /// the flag in the error.
    pub fn parse(flag: &str, s: &str) -> Result<Self, HygieneError> {
        let v: Vec<f64> = s
            .split(',')
            .map(|p| {
                p.trim()
                    .parse::<f64>()
                    .map_err(|e| HygieneError(format!("{flag} {s:?}: {p:?}: {e}")))
            })
            .collect::<Result<_, _>>()?;
        let [x0_m, y0_m, width_m, height_m] = v[..] else {
            return bad(format!("{flag} {s:?}: expected X0,Y0,WIDTH_M,HEIGHT_M"));
        };
        if !v.iter().all(|x| x.is_finite() && x.abs() <= 1e7) {
            return bad(format!(
                "{flag} {s:?}: values must be finite and |v| <= 1e7 m"
            ));
        }
        if !(width_m > 0.0 && height_m > 0.0 && width_m <= 1e5 && height_m <= 1e5) {
            return bad(format!(
                "{flag} {s:?}: WIDTH_M and HEIGHT_M must be in (0, 100000]"
            ));
        }
        Ok(Self {
            x0_m,
            y0_m,
            width_m,
            height_m,
        })
    }

    /// Whether (x, y) lies in the rectangle (lower edges included, upper excluded).
    pub fn contains(&self, x_m: f64, y_m: f64) -> bool {
        x_m >= self.x0_m
            && x_m < self.x0_m + self.width_m
            && y_m >= self.y0_m
            && y_m < self.y0_m + self.height_m
    }
}

/// Returns dropped, per cause.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DropCounts {
    /// x, y or z NaN or infinite.
    pub non_finite: u64,
    /// x = y = z = 0 exactly (no return).
    pub zero: u64,
    /// Inside the self box.
    pub self_box: u64,
    /// Nearer than the minimum range.
    pub min_range: u64,
    /// Farther than the maximum range.
    pub max_range: u64,
    /// Outside the crop rectangle.
    pub crop: u64,
}

impl DropCounts {
    /// All dropped returns.
    pub fn total(&self) -> u64 {
        self.non_finite + self.zero + self.self_box + self.min_range + self.max_range + self.crop
    }

    /// Adds `other`'s counts.
    pub fn add(&mut self, other: &DropCounts) {
        self.non_finite += other.non_finite;
        self.zero += other.zero;
        self.self_box += other.self_box;
        self.min_range += other.min_range;
        self.max_range += other.max_range;
        self.crop += other.crop;
    }

    /// Counts one verdict (nothing for [`Verdict::Keep`]).
    pub fn count(&mut self, v: Verdict) {
        match v {
            Verdict::Keep => {}
            Verdict::NonFinite => self.non_finite += 1,
            Verdict::Zero => self.zero += 1,
            Verdict::SelfBox => self.self_box += 1,
            Verdict::MinRange => self.min_range += 1,
            Verdict::MaxRange => self.max_range += 1,
            Verdict::Crop => self.crop += 1,
        }
    }

    /// The non-zero counts as `cause N` items, e.g. `zero 85356, min range 12`
    /// (`none` when nothing was dropped).
    pub fn describe(&self) -> String {
        let items: Vec<String> = [
            ("non-finite", self.non_finite),
            ("zero (no return)", self.zero),
            ("self box", self.self_box),
            ("min range", self.min_range),
            ("max range", self.max_range),
            ("crop", self.crop),
        ]
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(name, n)| format!("{name} {n}"))
        .collect();
        if items.is_empty() {
            "none".to_string()
        } else {
            items.join(", ")
        }
    }
}

/// What happens to one return.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Kept.
    Keep,
    /// Dropped: a coordinate is NaN or infinite.
    NonFinite,
    /// Dropped: (0, 0, 0), the driver's "no return".
    Zero,
    /// Dropped: inside the self box.
    SelfBox,
    /// Dropped: nearer than the minimum range.
    MinRange,
    /// Dropped: farther than the maximum range.
    MaxRange,
    /// Dropped: outside the crop rectangle (map frame).
    Crop,
}

/// The sensor-frame filter of one scan: range limits and the self box with the
/// sensor → box-frame transform at the scan's time.
#[derive(Debug, Clone, PartialEq)]
pub struct PointFilter<'a> {
    ranges: RangeLimits,
    self_box: Option<(&'a SelfBox, Isometry3<f64>)>,
}

impl<'a> PointFilter<'a> {
    /// A filter with `ranges` and, if given, `self_box` whose frame is reached
    /// from the sensor frame by `sensor_to_box` (identity for [`BoxFrame::Sensor`]).
    pub fn new(ranges: RangeLimits, self_box: Option<(&'a SelfBox, Isometry3<f64>)>) -> Self {
        Self { ranges, self_box }
    }

    /// Only non-finite and zero returns dropped.
    pub fn basic() -> Self {
        Self::new(RangeLimits::default(), None)
    }

    /// The verdict on a return at sensor-frame (x, y, z), m (never
    /// [`Verdict::Crop`], which [`Crop::contains`] decides after the transform).
    pub fn judge(&self, x: f64, y: f64, z: f64) -> Verdict {
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return Verdict::NonFinite;
        }
        if x == 0.0 && y == 0.0 && z == 0.0 {
            return Verdict::Zero;
        }
        let p = Point3::new(x, y, z);
        if let Some((b, pose)) = &self.self_box {
            if b.contains(&(pose * p)) {
                return Verdict::SelfBox;
            }
        }
        let r2 = x * x + y * y + z * z;
        let min = self.ranges.min_m;
        if min > 0.0 && r2 < min * min {
            return Verdict::MinRange;
        }
        let max = self.ranges.max_m;
        if max.is_finite() && r2 > max * max {
            return Verdict::MaxRange;
        }
        Verdict::Keep
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const HUSKY: &str = include_str!("../../../config/self_box_husky.toml");

    #[test]
    fn verdicts_in_order() {
        let b = SelfBox::new(BoxFrame::Sensor, [-1.0, -0.5, -1.0], [0.2, 0.5, 0.1]).unwrap();
        let f = PointFilter::new(
            RangeLimits {
                min_m: 0.5,
                max_m: 50.0,
            },
            Some((&b, Isometry3::identity())),
        );
        assert_eq!(f.judge(f64::NAN, 0.0, 0.0), Verdict::NonFinite);
        assert_eq!(f.judge(1.0, f64::INFINITY, 0.0), Verdict::NonFinite);
        assert_eq!(f.judge(0.0, 0.0, 0.0), Verdict::Zero);
        assert_eq!(f.judge(-0.0, 0.0, 0.0), Verdict::Zero);
        // Near the origin but inside the box: the box wins (it is tried first).
        assert_eq!(f.judge(0.1, 0.0, 0.0), Verdict::SelfBox);
        assert_eq!(f.judge(0.3, 0.0, 0.0), Verdict::MinRange);
        assert_eq!(f.judge(0.0, 0.0, 1e-9), Verdict::SelfBox);
        assert_eq!(f.judge(0.0, 0.0, 0.3), Verdict::MinRange);
        assert_eq!(f.judge(30.0, 40.0, 0.1), Verdict::MaxRange);
        assert_eq!(f.judge(3.0, 4.0, 0.0), Verdict::Keep);
        // A tiny non-zero return is not a zero.
        let basic = PointFilter::basic();
        assert_eq!(basic.judge(1e-30, 0.0, 0.0), Verdict::Keep);
    }

    #[test]
    fn box_in_a_body_frame_uses_the_sensor_pose() {
        // Sensor 0.5 m above base_link: a box z ∈ [-0.2, 0.3] in base_link is
        // z ∈ [-0.7, -0.2] in the sensor frame.
        let b = SelfBox::new(
            BoxFrame::Named("base_link".into()),
            [-0.5, -0.35, -0.2],
            [0.5, 0.35, 0.3],
        )
        .unwrap();
        let pose = Isometry3::translation(0.0, 0.0, 0.5);
        let f = PointFilter::new(RangeLimits::default(), Some((&b, pose)));
        assert_eq!(f.judge(0.4, 0.0, -0.5), Verdict::SelfBox);
        assert_eq!(f.judge(0.4, 0.0, -0.1), Verdict::Keep);
        assert_eq!(f.judge(0.6, 0.0, -0.5), Verdict::Keep);
    }

    #[test]
    fn counts_and_description() {
        let mut c = DropCounts::default();
        assert_eq!(c.describe(), "none");
        for v in [Verdict::Zero, Verdict::Zero, Verdict::Crop, Verdict::Keep] {
            c.count(v);
        }
        assert_eq!(c.total(), 3);
        assert_eq!(c.describe(), "zero (no return) 2, crop 1");
        let mut d = c;
        d.add(&c);
        assert_eq!(d.zero, 4);
    }

    #[test]
    fn ranges_default_and_bounds() {
        let mut h = Hygiene::default();
        assert_eq!(h.ranges().unwrap(), RangeLimits::default());
        h.self_box = Some(SelfBox::from_toml(HUSKY).unwrap());
        assert_eq!(h.ranges().unwrap().min_m, 1.0);
        h.min_range_m = Some(0.0);
        assert_eq!(h.ranges().unwrap().min_m, 0.0);
        h.max_range_m = Some(0.0);
        assert!(h.ranges().unwrap_err().0.contains("--max-range"));
        h.max_range_m = Some(5.0);
        h.min_range_m = Some(6.0);
        assert!(h.ranges().unwrap_err().0.contains("--min-range"));
        h.min_range_m = Some(f64::NAN);
        assert!(h.ranges().unwrap_err().0.contains("--min-range"));
    }

    #[test]
    fn self_box_files() {
        let b = SelfBox::from_toml(HUSKY).unwrap();
        assert_eq!(b.frame, BoxFrame::Named("base_link".into()));
        assert!(b.sensor_pose.is_some());
        let e = |t: &str| SelfBox::from_toml(t).unwrap_err().0;
        assert!(e("frame = \"sensor\"\nmin_m = [0, 0, 0]").contains("max_m"));
        assert!(e("frame = \"sensor\"\nmin_m = [1, 0, 0]\nmax_m = [0, 1, 1]").contains("min_m[0]"));
        assert!(e("frame = \"sensor\"\nmin_m = [0, 0]\nmax_m = [1, 1, 1]").contains("3 numbers"));
        assert!(e("frame = 3\nmin_m = [0, 0, 0]\nmax_m = [1, 1, 1]").contains("frame"));
        assert!(
            e("frame = \"sensor\"\nmin_m = [0, 0, 0]\nmax_m = [1, 1, 1]\nsize = 2")
                .contains("`size`")
        );
        assert!(e("frame = \"sensor\"\nmin_m = [0, 0, 0]\nmax_m = [1, 1, 1e9]").contains("max_m"));
        assert!(e("frame = \"sensor\"\nmin_m = [0, 0, 0]\nmax_m = [1, 1, 1]\n[sensor_pose]\nxyz_m = [0, 0, 0]")
            .contains("sensor_pose"));
        let ok = SelfBox::from_toml(
            "frame = \"sensor\"\nmin_m = [0, 0, 0]\nmax_m = [1, 1, 1]\nmin_range_m = 0",
        )
        .unwrap();
        assert_eq!((ok.frame, ok.min_range_m), (BoxFrame::Sensor, 0.0));
    }

    #[test]
    fn crop_flag() {
        let c = Crop::parse("--crop", "-2,1.5,8,6").unwrap();
        assert!(c.contains(-2.0, 1.5) && c.contains(5.9, 7.4));
        assert!(!c.contains(6.0, 2.0) && !c.contains(0.0, 7.5));
        for s in ["", "1,2,3", "nan,0,1,1", "0,0,0,1", "0,0,1,-1", "a,0,1,1"] {
            assert!(
                Crop::parse("--crop", s).unwrap_err().0.contains("--crop"),
                "{s}"
            );
        }
    }
}
