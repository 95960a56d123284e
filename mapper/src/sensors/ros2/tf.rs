//! A tf2-style transform buffer built from a bag's `/tf` and `/tf_static`:
//! every frame has one parent; static edges hold at all times, dynamic edges are
//! interpolated between the two samples that bracket the lookup time (lerp of
//! the translation, slerp of the rotation, as tf2 does) and are never
//! extrapolated. A lookup may *hold* the first or last sample of an edge for a
//! stamp up to a given tolerance outside its samples (`--tf-tolerance`,
//! [`TfBuffer::lookup_within`]); the hold is reported, with how far the held edge
//! moves over that span ([`TfBuffer::drift`]). Pure.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use std::collections::BTreeMap;

use super::cdr;

/// Why a transform cannot be added or looked up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TfError {
    /// A transform's numbers are unusable.
    #[error("transform {parent} -> {child}: {problem}")]
    Invalid {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
        /// What is wrong.
        problem: String,
    },
    /// A frame was given two different parents.
    #[error("frame {child} has two parents, {first} and {second} (tf needs a tree)")]
    TwoParents {
        /// Child frame.
        child: String,
        /// Parent seen first.
        first: String,
        /// The other parent.
        second: String,
    },
    /// An edge was published both on `/tf` and on `/tf_static`.
    #[error("transform {parent} -> {child} is published both on /tf and on /tf_static")]
    StaticAndDynamic {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
    },
    /// Following parents from a frame loops.
    #[error("the tf tree has a cycle through frame {0}")]
    Cycle(String),
    /// The two frames are not connected.
    #[error("no transform path between frames {target} and {from}")]
    NotConnected {
        /// Target frame.
        target: String,
        /// Source frame.
        from: String,
    },
    /// The lookup time is outside the samples of a dynamic edge.
    #[error(
        "transform {parent} -> {child} is known from {first_ns} to {last_ns} ns, not at {stamp_ns} ns (no extrapolation)"
    )]
    Extrapolation {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
        /// Lookup time, ns.
        stamp_ns: u64,
        /// First sample, ns.
        first_ns: u64,
        /// Last sample, ns.
        last_ns: u64,
    },
    /// The frame appears in no transform.
    #[error("frame {0} is not in the tf tree (frames: {1})")]
    UnknownFrame(String, String),
}

#[derive(Debug, Clone, Default)]
struct Edge {
    parent: String,
    is_static: bool,
    /// (stamp, child pose in parent); static edges keep only the newest.
    samples: Vec<(u64, Isometry3<f64>)>,
}

/// A dynamic edge whose end sample was held for a lookup outside its samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Held {
    /// Parent frame of the edge.
    pub parent: String,
    /// Child frame of the edge.
    pub child: String,
    /// How far the stamp is from the held sample, ns.
    pub gap_ns: u64,
    /// The stamp is before the first sample (else after the last).
    pub before_first: bool,
}

/// The transforms of a bag.
#[derive(Debug, Clone, Default)]
pub struct TfBuffer {
    /// By child frame.
    edges: BTreeMap<String, Edge>,
    sorted: bool,
}

/// The pose of a `geometry_msgs/Transform` (child in parent), checked finite
/// with a non-zero quaternion (normalised).
pub fn isometry(t: &cdr::Transform) -> Result<Isometry3<f64>, String> {
    let v = t.translation;
    let q = t.rotation;
    if ![v.x, v.y, v.z, q.x, q.y, q.z, q.w]
        .iter()
        .all(|x| x.is_finite())
    {
        return Err("translation or rotation is not finite".to_string());
    }
    let q = Quaternion::new(q.w, q.x, q.y, q.z);
    // Finite components can still have an infinite norm (≥ 1.3e154): normalising
    // would then give the zero quaternion, not a rotation (found by fuzzing).
    if !q.norm().is_finite() {
        return Err("rotation quaternion's norm overflows (components too large)".to_string());
    }
    let rotation = UnitQuaternion::try_new(q, 1e-9)
        .ok_or_else(|| "rotation quaternion has (near) zero norm".to_string())?;
    Ok(Isometry3::from_parts(
        Translation3::new(v.x, v.y, v.z),
        rotation,
    ))
}

impl TfBuffer {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one transform (`is_static`: it came on `/tf_static`).
    pub fn add(&mut self, t: &cdr::TransformStamped, is_static: bool) -> Result<(), TfError> {
        let parent = t.header.frame_id.trim_start_matches('/').to_string();
        let child = t.child_frame_id.trim_start_matches('/').to_string();
        let invalid = |problem: String| TfError::Invalid {
            parent: parent.clone(),
            child: child.clone(),
            problem,
        };
        if parent.is_empty() || child.is_empty() || parent == child {
            return Err(invalid(
                "parent and child must be two non-empty frames".into(),
            ));
        }
        let stamp_ns = t.header.stamp.ns().map_err(|e| invalid(e.to_string()))?;
        let pose = isometry(&t.transform).map_err(invalid)?;
        let edge = self.edges.entry(child.clone()).or_insert_with(|| Edge {
            parent: parent.clone(),
            is_static,
            samples: Vec::new(),
        });
        if edge.parent != parent {
            return Err(TfError::TwoParents {
                child,
                first: edge.parent.clone(),
                second: parent,
            });
        }
        if edge.is_static != is_static {
            return Err(TfError::StaticAndDynamic { parent, child });
        }
        if is_static {
            // tf2: the newest static transform replaces the older.
            if edge.samples.first().is_none_or(|(s, _)| *s <= stamp_ns) {
                edge.samples = vec![(stamp_ns, pose)];
            }
        } else {
            edge.samples.push((stamp_ns, pose));
            self.sorted = false;
        }
        Ok(())
    }

    /// Sorts dynamic samples by time (stable: of equal stamps the later wins).
    fn sort(&mut self) {
        if self.sorted {
            return;
        }
        for e in self.edges.values_mut() {
            e.samples.sort_by_key(|(s, _)| *s);
            // Keep the last of equal stamps.
            let mut kept: Vec<(u64, Isometry3<f64>)> = Vec::with_capacity(e.samples.len());
            for s in e.samples.drain(..) {
                match kept.last_mut() {
                    Some(last) if last.0 == s.0 => *last = s,
                    _ => kept.push(s),
                }
            }
            e.samples = kept;
        }
        self.sorted = true;
    }

    /// Every frame named by a transform, sorted.
    pub fn frames(&self) -> Vec<String> {
        let mut v: Vec<String> = self.edges.keys().cloned().collect();
        v.extend(self.edges.values().map(|e| e.parent.clone()));
        v.sort();
        v.dedup();
        v
    }

    /// Whether `frame` is named by any transform.
    pub fn has_frame(&self, frame: &str) -> bool {
        self.edges.contains_key(frame) || self.edges.values().any(|e| e.parent == frame)
    }

    /// The frames with no parent (roots of the tf forest), sorted.
    pub fn roots(&self) -> Vec<String> {
        self.frames()
            .into_iter()
            .filter(|f| !self.edges.contains_key(f))
            .collect()
    }

    /// The frames above `frame`, its parent first, up to its root (empty for a
    /// root or a frame no transform names; stops at a cycle).
    pub fn ancestors(&self, frame: &str) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        let mut at = frame;
        while let Some(e) = self.edges.get(at) {
            if out.len() > self.edges.len() {
                break;
            }
            out.push(e.parent.clone());
            at = e.parent.as_str();
        }
        out
    }

    /// The chain from `frame` up to its root: (child, edge) pairs.
    fn chain(&self, frame: &str) -> Result<Vec<(&str, &Edge)>, TfError> {
        let mut out = Vec::new();
        let mut at = frame;
        while let Some((child, edge)) = self.edges.get_key_value(at) {
            if out.len() > self.edges.len() {
                return Err(TfError::Cycle(frame.to_string()));
            }
            out.push((child.as_str(), edge));
            at = edge.parent.as_str();
        }
        Ok(out)
    }

    /// Edge `e` (of `child`) at `stamp_ns`: interpolated, or its end sample held
    /// when the stamp is at most `hold_ns` outside its samples (then `Some`).
    fn edge_at(
        child: &str,
        e: &Edge,
        stamp_ns: u64,
        hold_ns: u64,
    ) -> Result<(Isometry3<f64>, Option<Held>), TfError> {
        let extrapolation = || TfError::Extrapolation {
            parent: e.parent.clone(),
            child: child.to_string(),
            stamp_ns,
            first_ns: e.samples.first().map_or(0, |s| s.0),
            last_ns: e.samples.last().map_or(0, |s| s.0),
        };
        if e.is_static {
            return e
                .samples
                .first()
                .map(|s| (s.1, None))
                .ok_or_else(extrapolation);
        }
        let held = |sample: &(u64, Isometry3<f64>), before: bool| {
            let gap_ns = sample.0.abs_diff(stamp_ns);
            (gap_ns <= hold_ns).then(|| {
                (
                    sample.1,
                    Some(Held {
                        parent: e.parent.clone(),
                        child: child.to_string(),
                        gap_ns,
                        before_first: before,
                    }),
                )
            })
        };
        let after = e.samples.partition_point(|(s, _)| *s < stamp_ns);
        match (
            after.checked_sub(1).and_then(|i| e.samples.get(i)),
            e.samples.get(after),
        ) {
            (_, Some((s, pose))) if *s == stamp_ns => Ok((*pose, None)),
            (Some((s0, p0)), Some((s1, p1))) => {
                let f = (stamp_ns - s0) as f64 / (s1 - s0) as f64;
                let translation = p0.translation.vector.lerp(&p1.translation.vector, f);
                // Never 180° apart after choosing the shorter arc; the fallback
                // (nlerp) only guards against rounding at that limit.
                let rotation = p0
                    .rotation
                    .try_slerp(&p1.rotation, f, 1e-12)
                    .unwrap_or_else(|| p0.rotation.nlerp(&p1.rotation, f));
                Ok((Isometry3::from_parts(translation.into(), rotation), None))
            }
            (None, Some(first)) => held(first, true).ok_or_else(extrapolation),
            (Some(last), None) => held(last, false).ok_or_else(extrapolation),
            (None, None) => Err(extrapolation()),
        }
    }

    /// The sample stamps of the edge above `child` (ns, ascending; one for a
    /// static edge, none for a frame without a parent).
    pub fn stamps(&mut self, child: &str) -> Vec<u64> {
        self.sort();
        self.edges
            .get(child)
            .map_or_else(Vec::new, |e| e.samples.iter().map(|s| s.0).collect())
    }

    /// How far the dynamic edge `parent -> child` moves within `span_ns` of its
    /// first sample (`from_first`) or its last: the largest translation (m) and
    /// rotation (rad) of a sample in that span from the end sample. `None` for an
    /// unknown or static edge.
    pub fn drift(&self, child: &str, from_first: bool, span_ns: u64) -> Option<(f64, f64)> {
        let e = self.edges.get(child).filter(|e| !e.is_static)?;
        // By stamp, not position: the samples are sorted lazily, at lookups.
        let end = if from_first {
            e.samples.iter().min_by_key(|s| s.0)?
        } else {
            e.samples.iter().max_by_key(|s| s.0)?
        };
        let mut worst = (0.0f64, 0.0f64);
        for (s, p) in &e.samples {
            if s.abs_diff(end.0) > span_ns {
                continue;
            }
            let d = end.1.inverse() * p;
            worst.0 = worst.0.max(d.translation.vector.norm());
            worst.1 = worst.1.max(d.rotation.angle());
        }
        Some(worst)
    }

    /// The pose of `source` in `target` at `stamp_ns` (maps points of `source`
    /// into `target`).
    pub fn lookup(
        &mut self,
        target: &str,
        source: &str,
        stamp_ns: u64,
    ) -> Result<Isometry3<f64>, TfError> {
        self.lookup_within(target, source, stamp_ns, 0)
            .map(|(pose, _)| pose)
    }

    /// [`Self::lookup`], holding the end sample of a dynamic edge for a stamp at
    /// most `hold_ns` outside its samples; the second value names the held edge
    /// with the largest gap (`None`: nothing held).
    pub fn lookup_within(
        &mut self,
        target: &str,
        source: &str,
        stamp_ns: u64,
        hold_ns: u64,
    ) -> Result<(Isometry3<f64>, Option<Held>), TfError> {
        self.sort();
        if target == source {
            return Ok((Isometry3::identity(), None));
        }
        for f in [target, source] {
            if !self.has_frame(f) {
                return Err(TfError::UnknownFrame(
                    f.to_string(),
                    self.frames().join(", "),
                ));
            }
        }
        let up_source = self.chain(source)?;
        let up_target = self.chain(target)?;
        let root = |chain: &[(&str, &Edge)], start: &str| {
            chain
                .last()
                .map_or(start.to_string(), |(_, e)| e.parent.clone())
        };
        if root(&up_source, source) != root(&up_target, target) {
            return Err(TfError::NotConnected {
                target: target.to_string(),
                from: source.to_string(),
            });
        }
        // Drop the common tail (the path above the lowest common ancestor).
        let mut s = up_source.as_slice();
        let mut t = up_target.as_slice();
        while let (Some(a), Some(b)) = (s.last(), t.last()) {
            if a.0 != b.0 {
                break;
            }
            s = &s[..s.len() - 1];
            t = &t[..t.len() - 1];
        }
        // ancestor <- source and ancestor <- target.
        let mut worst: Option<Held> = None;
        let mut compose = |chain: &[(&str, &Edge)]| -> Result<Isometry3<f64>, TfError> {
            let mut a_from = Isometry3::identity();
            for (child, e) in chain {
                let (pose, held) = Self::edge_at(child, e, stamp_ns, hold_ns)?;
                if let Some(h) = held {
                    if worst.as_ref().is_none_or(|w| h.gap_ns > w.gap_ns) {
                        worst = Some(h);
                    }
                }
                a_from = pose * a_from;
            }
            Ok(a_from)
        };
        let a_from_source = compose(s)?;
        let a_from_target = compose(t)?;
        Ok((a_from_target.inverse() * a_from_source, worst))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::sensors::ros2::cdr::{Header, Time, Transform, TransformStamped, Vector3};

    fn tf(parent: &str, child: &str, ns: u64, x: f64, yaw: f64) -> TransformStamped {
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        TransformStamped {
            header: Header {
                stamp: Time {
                    sec: (ns / 1_000_000_000) as i32,
                    nanosec: (ns % 1_000_000_000) as u32,
                },
                frame_id: parent.into(),
            },
            child_frame_id: child.into(),
            transform: Transform {
                translation: Vector3 { x, y: 0.0, z: 0.0 },
                rotation: cdr::Quaternion {
                    x: q.i,
                    y: q.j,
                    z: q.k,
                    w: q.w,
                },
            },
        }
    }

    #[test]
    fn interpolates_and_composes() {
        let mut b = TfBuffer::new();
        b.add(&tf("map", "odom", 0, 10.0, 0.0), true).unwrap();
        b.add(&tf("odom", "base", 2_000_000_000, 2.0, 1.0), false)
            .unwrap();
        b.add(&tf("odom", "base", 1_000_000_000, 0.0, 0.0), false)
            .unwrap();
        b.add(&tf("base", "lidar", 0, 1.0, 0.0), true).unwrap();
        assert_eq!(b.roots(), vec!["map".to_string()]);
        let p = b.lookup("map", "lidar", 1_500_000_000).unwrap();
        // base at x = 11 with yaw 0.5; lidar 1 m ahead along that heading.
        let expect_x = 11.0 + 0.5f64.cos();
        assert!((p.translation.x - expect_x).abs() < 1e-12);
        assert!((p.rotation.angle() - 0.5).abs() < 1e-12);
        let back = b.lookup("lidar", "map", 1_500_000_000).unwrap();
        assert!((back * p).translation.vector.norm() < 1e-12);
        // Between siblings through the common ancestor.
        let q = b.lookup("base", "lidar", 1_500_000_000).unwrap();
        assert!((q.translation.x - 1.0).abs() < 1e-12);
        assert!(matches!(
            b.lookup("map", "lidar", 2_500_000_000),
            Err(TfError::Extrapolation { .. })
        ));
        assert!(matches!(
            b.lookup("map", "camera", 1),
            Err(TfError::UnknownFrame(..))
        ));
    }

    #[test]
    fn holds_end_samples_within_the_tolerance_and_measures_their_drift() {
        let mut b = TfBuffer::new();
        let s = 1_000_000_000;
        b.add(&tf("map", "base", 3 * s, 1.0, 0.0), false).unwrap();
        b.add(&tf("map", "base", s, 0.0, 0.0), false).unwrap();
        b.add(&tf("map", "base", 2 * s, 0.01, 0.0), false).unwrap();
        b.add(&tf("base", "lidar", 0, 0.5, 0.0), true).unwrap();
        // Not held: beyond the tolerance, or none given.
        assert!(b.lookup_within("map", "lidar", s / 2, s * 4 / 10).is_err());
        assert!(b.lookup("map", "lidar", s / 2).is_err());
        // Held before the first sample and after the last.
        let (p, held) = b.lookup_within("map", "lidar", s / 2, s * 6 / 10).unwrap();
        assert!((p.translation.x - 0.5).abs() < 1e-12);
        let held = held.unwrap();
        assert_eq!((held.parent.as_str(), held.child.as_str()), ("map", "base"));
        assert_eq!((held.gap_ns, held.before_first), (s / 2, true));
        let (p, held) = b
            .lookup_within("map", "lidar", 3 * s + s / 5, s / 2)
            .unwrap();
        assert!((p.translation.x - 1.5).abs() < 1e-12);
        assert!(!held.unwrap().before_first);
        // Inside the samples nothing is held.
        assert_eq!(b.lookup_within("map", "lidar", s, s).unwrap().1, None);
        // The first second moves 0.01 m, the whole edge 1 m; static edges: none.
        let (d, a) = b.drift("base", true, s).unwrap();
        assert!((d - 0.01).abs() < 1e-12 && a.abs() < 1e-12);
        assert!((b.drift("base", false, 2 * s).unwrap().0 - 1.0).abs() < 1e-12);
        assert_eq!(b.drift("lidar", true, s), None);
        assert_eq!(b.stamps("base"), vec![s, 2 * s, 3 * s]);
    }

    #[test]
    fn refuses_non_trees_and_bad_numbers() {
        let mut b = TfBuffer::new();
        b.add(&tf("map", "odom", 0, 1.0, 0.0), false).unwrap();
        assert!(matches!(
            b.add(&tf("world", "odom", 0, 1.0, 0.0), false),
            Err(TfError::TwoParents { .. })
        ));
        assert!(matches!(
            b.add(&tf("map", "odom", 0, 1.0, 0.0), true),
            Err(TfError::StaticAndDynamic { .. })
        ));
        let mut zero = tf("a", "b", 0, 1.0, 0.0);
        zero.transform.rotation = cdr::Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
        assert!(matches!(b.add(&zero, false), Err(TfError::Invalid { .. })));
        let mut nan = tf("a", "b", 0, f64::NAN, 0.0);
        nan.transform.translation.y = 0.0;
        assert!(matches!(b.add(&nan, false), Err(TfError::Invalid { .. })));
        // A cycle a -> b -> a.
        let mut c = TfBuffer::new();
        c.add(&tf("a", "b", 0, 1.0, 0.0), true).unwrap();
        c.add(&tf("b", "a", 0, 1.0, 0.0), true).unwrap();
        assert!(c.lookup("a", "x", 0).is_err());
        assert!(matches!(c.lookup("a", "b", 0), Err(TfError::Cycle(_))));
    }
}
