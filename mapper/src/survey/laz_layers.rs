//! LAZ 1.4 layered chunks (point formats 6–10): laz 0.12 allocates each layer's
//! buffer from the size the chunk states before reading it (`las/utils.rs:177`
//! `copy_bytes_into_decoder`; a 15 KB file asked for 2.2 GB, docs/fuzzing.md crash
//! 4). Walks the chunks as laz reads them — the raw first point, the chunk's point
//! count, one u32 size per layer of every item, the layers — and refuses a layer
//! that would run past the end of the file, naming the chunk and the numbers.
//! Also checks what laz's parallel reader trusts in every LAZ file: the LASzip
//! items against the point record and the chunk table's entries against the
//! file (crashes 5 and 6). Anything it cannot read (no LASzip VLR, a short
//! chunk) is left to laz, which reports it itself.

use super::precheck::{
    declared_points, read_at, OFFSET_TO_POINT_DATA, POINT_FORMAT, RECORD_LENGTH,
};
use laz::laszip::{LazItem, LazItemType, LazVlr};
use std::io::{Read, Seek, SeekFrom};

/// Offsets in the LAS header (every version): header size (u16), number of VLRs (u32).
const HEADER_SIZE: u64 = 94;
const NUMBER_OF_VLRS: u64 = 100;
/// A VLR's header: reserved u16, user id [16], record id u16, length u16, text [32].
const VLR_HEADER: u64 = 54;

fn u32_at(f: &mut (impl Read + Seek), at: u64) -> Option<u32> {
    read_at::<4>(f, at).map(u32::from_le_bytes)
}

/// The LASzip VLR of a LAZ file (`None`: not LAZ, or no readable LASzip VLR).
fn laszip_vlr(f: &mut (impl Read + Seek), len: u64) -> Option<LazVlr> {
    if read_at::<1>(f, POINT_FORMAT)?[0] & 0x80 == 0 {
        return None;
    }
    let mut at = u64::from(u16::from_le_bytes(read_at(f, HEADER_SIZE)?));
    let vlrs = u32_at(f, NUMBER_OF_VLRS)?;
    for _ in 0..vlrs {
        let head = read_at::<{ VLR_HEADER as usize }>(f, at)?;
        let data_len = u64::from(u16::from_le_bytes([head[20], head[21]]));
        let user_id = head[2..18].split(|&b| b == 0).next().unwrap_or(&[]);
        let record_id = u16::from_le_bytes([head[18], head[19]]);
        if user_id == LazVlr::USER_ID.as_bytes() && record_id == LazVlr::RECORD_ID {
            if at + VLR_HEADER + data_len > len {
                return None;
            }
            let mut data = vec![0u8; data_len as usize];
            f.seek(SeekFrom::Start(at + VLR_HEADER)).ok()?;
            f.read_exact(&mut data).ok()?;
            return LazVlr::read_from(data.as_slice()).ok();
        }
        at += VLR_HEADER + data_len;
    }
    None
}

/// Layers an item of the layered format has (`None`: not a layered item).
fn layers(item: &LazItem) -> Option<u64> {
    match item.item_type() {
        LazItemType::Point14 => Some(9),
        LazItemType::RGB14 | LazItemType::WavePacket14 => Some(1),
        LazItemType::RGBNIR14 => Some(2),
        LazItemType::Byte14(n) => Some(u64::from(n)),
        _ => None,
    }
}

/// Refuses a LAZ file (`len` bytes) whose LASzip items do not fill the header's
/// point record, whose chunk table states chunks the file cannot hold, and a
/// layered one with a chunk whose layers would end past the file; other files
/// pass.
pub(super) fn check(f: &mut (impl Read + Seek), len: u64) -> Result<(), String> {
    let Some(vlr) = laszip_vlr(f, len) else {
        return Ok(());
    };
    check_item_sizes(f, &vlr)?;
    check_chunk_table(f, len, &vlr)?;
    walk(f, len).map(|_| ())
}

/// Largest buffer a chunk may make laz allocate for its points beyond the
/// header's own points (a fixed-size file's last chunk states the full chunk
/// size), bytes.
const CHUNK_BUFFER_SLACK_BYTES: u64 = 256 << 20;

/// laz's parallel reader reads a run of chunks into one buffer of the sum of their
/// stated byte counts, and the last one's points into a buffer of its stated
/// point count (`laszip/parallel/decompression.rs:149` and `:190`); a count the
/// table decodes as a negative i32 becomes ≈ 1.8 × 10¹⁹ (a capacity-overflow
/// panic, docs/fuzzing.md crash 6). Refuses a chunk that would end past the file
/// and one stating more points than the header declares (beyond
/// [`CHUNK_BUFFER_SLACK_BYTES`] of records). A table laz cannot read is left to
/// laz, which reports it.
fn check_chunk_table(f: &mut (impl Read + Seek), len: u64, vlr: &LazVlr) -> Result<(), String> {
    let (Some(start), Some(record)) = (
        u32_at(f, OFFSET_TO_POINT_DATA).map(u64::from),
        read_at::<2>(f, RECORD_LENGTH).map(|b| u64::from(u16::from_le_bytes(b)).max(1)),
    ) else {
        return Ok(());
    };
    let Some(table) = chunk_table(f, vlr, start) else {
        return Ok(());
    };
    let declared = declared_points(f).unwrap_or(0);
    let max_points = declared.max(CHUNK_BUFFER_SLACK_BYTES / record);
    let mut end = start.saturating_add(8);
    for (k, e) in table.as_ref().iter().enumerate() {
        end = end.saturating_add(e.byte_count);
        if end > len {
            return Err(format!(
                "the LAZ chunk table's chunk {k} of {} bytes would end at byte {end}, past \
                 the end of the {len}-byte file",
                e.byte_count
            ));
        }
        if e.point_count > max_points {
            return Err(format!(
                "the LAZ chunk table's chunk {k} states {} points; a file declaring \
                 {declared} points of {record} bytes allows at most {max_points} a chunk",
                e.point_count
            ));
        }
    }
    Ok(())
}

/// laz decompresses a point into the bytes of its LASzip items, and its parallel
/// reader asserts that the records las asks for are a whole number of those
/// (`laszip/parallel/decompression.rs:91`: a panic, docs/fuzzing.md crash 5). In
/// a valid file the items (extra bytes included) are exactly the header's point
/// record, so any other sum is refused with both numbers.
fn check_item_sizes(f: &mut (impl Read + Seek), vlr: &LazVlr) -> Result<(), String> {
    let Some(record) = read_at::<2>(f, RECORD_LENGTH) else {
        return Ok(());
    };
    let record = u16::from_le_bytes(record);
    let items: u64 = vlr.items().iter().map(|i| u64::from(i.size())).sum();
    if items == u64::from(record) {
        return Ok(());
    }
    let list: Vec<String> = vlr
        .items()
        .iter()
        .map(|i| format!("{:?} {} B", i.item_type(), i.size()))
        .collect();
    Err(format!(
        "the LASzip VLR's items take {items} bytes a point ({}), but the header's point \
         records are {record} bytes",
        list.join(", ")
    ))
}

/// The layout of a layered file's chunks: bytes of the raw first point, layers.
#[derive(Clone, Copy)]
struct Layout {
    first_point: u64,
    layers: u64,
}

/// Checks the head of the chunk at `at` (numbered `chunk`): its layers must end
/// within the file. Returns its point count and where its layers end (`None`: the
/// head cannot be read; laz reports that).
fn chunk_head(
    f: &mut (impl Read + Seek),
    len: u64,
    l: Layout,
    (chunk, at): (u64, u64),
) -> Result<Option<(u32, u64)>, String> {
    let Some(count) = u32_at(f, at + l.first_point) else {
        return Ok(None);
    };
    let sizes = at + l.first_point + 4;
    let sizes_end = sizes + 4 * l.layers;
    let mut total = 0u64;
    for k in 0..l.layers {
        let Some(size) = u32_at(f, sizes + 4 * k) else {
            return Ok(None);
        };
        total += u64::from(size);
        // The layers follow the sizes, one after the other.
        if sizes_end.saturating_add(total) > len {
            return Err(format!(
                "LAZ chunk {chunk} at byte {at}: its layer {k} of {size} bytes would end at \
                 byte {}, past the end of the {len}-byte file",
                sizes_end.saturating_add(total)
            ));
        }
    }
    Ok(Some((count, sizes_end + total)))
}

/// The chunk table of a LAZ file whose point data starts at `start`, read with
/// laz's own decoder as its readers find it (`None`: unreadable; laz reports it).
fn chunk_table(
    f: &mut (impl Read + Seek),
    vlr: &LazVlr,
    start: u64,
) -> Option<laz::laszip::ChunkTable> {
    f.seek(SeekFrom::Start(start)).ok()?;
    laz::laszip::ChunkTable::read_from(&mut *f, vlr).ok()
}

/// The chunk starts the chunk table states (laz's parallel reader seeks to them);
/// empty when there is no readable table (the count was checked before).
fn table_starts(f: &mut (impl Read + Seek), vlr: &LazVlr, start: u64, len: u64) -> Vec<u64> {
    let Some(table) = chunk_table(f, vlr, start) else {
        return Vec::new();
    };
    let mut at = start + 8;
    let mut out = Vec::with_capacity(table.len());
    for e in table.as_ref() {
        if at >= len {
            break;
        }
        out.push(at);
        at = at.saturating_add(e.byte_count);
    }
    out
}

/// The check; returns how many chunks it walked (0: not a layered LAZ file).
fn walk(f: &mut (impl Read + Seek), len: u64) -> Result<u64, String> {
    let Some(vlr) = laszip_vlr(f, len) else {
        return Ok(0);
    };
    let items = vlr.items();
    let Some(per_item) = items.iter().map(layers).collect::<Option<Vec<u64>>>() else {
        return Ok(0);
    };
    let l = Layout {
        first_point: items.iter().map(|i| u64::from(i.size())).sum(),
        layers: per_item.iter().sum(),
    };
    let Some(start) = u32_at(f, OFFSET_TO_POINT_DATA).map(u64::from) else {
        return Ok(0);
    };
    // Where the parallel reader goes: the table's chunk starts.
    for (k, at) in table_starts(f, &vlr, start, len).into_iter().enumerate() {
        chunk_head(f, len, l, (k as u64, at))?;
    }
    // Where the sequential reader goes: each chunk after the previous one's layers,
    // from after the 8-byte chunk table offset, until the declared points are
    // covered; each chunk takes at least its first point and count.
    let mut left = declared_points(f).unwrap_or(0);
    let mut at = start + 8;
    let mut chunk = 0u64;
    while left > 0 && chunk <= len / (l.first_point + 4) {
        let Some((count, end)) = chunk_head(f, len, l, (chunk, at))? else {
            break;
        };
        at = end;
        left = left.saturating_sub(u64::from(count).max(1));
        chunk += 1;
    }
    Ok(chunk)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use std::io::Cursor;

    /// A LAZ 1.4 file of point format 6 (layered), `n` points, written by las.
    fn layered_laz(n: u32) -> Vec<u8> {
        let mut b = las::Builder::from((1, 4));
        b.point_format = las::point::Format::new(6).unwrap();
        b.point_format.is_compressed = true;
        let header = b.into_header().unwrap();
        let mut w = las::Writer::new(Cursor::new(Vec::new()), header).unwrap();
        {
            for i in 0..n {
                let p = las::Point {
                    x: f64::from(i),
                    y: f64::from(i % 7),
                    z: f64::from(i % 3),
                    gps_time: Some(f64::from(i)),
                    ..las::Point::default()
                };
                w.write_point(p).unwrap();
            }
        }
        w.into_inner().unwrap().into_inner()
    }

    /// A chunk table whose first chunk states `bytes` bytes (written with laz's own
    /// encoder at the table's place) is refused, naming the chunk; the file as
    /// written passes.
    #[test]
    fn a_chunk_past_the_end_of_the_file_is_refused() {
        let mut f = layered_laz(200);
        let len = f.len() as u64;
        assert_eq!(super::check(&mut Cursor::new(&f[..]), len), Ok(()));
        let vlr = super::laszip_vlr(&mut Cursor::new(&f[..]), len).unwrap();
        let start = u32::from_le_bytes(f[96..100].try_into().unwrap()) as usize;
        let mut src = Cursor::new(&f[..]);
        src.set_position(start as u64);
        let mut table = laz::laszip::ChunkTable::read_from(&mut src, &vlr).unwrap();
        let at = i64::from_le_bytes(f[start..start + 8].try_into().unwrap()) as usize;
        for bytes in [len, u64::MAX - 300] {
            let mut entry = table[0];
            entry.byte_count = bytes;
            table.truncate(0);
            table.push(entry);
            f.truncate(at);
            table.write_to(&mut f, &vlr).unwrap();
            let e = super::check(&mut Cursor::new(&f[..]), f.len() as u64).unwrap_err();
            assert!(
                e.contains("chunk 0 of") && e.contains("past the end"),
                "{e}"
            );
        }
    }

    fn walk(f: &[u8]) -> Result<u64, String> {
        super::walk(&mut Cursor::new(f), f.len() as u64)
    }

    #[test]
    fn a_layered_file_passes_and_a_layer_past_the_end_is_refused() {
        let f = layered_laz(200);
        assert_eq!(walk(&f), Ok(1));
        let vlr = super::laszip_vlr(&mut Cursor::new(&f[..]), f.len() as u64).unwrap();
        let start = u64::from(u32::from_le_bytes(f[96..100].try_into().unwrap()));
        let starts = super::table_starts(&mut Cursor::new(&f[..]), &vlr, start, f.len() as u64);
        assert_eq!(starts, vec![start + 8]);
        // The first chunk's first layer size: after the point data offset's 8-byte
        // chunk table offset, the raw first point (30 bytes) and the count.
        let start = u32::from_le_bytes(f[96..100].try_into().unwrap()) as usize;
        let at = start + 8 + 30 + 4;
        let mut bad = f.clone();
        bad[at..at + 4].copy_from_slice(&2_225_864_704u32.to_le_bytes());
        let e = walk(&bad).unwrap_err();
        assert!(
            e.contains("LAZ chunk 0") && e.contains("layer 0 of 2225864704 bytes"),
            "{e}"
        );
        // las opens it without complaint: only reading the points would allocate.
        assert!(las::Reader::new(Cursor::new(bad)).is_ok());
        // A later layer whose size alone fits but not after the others.
        let mut bad = f.clone();
        let k = at + 4 * 8;
        bad[k..k + 4].copy_from_slice(&(f.len() as u32).to_le_bytes());
        let e = walk(&bad).unwrap_err();
        assert!(e.contains("layer 8 of"), "{e}");
    }

    #[test]
    fn files_that_are_not_layered_pass_without_a_walk() {
        let mut b = las::Builder::from((1, 2));
        b.point_format = las::point::Format::new(1).unwrap();
        b.point_format.is_compressed = true;
        let mut w = las::Writer::new(Cursor::new(Vec::new()), b.into_header().unwrap()).unwrap();
        w.write_point(las::Point {
            gps_time: Some(0.0),
            ..las::Point::default()
        })
        .unwrap();
        let f = w.into_inner().unwrap().into_inner();
        assert_eq!(walk(&f), Ok(0));
        assert_eq!(walk(b"LASF"), Ok(0));
    }

    #[test]
    fn real_layered_tiles_pass() {
        let Some(dir) = std::env::var_os("VCTP_REALDATA") else {
            eprintln!("skipped: VCTP_REALDATA is not set");
            return;
        };
        let path = std::path::Path::new(&dir).join("las/pdal_ign_lidarhd_tile.laz");
        let f = std::fs::read(&path).unwrap();
        let chunks = walk(&f).unwrap();
        println!("{}: {chunks} chunks walked", path.display());
        assert!(chunks >= 1);
        // The chunk table names the same chunks the sequential walk found.
        let mut c = Cursor::new(&f[..]);
        let vlr = super::laszip_vlr(&mut c, f.len() as u64).unwrap();
        let start = u64::from(u32::from_le_bytes(f[96..100].try_into().unwrap()));
        let starts = super::table_starts(&mut c, &vlr, start, f.len() as u64);
        assert_eq!(starts.len() as u64, chunks);
    }
}
