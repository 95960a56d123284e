//! The hardened record loop of [`super::for_each_record`] over a reader instead of
//! bytes in memory, for inputs too big to hold (ROS 2 bags of several GB;
//! docs/reliability.md §5): the input is read one top-level record at a time, each
//! checked by [`super::check_record`] (the framing pre-pass, record by record)
//! before the `LinearReader` sees any of its bytes, so memory is one record (a
//! chunk) plus the reader's decompressed chunk, whatever the input's size. The
//! checks and limits are those of the in-memory loop; what differs is only which
//! error a file with several faults reports first (the in-memory loop checks all
//! framing before any record).

use super::framing::{check_record, FramingError};
use super::linear::{count_decompressed, hardened_reader};
use super::reader::file_too_large;
use super::{ReadLimits, RecordingError};
use mcap::records::op;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};
use std::io::Read;

/// Bytes read at a time after the footer.
const TAIL_READ: usize = 64 << 10;

/// Where the feeder is in the input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    /// Before the start magic.
    Magic,
    /// Top-level records, each read whole and checked.
    Records,
    /// After the footer (or input without the MCAP magic): raw bytes, for the
    /// reader's own end-magic and trailing-bytes checks.
    Tail,
    /// Nothing more is given (after a record longer than the limit: the reader
    /// refuses its header).
    Done,
}

/// Reads the input in checked pieces for the reader.
struct Feeder<R: Read> {
    input: std::io::Take<R>,
    /// Length of the input at opening, bytes (for the framing errors' figures).
    len: u64,
    limits: ReadLimits,
    part: Part,
    /// The current piece and how much of it was given.
    piece: Vec<u8>,
    given: usize,
    /// Input offset of the piece's first byte.
    piece_offset: u64,
    /// Bytes read from the input so far.
    read: u64,
}

impl<R: Read> Feeder<R> {
    /// Reads up to `n` bytes into `out` (appended); how many.
    fn read_up_to(&mut self, out: &mut Vec<u8>, n: usize) -> Result<usize, RecordingError> {
        let start = out.len();
        out.resize(start + n, 0);
        let mut got = 0;
        while got < n {
            match self.input.read(&mut out[start + got..]) {
                Ok(0) => break,
                Ok(k) => got += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(cause) => return Err(RecordingError::Io { op: "read", cause }),
            }
        }
        out.truncate(start + got);
        self.read += got as u64;
        if self.read > self.limits.max_file_bytes {
            return Err(file_too_large(self.read, &self.limits));
        }
        Ok(got)
    }

    /// Loads the next piece (empty at the end of the input).
    fn next_piece(&mut self) -> Result<(), RecordingError> {
        let framing = |cause| RecordingError::Framing { cause };
        let mut piece = std::mem::take(&mut self.piece);
        piece.clear();
        self.piece_offset = self.read;
        self.given = 0;
        match self.part {
            Part::Done => {}
            Part::Magic => {
                self.read_up_to(&mut piece, mcap::MAGIC.len())?;
                self.part = if piece == mcap::MAGIC {
                    Part::Records
                } else {
                    Part::Tail
                };
            }
            Part::Tail => {
                self.read_up_to(&mut piece, TAIL_READ)?;
            }
            Part::Records => {
                let offset = self.read;
                let have = self.read_up_to(&mut piece, 9)?;
                if have == mcap::MAGIC.len() && piece == mcap::MAGIC {
                    // The end magic with no footer before it: the reader's error.
                    self.part = Part::Tail;
                } else if have > 0 && have < 9 {
                    return Err(framing(FramingError::TruncatedHeader {
                        offset,
                        have: have as u64,
                    }));
                } else if have == 9 {
                    let opcode = piece[0];
                    let mut len_bytes = [0u8; 8];
                    len_bytes.copy_from_slice(&piece[1..9]);
                    let len = u64::from_le_bytes(len_bytes);
                    let available = self.len.saturating_sub(offset + 9);
                    if len > available {
                        return Err(framing(FramingError::RecordOverflows {
                            offset,
                            opcode,
                            len,
                            available,
                        }));
                    }
                    if len > self.limits.max_record_bytes as u64 {
                        // The reader refuses the header itself; nothing after it.
                        self.part = Part::Done;
                    } else {
                        let body = self.read_up_to(&mut piece, len as usize)?;
                        if (body as u64) < len {
                            return Err(framing(FramingError::RecordOverflows {
                                offset,
                                opcode,
                                len,
                                available: body as u64,
                            }));
                        }
                        check_record(&piece, offset).map_err(framing)?;
                        if opcode == op::FOOTER {
                            self.part = Part::Tail;
                        }
                    }
                }
            }
        }
        self.piece = piece;
        Ok(())
    }

    /// Gives the reader up to `want` bytes; 0 at the end of the input.
    fn give(&mut self, reader: &mut LinearReader, want: usize) -> Result<usize, RecordingError> {
        if self.given == self.piece.len() {
            self.next_piece()?;
        }
        let rest = &self.piece[self.given..];
        let n = want.min(rest.len());
        let buf = reader.insert(n);
        let n = n.min(buf.len());
        buf[..n].copy_from_slice(&rest[..n]);
        reader.notify_read(n);
        self.given += n;
        Ok(n)
    }

    /// Whether any input is left after what was given (bytes after the end magic).
    fn has_more(&mut self) -> Result<bool, RecordingError> {
        if self.given < self.piece.len() {
            return Ok(true);
        }
        let mut one = Vec::new();
        Ok(self.part != Part::Done && self.read_up_to(&mut one, 1)? > 0)
    }

    /// Input offset of the next byte to give.
    fn offset(&self) -> u64 {
        self.piece_offset + self.given as u64
    }
}

/// Feeds `input` (`len` bytes at opening) through the hardened linear reader and
/// hands every record (index, opcode, body) to `on_record` in file order, as
/// [`super::for_each_record`] does for bytes (see the module docs). `on_record`
/// returns whether to go on: `false` stops reading (the rest of the input is then
/// not checked).
pub fn for_each_record_in<R: Read, E: From<RecordingError>>(
    input: R,
    len: u64,
    limits: &ReadLimits,
    mut on_record: impl FnMut(usize, u8, &[u8]) -> Result<bool, E>,
) -> Result<(), E> {
    if len > limits.max_file_bytes {
        return Err(file_too_large(len, limits).into());
    }
    let mut feeder = Feeder {
        input: input.take(limits.max_file_bytes.saturating_add(1)),
        len,
        limits: *limits,
        part: Part::Magic,
        piece: Vec::new(),
        given: 0,
        piece_offset: 0,
        read: 0,
    };
    let mut reader = hardened_reader(limits);
    let mut record = 0usize;
    let mut decompressed = 0u64;
    while let Some(event) = reader.next_event() {
        let event = event.map_err(|cause| RecordingError::Container {
            record,
            offset: feeder.offset() as usize,
            cause,
        })?;
        let (opcode, body) = match event {
            LinearReadEvent::ReadRequest(want) => {
                feeder.give(&mut reader, want)?;
                continue;
            }
            LinearReadEvent::Record { opcode, data } => (opcode, data),
        };
        count_decompressed(&mut decompressed, body, limits)?;
        let go_on = on_record(record, opcode, body)?;
        record += 1;
        if !go_on {
            return Ok(());
        }
    }
    if feeder.has_more()? {
        return Err(RecordingError::Container {
            record,
            offset: feeder.offset() as usize,
            cause: mcap::McapError::BytesAfterEndMagic,
        }
        .into());
    }
    Ok(())
}
