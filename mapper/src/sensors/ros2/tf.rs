//! A tf2-style transform buffer built from a bag's `/tf` and `/tf_static`:
//! every frame has one parent; static edges hold at all times, dynamic edges are
//! interpolated between the two samples that bracket the lookup time (lerp of
//! the translation, slerp of the rotation, as tf2 does) and are never
//! extrapolated. Pure.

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

    fn edge_at(child: &str, e: &Edge, stamp_ns: u64) -> Result<Isometry3<f64>, TfError> {
        let extrapolation = || TfError::Extrapolation {
            parent: e.parent.clone(),
            child: child.to_string(),
            stamp_ns,
            first_ns: e.samples.first().map_or(0, |s| s.0),
            last_ns: e.samples.last().map_or(0, |s| s.0),
        };
        if e.is_static {
            return e.samples.first().map(|s| s.1).ok_or_else(extrapolation);
        }
        let after = e.samples.partition_point(|(s, _)| *s < stamp_ns);
        match (
            after.checked_sub(1).and_then(|i| e.samples.get(i)),
            e.samples.get(after),
        ) {
            (_, Some((s, pose))) if *s == stamp_ns => Ok(*pose),
            (Some((s0, p0)), Some((s1, p1))) => {
                let f = (stamp_ns - s0) as f64 / (s1 - s0) as f64;
                let translation = p0.translation.vector.lerp(&p1.translation.vector, f);
                // Never 180° apart after choosing the shorter arc; the fallback
                // (nlerp) only guards against rounding at that limit.
                let rotation = p0
                    .rotation
                    .try_slerp(&p1.rotation, f, 1e-12)
                    .unwrap_or_else(|| p0.rotation.nlerp(&p1.rotation, f));
                Ok(Isometry3::from_parts(translation.into(), rotation))
            }
            _ => Err(extrapolation()),
        }
    }

    /// The pose of `source` in `target` at `stamp_ns` (maps points of `source`
    /// into `target`).
    pub fn lookup(
        &mut self,
        target: &str,
        source: &str,
        stamp_ns: u64,
    ) -> Result<Isometry3<f64>, TfError> {
        self.sort();
        if target == source {
            return Ok(Isometry3::identity());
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
        let mut a_from_source = Isometry3::identity();
        for (child, e) in s {
            a_from_source = Self::edge_at(child, e, stamp_ns)? * a_from_source;
        }
        let mut a_from_target = Isometry3::identity();
        for (child, e) in t {
            a_from_target = Self::edge_at(child, e, stamp_ns)? * a_from_target;
        }
        Ok(a_from_target.inverse() * a_from_source)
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
