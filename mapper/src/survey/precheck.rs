//! Checks of a LAS/LAZ header's numbers that the `las` and `laz` crates trust, run
//! before they open the file (found by fuzzing: docs/fuzzing.md crashes 2 and 3):
//!
//! - **point extent**: las 0.10 computes the end of the point records as
//!   `offset_to_point_data + points × record_length` unchecked (`raw/header.rs:359`:
//!   3.6 × 10¹⁸ points of 41 bytes overflow), so a header whose records would end
//!   beyond 2⁶⁴ bytes is refused with its numbers;
//! - **LAZ chunk table**: laz 0.12 allocates the table from the stated chunk count
//!   (`Vec::with_capacity`, 16 bytes an entry) before reading any entry (1.5 × 10⁹
//!   chunks in a 1 KB file ask for 25 GB); every chunk holds at least the 4 initial
//!   bytes of its arithmetic-coded stream, so more than N / 4 chunks in a file of N
//!   bytes is refused, with the file's numbers;
//! - **the first extended VLR's length** (LAS 1.4): las allocates it before
//!   reading (crash 8);
//! - **LAZ 1.4 layer sizes**, **LASzip item sizes** and the **chunk table's
//!   entries** ([`super::laz_layers`], crashes 4, 5 and 6).
//!
//! Anything else (a short header, an offset outside the file) is left to the
//! `las`/`laz` readers, which report it themselves (docs/design.md §11.1).

use std::io::{Read, Seek, SeekFrom};

/// Offset of "offset to point data" (u32) in every LAS header version.
pub(super) const OFFSET_TO_POINT_DATA: u64 = 96;
/// Offset of the point data format (u8; bit 7 set: LAZ-compressed).
pub(super) const POINT_FORMAT: u64 = 104;
/// Offset of the point data record length (u16).
pub(super) const RECORD_LENGTH: u64 = 105;
/// Offset of the legacy number of point records (u32).
const LEGACY_POINTS: u64 = 107;
/// Offset of the LAS 1.4 number of point records (u64), used when the legacy
/// field is 0.
const POINTS_1_4: u64 = 247;
/// Fewest bytes a compressed chunk takes in the file.
const MIN_CHUNK_BYTES: u64 = 4;

/// `N` bytes at byte `at` (`None`: past the end or unreadable).
pub(super) fn read_at<const N: usize>(f: &mut (impl Read + Seek), at: u64) -> Option<[u8; N]> {
    let mut b = [0u8; N];
    f.seek(SeekFrom::Start(at)).ok()?;
    f.read_exact(&mut b).ok()?;
    Some(b)
}

/// The chunk count a LAZ file's chunk table states and where the table is, found
/// as laz does (the 8 bytes at the start of the point data, else the file's last
/// 8 bytes); `None` if the file is not LAZ or the count cannot be read.
fn chunk_count(f: &mut (impl Read + Seek), len: u64) -> Option<(u64, u32)> {
    let format = read_at::<1>(f, POINT_FORMAT)?[0];
    if format & 0x80 == 0 {
        return None;
    }
    let data_start = u64::from(u32::from_le_bytes(read_at(f, OFFSET_TO_POINT_DATA)?));
    let mut table = i64::from_le_bytes(read_at(f, data_start)?);
    if table <= data_start as i64 {
        table = i64::from_le_bytes(read_at(f, len.checked_sub(8)?)?);
        if table <= data_start as i64 {
            return None;
        }
    }
    let table = table as u64;
    let count = u32::from_le_bytes(read_at(f, table.checked_add(4)?)?);
    Some((table, count))
}

/// The number of point records the header declares, read as las does: the
/// legacy u32, or the LAS 1.4 u64 when the legacy field is 0 (`None`: too short).
pub(super) fn declared_points(f: &mut (impl Read + Seek)) -> Option<u64> {
    let legacy = u64::from(u32::from_le_bytes(read_at(f, LEGACY_POINTS)?));
    Some(match (legacy, read_at::<2>(f, 24)?) {
        (0, [1, minor]) if minor >= 4 => read_at::<8>(f, POINTS_1_4).map_or(0, u64::from_le_bytes),
        _ => legacy,
    })
}

/// Refuses a header whose point records end beyond 2⁶⁴ bytes (a header too short
/// to read here passes: the reader reports it).
fn check_point_extent(f: &mut (impl Read + Seek)) -> Result<(), String> {
    let (Some(offset), Some(record), Some(points)) = (
        read_at::<4>(f, OFFSET_TO_POINT_DATA),
        read_at::<2>(f, RECORD_LENGTH),
        declared_points(f),
    ) else {
        return Ok(());
    };
    let (offset, record) = (u32::from_le_bytes(offset), u16::from_le_bytes(record));
    points
        .checked_mul(u64::from(record))
        .and_then(|b| b.checked_add(u64::from(offset)))
        .map(|_| ())
        .ok_or_else(|| {
            format!(
                "the header declares {points} point records of {record} bytes from byte \
                 {offset}: they would end beyond 2^64 bytes"
            )
        })
}

/// Offset of the LAS 1.4 start of the first extended VLR (u64), then their number (u32).
const START_OF_FIRST_EVLR: u64 = 235;
const NUMBER_OF_EVLRS: u64 = 243;
/// An extended VLR's header: reserved u16, user id [16], record id u16, then the
/// data length (u64) and the description [32].
const EVLR_LENGTH_AT: u64 = 20;
const EVLR_HEADER: u64 = 60;

/// las 0.10 reads the first extended VLR of a LAS 1.4 file into a buffer of the
/// length it states (`raw/vlr.rs:86`, a u64) before reading any of it: 5 × 10¹⁸
/// bytes in a 517-byte file (docs/fuzzing.md crash 8) is an allocation failure, an
/// abort. Refuses an extended VLR whose data would end past the file.
fn check_first_evlr(f: &mut (impl Read + Seek), len: u64) -> Result<(), String> {
    if !matches!(read_at::<2>(f, 24), Some([1, minor]) if minor >= 4) {
        return Ok(());
    }
    let (Some(start), Some(count)) = (
        read_at::<8>(f, START_OF_FIRST_EVLR).map(u64::from_le_bytes),
        read_at::<4>(f, NUMBER_OF_EVLRS).map(u32::from_le_bytes),
    ) else {
        return Ok(());
    };
    if start == 0 || count == 0 {
        return Ok(()); // no extended VLR: las reads none
    }
    let Some(length) = start
        .checked_add(EVLR_LENGTH_AT)
        .and_then(|at| read_at::<8>(f, at))
        .map(u64::from_le_bytes)
    else {
        return Ok(()); // its header is not in the file: las reports that
    };
    let end = start.saturating_add(EVLR_HEADER).saturating_add(length);
    if end > len {
        return Err(format!(
            "the first extended VLR at byte {start} states {length} bytes of data, ending at \
             byte {end}, past the end of the {len}-byte file"
        ));
    }
    Ok(())
}

/// Refuses a header whose point records could not fit in any file, and a LAZ
/// file (`len` bytes) whose chunk table states more chunks than the file can
/// hold; other files pass.
pub(super) fn check(f: &mut (impl Read + Seek), len: u64) -> Result<(), String> {
    check_point_extent(f)?;
    check_first_evlr(f, len)?;
    match chunk_count(f, len) {
        Some((table, count)) if u64::from(count) > len / MIN_CHUNK_BYTES => Err(format!(
            "the chunk table at byte {table} lists {count} chunks, more than a {len}-byte \
             file can hold (at most {} of {MIN_CHUNK_BYTES} bytes or more)",
            len / MIN_CHUNK_BYTES
        )),
        _ => super::laz_layers::check(f, len),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use std::io::Cursor;

    /// A LAZ-flagged header whose point data starts at 227, with the chunk table
    /// at `table` listing `count` chunks; `len` bytes in all.
    fn laz(table: i64, count: u32, len: usize) -> Vec<u8> {
        let mut f = vec![0u8; len];
        f[..4].copy_from_slice(b"LASF");
        f[96..100].copy_from_slice(&227u32.to_le_bytes());
        f[104] = 0x83;
        f[227..235].copy_from_slice(&table.to_le_bytes());
        if let Ok(t) = usize::try_from(table) {
            if t + 8 <= len {
                f[t + 4..t + 8].copy_from_slice(&count.to_le_bytes());
            }
        }
        f
    }

    fn check(f: &[u8]) -> Result<(), String> {
        super::check(&mut Cursor::new(f), f.len() as u64)
    }

    #[test]
    fn point_records_ending_beyond_2_64_bytes_are_refused() {
        // The fuzzer's input: LAS 1.4, legacy count 0, 3.6 × 10¹⁸ records of 41 bytes.
        let mut f = laz(300, 0, 1024);
        f[24..26].copy_from_slice(&[1, 4]);
        f[105..107].copy_from_slice(&41u16.to_le_bytes());
        f[247..255].copy_from_slice(&3_617_008_663_429_000_760u64.to_le_bytes());
        let e = check(&f).unwrap_err();
        assert!(
            e.contains("3617008663429000760 point records of 41 bytes from byte 227"),
            "{e}"
        );
        // The legacy count wins when it is set (as las reads it), and fits.
        f[107..111].copy_from_slice(&10u32.to_le_bytes());
        assert_eq!(check(&f), Ok(()));
    }

    #[test]
    fn a_chunk_count_the_file_cannot_hold_is_refused() {
        // The fuzzer's input: 1.5 × 10⁹ chunks (25 GB of table) in a 1 KB file.
        let e = check(&laz(300, 1_566_399_837, 1024)).unwrap_err();
        assert!(
            e.contains("at byte 300 lists 1566399837 chunks") && e.contains("1024-byte file"),
            "{e}"
        );
        // The table's offset at the end of the file (the writer could not seek back).
        let mut f = laz(-1, 0, 1024);
        f[1016..].copy_from_slice(&400i64.to_le_bytes());
        f[404..408].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(check(&f).unwrap_err().contains("4294967295 chunks"));
    }

    #[test]
    fn plausible_or_unreadable_tables_pass() {
        assert_eq!(check(&laz(300, 256, 1024)), Ok(()));
        assert_eq!(check(&laz(300, 0, 1024)), Ok(()));
        // Offsets outside the file and short files are the readers' to report.
        assert_eq!(check(&laz(5000, 0, 1024)), Ok(()));
        assert_eq!(check(b"LASF"), Ok(()));
        // Not LAZ: the point format's compression bit is clear.
        let mut f = laz(300, u32::MAX, 1024);
        f[104] = 0x03;
        assert_eq!(check(&f), Ok(()));
    }
}
