//! Fuzz target: `ipc_types::codec::decode_increment` on arbitrary bytes. A decoded
//! increment must re-encode to exactly the input, and applying it to a small map
//! (as sent, and moved onto that map's grid) must never panic and stay atomic.
#![no_main]

use ipc_types::codec::{decode_increment, encode_increment};
use libfuzzer_sys::fuzz_target;
use terrain::Increment;
use vctp_fuzz::{apply_checked, onto_small_map, small_map, too_big};

fuzz_target!(|data: &[u8]| {
    let Ok((header, cells)) = decode_increment(data) else {
        return;
    };
    assert_eq!(
        encode_increment(&header, &cells),
        data,
        "decode∘encode is not identity"
    );
    let Some(mut map) = small_map() else {
        return;
    };
    if !too_big(&header) {
        apply_checked(
            &mut map,
            &Increment {
                header,
                cells: cells.clone(),
            },
        );
    }
    let Some(mut map) = small_map() else {
        return;
    };
    apply_checked(
        &mut map,
        &Increment {
            header: onto_small_map(&header),
            cells,
        },
    );
});
