//! Validation of headers read from shared memory or files. Never panics: every
//! field a consumer relies on (version, flags, geometry, rectangle, lengths) is checked.

use crate::cost_update::{cost_flags, CostUpdateHeader};
use crate::increment::{increment_flags, MapIncrementHeader};
use crate::route::{route_flags, RouteEvent, RouteHeader, RouteOutcome};
use crate::PROTOCOL_VERSION;

/// Largest grid (cells) a header may describe, so untrusted input cannot demand
/// unbounded memory: 4 Mi cells (e.g. 2048 × 2048, 410 × 410 m at 0.2 m) keep the
/// map at ~70 MB and costd's eight-heading field at ~1.2 GB. `terrain::grid::MAX_CELLS`
/// is this value.
pub const MAX_GRID_CELLS: usize = 4 * 1024 * 1024;

/// Smallest accepted cell size, m. Vehicle stencils scale with (body / resolution)²,
/// so a hostile tiny resolution would stall costd.
pub const MIN_RESOLUTION_M: f32 = 0.01;

/// Largest accepted cell size, m.
pub const MAX_RESOLUTION_M: f32 = 10.0;

/// Why a received header (with its payload length) is not valid protocol v1.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HeaderError {
    /// `schema_version` differs from [`PROTOCOL_VERSION`].
    #[error("schema_version is {found}, expected {expected}")]
    SchemaVersion {
        /// Found.
        found: u32,
        /// Expected.
        expected: u32,
    },
    /// Flag bits undefined in v1.
    #[error("flags {flags:#x} have bits undefined in protocol v1 (known {known:#x})")]
    UnknownFlags {
        /// Flags found.
        flags: u32,
        /// Bits defined.
        known: u32,
    },
    /// Origin or resolution not finite/positive, empty or oversized grid.
    #[error("invalid grid geometry: {0}")]
    Geometry(String),
    /// The rectangle (patch) reaches outside the grid.
    #[error("rectangle at ({i0},{j0}) of {w}×{h} cells lies outside the {width}×{height} grid")]
    RectOutsideGrid {
        /// First column.
        i0: u32,
        /// First row.
        j0: u32,
        /// Width.
        w: u32,
        /// Height.
        h: u32,
        /// Grid width.
        width: u32,
        /// Grid height.
        height: u32,
    },
    /// The payload length (elements) differs from what the header announces.
    #[error("payload has {len} elements, header needs {need}")]
    PayloadLength {
        /// Elements present.
        len: usize,
        /// Elements needed.
        need: usize,
    },
    /// An enum field holds an unknown code.
    #[error("field {field} holds unknown code {code}")]
    UnknownCode {
        /// Field name.
        field: &'static str,
        /// Code found.
        code: u32,
    },
}

fn version(found: u32) -> Result<(), HeaderError> {
    if found == PROTOCOL_VERSION {
        Ok(())
    } else {
        Err(HeaderError::SchemaVersion {
            found,
            expected: PROTOCOL_VERSION,
        })
    }
}

fn flags(flags: u32, known: u32) -> Result<(), HeaderError> {
    if flags & !known == 0 {
        Ok(())
    } else {
        Err(HeaderError::UnknownFlags { flags, known })
    }
}

/// Checks a grid geometry: finite origin, finite positive resolution, non-empty,
/// at most [`MAX_GRID_CELLS`] cells.
pub fn check_geometry(
    origin_x_m: f64,
    origin_y_m: f64,
    resolution_m: f32,
    width: u32,
    height: u32,
) -> Result<(), HeaderError> {
    let max = crate::bounds::MAX_COORD_M;
    if !(origin_x_m.is_finite() && origin_y_m.is_finite())
        || origin_x_m.abs() > max
        || origin_y_m.abs() > max
    {
        return Err(HeaderError::Geometry(format!(
            "origin ({origin_x_m}, {origin_y_m}) m must be finite and within ±{max} m"
        )));
    }
    if !(resolution_m.is_finite() && (MIN_RESOLUTION_M..=MAX_RESOLUTION_M).contains(&resolution_m))
    {
        return Err(HeaderError::Geometry(format!(
            "resolution_m {resolution_m} must be in [{MIN_RESOLUTION_M}, {MAX_RESOLUTION_M}] m"
        )));
    }
    let cells = (width as usize).saturating_mul(height as usize);
    if cells == 0 || cells > MAX_GRID_CELLS {
        return Err(HeaderError::Geometry(format!(
            "{width}×{height} cells (must be between 1 and {MAX_GRID_CELLS} cells)"
        )));
    }
    Ok(())
}

fn rect(i0: u32, j0: u32, w: u32, h: u32, width: u32, height: u32) -> Result<usize, HeaderError> {
    let inside = u64::from(i0) + u64::from(w) <= u64::from(width)
        && u64::from(j0) + u64::from(h) <= u64::from(height);
    if !inside && w > 0 && h > 0 {
        return Err(HeaderError::RectOutsideGrid {
            i0,
            j0,
            w,
            h,
            width,
            height,
        });
    }
    Ok((w as usize).saturating_mul(h as usize))
}

fn length(len: usize, need: usize) -> Result<(), HeaderError> {
    if len == need {
        Ok(())
    } else {
        Err(HeaderError::PayloadLength { len, need })
    }
}

/// Version, flags (against `known`) and geometry: the checks of the grid prefix
/// (bytes 0–67, [`crate::header`]) that the map and cost headers share.
macro_rules! check_grid_prefix {
    ($h:expr, $known:expr) => {
        version($h.schema_version)?;
        flags($h.flags, $known)?;
        check_geometry(
            $h.origin_x_m,
            $h.origin_y_m,
            $h.resolution_m,
            $h.width,
            $h.height,
        )?;
    };
}

/// Checks a map increment (or map snapshot response) header against its payload
/// length in cells.
pub fn check_increment(h: &MapIncrementHeader, payload_len: usize) -> Result<(), HeaderError> {
    check_grid_prefix!(h, increment_flags::ALL);
    let need = rect(
        h.patch_i0, h.patch_j0, h.patch_w, h.patch_h, h.width, h.height,
    )?;
    length(payload_len, need)
}

/// Checks a cost update (or cost snapshot response) header against its payload
/// length in cells. A FULL update must cover the whole grid.
pub fn check_cost_update(h: &CostUpdateHeader, payload_len: usize) -> Result<(), HeaderError> {
    check_grid_prefix!(h, cost_flags::ALL);
    let need = rect(h.rect_i0, h.rect_j0, h.rect_w, h.rect_h, h.width, h.height)?;
    let whole = h.rect_i0 == 0 && h.rect_j0 == 0 && h.rect_w == h.width && h.rect_h == h.height;
    if h.flags & cost_flags::FULL != 0 && !whole {
        return Err(HeaderError::Geometry(format!(
            "FULL update rectangle ({},{}) {}×{} does not cover the {}×{} grid",
            h.rect_i0, h.rect_j0, h.rect_w, h.rect_h, h.width, h.height
        )));
    }
    if h.flags & cost_flags::SNAPSHOT_DUE != 0 && (need != 0 || h.flags & cost_flags::FULL != 0) {
        return Err(HeaderError::Geometry(format!(
            "SNAPSHOT_DUE update with flags {:#x} and a {}×{} rectangle (must be header only, not FULL)",
            h.flags, h.rect_w, h.rect_h
        )));
    }
    length(payload_len, need)
}

/// Checks a route header: version, flags, event and outcome codes, and
/// `sample_count` against the payload length.
pub fn check_route(h: &RouteHeader, payload_len: usize) -> Result<(), HeaderError> {
    version(h.schema_version)?;
    flags(h.flags, route_flags::ALL)?;
    if RouteEvent::from_code(h.event).is_none() {
        return Err(HeaderError::UnknownCode {
            field: "event",
            code: h.event,
        });
    }
    if RouteOutcome::from_code(h.outcome).is_none() {
        return Err(HeaderError::UnknownCode {
            field: "outcome",
            code: h.outcome,
        });
    }
    length(payload_len, h.sample_count as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inc() -> MapIncrementHeader {
        MapIncrementHeader {
            schema_version: 1,
            resolution_m: 0.2,
            width: 10,
            height: 5,
            patch_i0: 8,
            patch_j0: 3,
            patch_w: 2,
            patch_h: 2,
            ..Default::default()
        }
    }

    #[test]
    fn increment_checks() {
        assert_eq!(check_increment(&inc(), 4), Ok(()));
        assert!(matches!(
            check_increment(&inc(), 3),
            Err(HeaderError::PayloadLength { len: 3, need: 4 })
        ));
        let mut h = inc();
        h.patch_w = 3;
        assert!(matches!(
            check_increment(&h, 6),
            Err(HeaderError::RectOutsideGrid { .. })
        ));
        let mut h = inc();
        h.patch_i0 = u32::MAX;
        assert!(check_increment(&h, 4).is_err());
        let mut h = inc();
        h.resolution_m = f32::NAN;
        assert!(matches!(
            check_increment(&h, 4),
            Err(HeaderError::Geometry(_))
        ));
        let mut h = inc();
        h.width = u32::MAX;
        h.height = u32::MAX;
        assert!(matches!(
            check_increment(&h, 4),
            Err(HeaderError::Geometry(_))
        ));
        let mut h = inc();
        h.flags = 0x80;
        assert!(matches!(
            check_increment(&h, 4),
            Err(HeaderError::UnknownFlags { .. })
        ));
        let mut h = inc();
        h.schema_version = 2;
        assert!(matches!(
            check_increment(&h, 4),
            Err(HeaderError::SchemaVersion { .. })
        ));
    }

    #[test]
    fn cost_full_must_cover_grid() {
        let mut h = CostUpdateHeader {
            schema_version: 1,
            flags: cost_flags::FULL,
            resolution_m: 0.2,
            width: 4,
            height: 3,
            rect_w: 4,
            rect_h: 3,
            ..Default::default()
        };
        assert_eq!(check_cost_update(&h, 12), Ok(()));
        h.rect_h = 2;
        assert!(check_cost_update(&h, 8).is_err());
        h.flags = 0;
        assert_eq!(check_cost_update(&h, 8), Ok(()));
        h.rect_w = 0;
        assert_eq!(check_cost_update(&h, 0), Ok(()));
    }

    #[test]
    fn a_snapshot_due_update_is_header_only() {
        let mut h = CostUpdateHeader {
            schema_version: 1,
            flags: cost_flags::RESYNC | cost_flags::SNAPSHOT_DUE,
            resolution_m: 0.2,
            width: 4,
            height: 3,
            ..Default::default()
        };
        assert_eq!(check_cost_update(&h, 0), Ok(()));
        // With cells, or as a FULL field: invalid.
        h.rect_w = 1;
        h.rect_h = 1;
        assert!(check_cost_update(&h, 1).is_err());
        h.flags |= cost_flags::FULL;
        h.rect_w = 4;
        h.rect_h = 3;
        assert!(check_cost_update(&h, 12).is_err());
        // docs/ipc.md §4.3: the marker carries the map's geometry; an all-zero
        // geometry (as in "no field yet") is invalid, and an empty rectangle is
        // valid at any position.
        let zero = CostUpdateHeader {
            schema_version: 1,
            flags: cost_flags::RESYNC | cost_flags::SNAPSHOT_DUE,
            ..Default::default()
        };
        assert!(check_cost_update(&zero, 0).is_err());
        h.flags = cost_flags::RESYNC | cost_flags::SNAPSHOT_DUE;
        (h.rect_i0, h.rect_j0, h.rect_w, h.rect_h) = (9, 9, 0, 0);
        assert_eq!(check_cost_update(&h, 0), Ok(()));
    }

    #[test]
    fn route_codes_are_checked() {
        let mut h = RouteHeader {
            schema_version: 1,
            event: RouteEvent::Planned.code(),
            outcome: RouteOutcome::Reached.code(),
            sample_count: 2,
            ..Default::default()
        };
        assert_eq!(check_route(&h, 2), Ok(()));
        assert!(check_route(&h, 1).is_err());
        h.event = 0;
        assert!(matches!(
            check_route(&h, 2),
            Err(HeaderError::UnknownCode { field: "event", .. })
        ));
        h.event = 6;
        h.outcome = 8;
        assert!(matches!(
            check_route(&h, 2),
            Err(HeaderError::UnknownCode {
                field: "outcome",
                ..
            })
        ));
    }
}
