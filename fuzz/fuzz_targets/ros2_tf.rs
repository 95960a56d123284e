//! Fuzz target: ROS 2 `tf2_msgs/msg/TFMessage` — the CDR decoder and the transform
//! buffer (`mapper::sensors::ros2::tf::TfBuffer`) fed with what it decodes.
//!
//! The first byte picks the mode: even, the rest is a CDR message (both byte
//! orders); odd, the rest builds transforms between a few frames (with NaN, ±∞,
//! huge and zero numbers, bad stamps, leading `/`, two parents, cycles), added as
//! `/tf` or `/tf_static`.
//!
//! Invariants: a decoded message re-encodes to the same bytes; a successful lookup
//! is finite with a unit rotation when the transforms' translations are physically
//! sized (≤ 10⁹ m); looking up A in B and B in A gives inverse poses; errors have
//! text.
#![no_main]

use libfuzzer_sys::arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use mapper::sensors::ros2::cdr::{
    self, Header, Quaternion, TfMessage, Time, Transform, TransformStamped, Vector3,
};
use mapper::sensors::ros2::TfBuffer;
use vctp_fuzz::{assert_error_text, interesting_f64};

const FRAMES: [&str; 7] = ["map", "odom", "base_link", "lidar", "/map", "", "imu"];

fn frame(u: &mut Unstructured<'_>) -> String {
    FRAMES[usize::from(u.int_in_range(0u8..=6).unwrap_or(0))].to_string()
}

fn transform(u: &mut Unstructured<'_>) -> TransformStamped {
    let unit = u.arbitrary::<bool>().unwrap_or(true);
    let rotation = if unit {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: (interesting_f64(u) * 0.01).sin(),
            w: (interesting_f64(u) * 0.01).cos(),
        }
    } else {
        Quaternion {
            x: interesting_f64(u),
            y: interesting_f64(u),
            z: interesting_f64(u),
            w: interesting_f64(u),
        }
    };
    TransformStamped {
        header: Header {
            stamp: Time {
                sec: if u.arbitrary::<bool>().unwrap_or(true) {
                    i32::from(u.int_in_range(0u8..=20).unwrap_or(0))
                } else {
                    u.arbitrary().unwrap_or(0)
                },
                nanosec: u.arbitrary().unwrap_or(0),
            },
            frame_id: frame(u),
        },
        child_frame_id: frame(u),
        transform: Transform {
            translation: Vector3 {
                x: interesting_f64(u),
                y: interesting_f64(u),
                z: interesting_f64(u),
            },
            rotation,
        },
    }
}

/// Whether every translation is at most 10⁹ m (an Earth-sized tf tree).
fn sized(ts: &[(TransformStamped, bool)]) -> bool {
    ts.iter().all(|(t, _)| {
        let v = t.transform.translation;
        [v.x, v.y, v.z].iter().all(|c| c.abs() <= 1e9)
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let transforms: Vec<(TransformStamped, bool)> = if mode % 2 == 0 {
        match cdr::decode::<TfMessage>(rest) {
            Ok(m) => {
                let little = rest.get(1) == Some(&1);
                if let Ok(bytes) = cdr::encode(&m, little) {
                    let again = cdr::decode::<TfMessage>(&bytes);
                    assert!(again.is_ok(), "an encoded TFMessage does not decode");
                    if let Ok(again) = again {
                        assert_eq!(cdr::encode(&again, little).ok(), Some(bytes));
                    }
                }
                let is_static = mode & 2 != 0;
                m.transforms.into_iter().map(|t| (t, is_static)).collect()
            }
            Err(e) => {
                assert_error_text(&e);
                return;
            }
        }
    } else {
        let mut u = Unstructured::new(rest);
        let n = u.int_in_range(0usize..=8).unwrap_or(0);
        (0..n)
            .map(|_| {
                let t = transform(&mut u);
                (t, u.arbitrary().unwrap_or(false))
            })
            .collect()
    };
    let mut tf = TfBuffer::new();
    let mut stamps = vec![0u64, u64::MAX];
    for (t, is_static) in &transforms {
        if let Ok(ns) = t.header.stamp.ns() {
            stamps.extend([ns, ns.saturating_add(1), ns.saturating_sub(1)]);
        }
        if let Err(e) = tf.add(t, *is_static) {
            assert_error_text(&e);
        }
    }
    let sized = sized(&transforms);
    let frames = tf.frames();
    for a in frames.iter().take(4) {
        let _ = tf.ancestors(a);
        for b in frames.iter().take(4) {
            for &s in stamps.iter().take(6) {
                let ab = tf.lookup(a, b, s);
                if let Err(e) = &ab {
                    assert_error_text(e);
                }
                let (Ok(ab), true) = (ab, sized) else {
                    continue;
                };
                let t = ab.translation.vector;
                assert!(t.iter().all(|c| c.is_finite()), "{a} <- {b} at {s}: {ab:?}");
                assert!((ab.rotation.norm() - 1.0).abs() < 1e-6, "{ab:?}");
                if let Ok(ba) = tf.lookup(b, a, s) {
                    let id = ab * ba;
                    let scale = 1.0 + t.norm();
                    assert!(
                        id.translation.vector.norm() <= 1e-6 * scale && id.rotation.angle() < 1e-6,
                        "{a} <- {b} and back at {s} is not the identity: {id:?}"
                    );
                }
            }
        }
    }
});
