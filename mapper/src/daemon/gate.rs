//! Sensor-range gating (the replayer's and the mapper's `--sensor-range-m R`,
//! docs/design.md "Vehicle progress"): with a vehicle on `vctp/vehicle/pose`, an
//! increment stands for what the vehicle's sensors see, so it is published only once
//! the vehicle is within R of its patch. Pure: the caller supplies the vehicle's
//! position and the schedule.
//!
//! Recorded increment k (not yet published) is **ready** when (a) its recorded time
//! has come, (b) the vehicle lies within R of its patch rectangle — or, before the
//! first pose, k starts a new map (a planner needs a map to give the vehicle its
//! first route, else both wait for ever) — and (c) every earlier increment whose
//! patch overlaps k's, or that starts a new map, is published, and k starts a new
//! map only when everything before it is published (so each consumer builds the
//! recorded map wherever patches overlap). Ready increments go out in recorded
//! order; each gets the next `seq`.

use ipc_types::{increment_flags, MapIncrementHeader};

/// A patch in cells: first column, first row, width, height.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Cells {
    i0: u32,
    j0: u32,
    w: u32,
    h: u32,
}

impl Cells {
    fn overlaps(&self, o: &Cells) -> bool {
        let (a0, a1) = (u64::from(self.i0), u64::from(self.i0) + u64::from(self.w));
        let (b0, b1) = (u64::from(o.i0), u64::from(o.i0) + u64::from(o.w));
        let (c0, c1) = (u64::from(self.j0), u64::from(self.j0) + u64::from(self.h));
        let (d0, d1) = (u64::from(o.j0), u64::from(o.j0) + u64::from(o.h));
        a0 < b1 && b0 < a1 && c0 < d1 && d0 < c1
    }
}

/// One recorded increment as the gate sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    cells: Cells,
    /// Patch rectangle in the map frame, m: (x0, y0, x1, y1).
    rect_m: (f64, f64, f64, f64),
    new_map: bool,
    published: bool,
}

/// Distance from (x, y) to the rectangle (x0, y0, x1, y1), m (0 inside).
pub fn distance_to_rect_m(x: f64, y: f64, rect: (f64, f64, f64, f64)) -> f64 {
    let dx = (rect.0 - x).max(0.0).max(x - rect.2);
    let dy = (rect.1 - y).max(0.0).max(y - rect.3);
    dx.hypot(dy)
}

/// Which increments may be published, given where the vehicle is.
#[derive(Debug, Clone)]
pub struct Gate {
    entries: Vec<Entry>,
    range_m: f64,
}

impl Gate {
    /// A gate over the recorded headers with sensor range `range_m`.
    pub fn new<'a>(
        headers: impl IntoIterator<Item = &'a MapIncrementHeader>,
        range_m: f64,
    ) -> Self {
        let entries = headers
            .into_iter()
            .map(|h| {
                let r = f64::from(h.resolution_m);
                let x0 = h.origin_x_m + f64::from(h.patch_i0) * r;
                let y0 = h.origin_y_m + f64::from(h.patch_j0) * r;
                Entry {
                    cells: Cells {
                        i0: h.patch_i0,
                        j0: h.patch_j0,
                        w: h.patch_w,
                        h: h.patch_h,
                    },
                    rect_m: (
                        x0,
                        y0,
                        x0 + f64::from(h.patch_w) * r,
                        y0 + f64::from(h.patch_h) * r,
                    ),
                    new_map: h.flags & increment_flags::NEW_MAP != 0,
                    published: false,
                }
            })
            .collect();
        Self { entries, range_m }
    }

    /// Whether every increment is published.
    pub fn done(&self) -> bool {
        self.entries.iter().all(|e| e.published)
    }

    /// Marks increment `k` published.
    pub fn mark_published(&mut self, k: usize) {
        if let Some(e) = self.entries.get_mut(k) {
            e.published = true;
        }
    }

    /// Whether increment `k` is published.
    pub fn is_published(&self, k: usize) -> bool {
        self.entries.get(k).is_some_and(|e| e.published)
    }

    /// Distance from `vehicle_xy_m` to increment `k`'s patch, m.
    pub fn distance_m(&self, k: usize, vehicle_xy_m: (f64, f64)) -> Option<f64> {
        self.entries
            .get(k)
            .map(|e| distance_to_rect_m(vehicle_xy_m.0, vehicle_xy_m.1, e.rect_m))
    }

    /// Whether increment `k` is in sensor range of `vehicle_xy_m`.
    pub fn in_range(&self, k: usize, vehicle_xy_m: (f64, f64)) -> bool {
        self.distance_m(k, vehicle_xy_m)
            .is_some_and(|d| d <= self.range_m)
    }

    /// The first ready increment (see the module docs), if any, with the vehicle
    /// at `vehicle_xy_m` (`None`: no pose yet); `due(k)` says whether increment k's
    /// recorded time has come.
    pub fn next_ready(
        &self,
        vehicle_xy_m: Option<(f64, f64)>,
        due: impl Fn(usize) -> bool,
    ) -> Option<usize> {
        for (k, e) in self.entries.iter().enumerate() {
            if e.published {
                continue;
            }
            let blocked = self.entries[..k]
                .iter()
                .any(|p| !p.published && (p.new_map || e.new_map || p.cells.overlaps(&e.cells)));
            let seen = match vehicle_xy_m {
                Some(xy) => self.in_range(k, xy),
                None => e.new_map,
            };
            if !blocked && due(k) && seen {
                return Some(k);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 100 × 20 cell grid at 0.5 m; increment k covers columns [i0, i0 + w).
    fn header(i0: u32, w: u32, new_map: bool) -> MapIncrementHeader {
        MapIncrementHeader {
            flags: if new_map { increment_flags::NEW_MAP } else { 0 },
            resolution_m: 0.5,
            width: 100,
            height: 20,
            patch_i0: i0,
            patch_w: w,
            patch_h: 20,
            ..MapIncrementHeader::default()
        }
    }

    #[test]
    fn distance_to_a_rectangle() {
        let r = (0.0, 0.0, 2.0, 1.0);
        assert_eq!(distance_to_rect_m(1.0, 0.5, r), 0.0);
        assert_eq!(distance_to_rect_m(5.0, 0.5, r), 3.0);
        assert!((distance_to_rect_m(5.0, 5.0, r) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn a_reveal_waits_for_the_vehicle_and_for_the_bands_under_it() {
        // 0: new map x < 10 m; 1..4: 10 m bands; 5: a block at x = 22–24 m.
        let hs = [
            header(0, 20, true),
            header(20, 20, false),
            header(40, 20, false),
            header(60, 20, false),
            header(80, 20, false),
            header(44, 4, false),
        ];
        let mut g = Gate::new(hs.iter(), 8.0);
        let always = |_| true;
        assert_eq!(g.next_ready(Some((2.0, 5.0)), always), Some(0));
        g.mark_published(0);
        // At x = 5 m: band 1 (10–20 m) is 5 m away; nothing else within 8 m.
        assert_eq!(g.next_ready(Some((5.0, 5.0)), always), Some(1));
        g.mark_published(1);
        assert_eq!(g.next_ready(Some((5.0, 5.0)), always), None);
        // At x = 15 m: band 2 (20–30 m) is in range; the block (22–24 m) too, but
        // it overlaps band 2, which goes first.
        assert_eq!(g.next_ready(Some((15.0, 5.0)), always), Some(2));
        g.mark_published(2);
        assert_eq!(g.next_ready(Some((15.0, 5.0)), always), Some(5));
        g.mark_published(5);
        // The far bands follow as the vehicle drives on; not before.
        assert_eq!(g.next_ready(Some((15.0, 5.0)), always), None);
        assert_eq!(g.next_ready(Some((25.0, 5.0)), always), Some(3));
        g.mark_published(3);
        assert_eq!(g.next_ready(Some((35.0, 5.0)), always), Some(4));
        g.mark_published(4);
        assert!(g.done());
    }

    #[test]
    fn nothing_before_the_new_map_and_nothing_before_its_time() {
        let hs = [header(0, 20, true), header(20, 20, false)];
        let g = Gate::new(hs.iter(), 100.0);
        assert_eq!(g.next_ready(Some((0.0, 0.0)), |k| k == 1), None);
        assert_eq!(g.next_ready(Some((0.0, 0.0)), |_| true), Some(0));
    }

    /// Before the first pose only what starts a new map goes out (and only at its
    /// time), so a vehicle waiting for its first route gets one; everything else
    /// waits for the vehicle.
    #[test]
    fn before_the_first_pose_only_the_new_map_is_ready() {
        let hs = [
            header(0, 20, true),
            header(0, 4, false),
            header(20, 20, false),
            header(0, 100, true),
        ];
        let mut g = Gate::new(hs.iter(), 100.0);
        assert_eq!(g.next_ready(None, |k| k != 0), None);
        assert_eq!(g.next_ready(None, |_| true), Some(0));
        g.mark_published(0);
        assert_eq!(g.next_ready(None, |_| true), None);
        assert_eq!(g.next_ready(Some((1.0, 1.0)), |_| true), Some(1));
        g.mark_published(1);
        g.mark_published(2);
        // A later new map starts a new map: ready without a pose too.
        assert_eq!(g.next_ready(None, |_| true), Some(3));
    }
}
