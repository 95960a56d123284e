//! Registered points: the input of fusion.

/// What a point's class label says about its cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PointLabel {
    /// No label: geometry only.
    #[default]
    Unlabelled,
    /// A vote for this surface (catalogue ID, 1 to `terrain::map::MAX_SURFACE_ID`;
    /// 0 and larger IDs count as no label).
    Surface(u8),
    /// Obstruction evidence (a building, a tree, a post): a vote against every
    /// surface and towards the source obstruction flag.
    Obstruction,
}

/// One registered return in the map frame (x east, y north, z up), metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// z, m.
    pub z_m: f64,
    /// The class label, if any.
    pub label: PointLabel,
}

impl Point {
    /// An unlabelled point.
    pub fn new(x_m: f64, y_m: f64, z_m: f64) -> Self {
        Self {
            x_m,
            y_m,
            z_m,
            label: PointLabel::Unlabelled,
        }
    }

    /// A point with a label.
    pub fn labelled(x_m: f64, y_m: f64, z_m: f64, label: PointLabel) -> Self {
        Self {
            x_m,
            y_m,
            z_m,
            label,
        }
    }
}
