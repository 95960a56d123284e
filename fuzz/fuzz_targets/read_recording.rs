//! Fuzz target: `terrain::recording::decode_recording` on arbitrary bytes (the MCAP
//! reader with default limits). A decoded recording must survive an encode/decode
//! round trip unchanged, and `terrain::recording::validate` must never panic on it;
//! an input the framing pre-pass refuses is refused by the decoder with that error;
//! errors have text.
#![no_main]

use ipc_types::codec::encode_increment;
use libfuzzer_sys::fuzz_target;
use terrain::recording::{check_framing, decode_recording, encode_recording, validate};
use terrain::{Recording, RecordingError};
use vctp_fuzz::{assert_error_text, too_big};

/// Wire bytes of every increment, for a NaN-safe comparison.
fn wire(rec: &Recording) -> Vec<Vec<u8>> {
    rec.increments
        .iter()
        .map(|i| encode_increment(&i.header, &i.cells))
        .collect()
}

fuzz_target!(|data: &[u8]| {
    let framing = check_framing(data);
    let rec = match decode_recording(data) {
        Ok(rec) => rec,
        Err(e) => {
            assert_error_text(&e);
            if let Err(cause) = framing {
                assert!(
                    matches!(&e, RecordingError::Framing { cause: c } if *c == cause)
                        || matches!(e, RecordingError::TooLarge { .. }),
                    "framing error {cause} not reported: {e}"
                );
            }
            return;
        }
    };
    assert!(framing.is_ok(), "a recording with bad framing decoded");
    if let Ok(bytes) = encode_recording(&rec) {
        let again = decode_recording(&bytes);
        assert!(
            again.is_ok(),
            "a written recording does not read back: {again:?}"
        );
        if let Ok(again) = again {
            assert_eq!(
                wire(&again),
                wire(&rec),
                "increments changed in a round trip"
            );
            assert_eq!(
                format!("{:?}", again.scenario),
                format!("{:?}", rec.scenario),
                "scenario changed in a round trip"
            );
        }
    }
    if rec.increments.iter().any(|i| too_big(&i.header)) {
        return;
    }
    let _ = validate(&rec);
});
