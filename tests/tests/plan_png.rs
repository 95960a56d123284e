//! `vctp plan --png` figures (issue 21 item 6): cropped by default to the route,
//! start and goal plus a margin; `--full-map` draws the whole map; both stay small
//! (≤ 2 MB) on a 250k-cell map.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use vctp_tests::{unique_prefix, ScratchDir};

/// Width and height of a PNG (its IHDR chunk).
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[1..4], b"PNG", "not a PNG");
    let be = |k: usize| u32::from_be_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]]);
    (be(16), be(20))
}

#[test]
fn plan_figures_are_cropped_and_small() {
    let dir = ScratchDir::new(&unique_prefix("plan-png"));
    let o = dir.vctp(&["scenario", "rough", "--size-m", "100", "--out", "r.mcap"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan = |png: &str, extra: &[&str]| {
        let mut args = vec![
            "plan", "--map", "r.mcap", "--start", "5,5,45", "--goal", "20,20", "--png", png,
        ];
        args.extend_from_slice(extra);
        let o = dir.vctp(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let bytes = std::fs::read(dir.path().join(png)).unwrap();
        (bytes.len(), png_size(&bytes))
    };
    let (crop_len, (cw, ch)) = plan("crop.png", &[]);
    let (full_len, (fw, fh)) = plan("full.png", &["--full-map"]);
    println!("cropped {cw} × {ch} px, {crop_len} B; full map {fw} × {fh} px, {full_len} B");
    assert!(crop_len <= 2_000_000 && full_len <= 2_000_000);
    // Both ≈ 1000 px of plot: the crop (≈ 35 × 35 m) at ≈ 28 px/m, the full
    // 100 × 100 m map at 10 px/m — the same frame, different pictures.
    assert!(cw <= 1700 && ch <= 1700 && fw <= 1700 && fh <= 1700);
    let (a, b) = (
        std::fs::read(dir.path().join("crop.png")).unwrap(),
        std::fs::read(dir.path().join("full.png")).unwrap(),
    );
    assert_ne!(a, b, "--full-map drew the same figure as the crop");
}
