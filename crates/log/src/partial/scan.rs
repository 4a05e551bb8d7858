//! The records of an MCAP file read by their headers, without parsing them: where the
//! complete records of a partial log end and what follows them ([`Tail`]), damage in the
//! middle, and the bounds that keep the reading of any input bounded
//! ([`MAX_RECORD_BYTES`], [`MAX_TORN_TAIL_BYTES`]).

use std::fs::File;
use std::io;

/// Largest record [bytes] (a chunk, compressed or not, or any other record) that
/// [`recover`] reads: 256 MiB. qcar's chunks hold 0.5 s of log (some 300 kB, at most the
/// writer's 1 MiB); the bound keeps the memory of a recovery bounded whatever the input.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// How the complete records of a partial log end: what [`recover`] found after them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Tail {
    /// The file is a finished MCAP file (a footer and the closing magic): nothing dropped.
    Finished,
    /// The file ends after a complete record: nothing dropped.
    Clean,
    /// A chunk the writer had started and not finished (its length still the writer's
    /// placeholder): a run killed while writing it.
    UnfinishedChunk,
    /// The file ends inside a record (or inside a record's 9-byte header): a run killed
    /// while the operating system was writing it, or a copy cut short.
    CutRecord,
    /// Only zeros follow (a file system that had grown the file and not yet written it when
    /// the machine stopped).
    Zeros,
}

impl Tail {
    /// What the dropped bytes were, for the recover report.
    pub fn describe(&self) -> &'static str {
        match self {
            Tail::Finished | Tail::Clean => "nothing",
            Tail::UnfinishedChunk => "an unfinished chunk: the run was killed writing it",
            Tail::CutRecord => {
                "the file ends inside a record: the run was killed writing it, or the file \
                 was cut short"
            }
            Tail::Zeros => {
                "zeros at the end, and the record they cut if any: the machine stopped before \
                 the file system wrote them"
            }
        }
    }
}

/// The complete records of a log: where they end and what follows them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Scan {
    /// The end [bytes from the start of the file] of the last complete record.
    pub(super) end: u64,
    /// What follows `end` when the file holds nothing damaged before its end.
    pub(super) tail: Tail,
    /// Damage found at `end` (a record that cannot be there): nothing after `end` is read.
    pub(super) damage: Option<String>,
}

/// Where a Schema or Channel record's length-prefixed strings (and the Channel's metadata
/// map) do not fit in the record's `data`: the damage, or `None`. The Schema's data field is
/// checked by mcap's parser itself; a Message has no prefixed field.
pub(super) fn strings_overrun(opcode: u8, data: &[u8]) -> Option<String> {
    type Walk = std::result::Result<(), String>;
    let record = if opcode == op::SCHEMA {
        "schema"
    } else {
        "channel"
    };
    let overrun = |what: &str, need: u64, at: usize, end: usize| {
        format!(
            "a {record} record whose {what} needs {need} bytes at byte {at} of its {} (the \
             field ends at byte {end})",
            data.len()
        )
    };
    // a 4-byte length at `at`, within `..end`
    let length = |what: &str, at: usize, end: usize| -> std::result::Result<u64, String> {
        match data.get(at..at + 4) {
            Some(b) if at + 4 <= end => Ok(u64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
            _ => Err(overrun(what, 4, at, end)),
        }
    };
    // a string at `*at` within `..end`: its length and its bytes
    let string = |what: &str, at: &mut usize, end: usize| -> Walk {
        let n = length(what, *at, end)?;
        if n > (end - *at - 4) as u64 {
            return Err(overrun(what, 4 + n, *at, end));
        }
        *at += 4 + n as usize;
        Ok(())
    };
    let end = data.len();
    let walk = || -> Walk {
        if opcode == op::SCHEMA {
            let mut at = 2; // the schema id
            string("name", &mut at, end)?;
            string("encoding", &mut at, end)
        } else if opcode == op::CHANNEL {
            let mut at = 4; // the channel and schema ids
            string("topic", &mut at, end)?;
            string("message encoding", &mut at, end)?;
            let map = length("metadata", at, end)?;
            if map > (end - at - 4) as u64 {
                return Err(overrun("metadata", 4 + map, at, end));
            }
            at += 4;
            let map_end = at + map as usize;
            while at < map_end {
                string("metadata key", &mut at, map_end)?;
                string("metadata value", &mut at, map_end)?;
            }
            Ok(())
        } else {
            Ok(())
        }
    };
    walk().err()
}

/// MCAP's record opcodes (the specification's 0x01 … 0x0F).
pub(super) mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const LAST: u8 = 0x0f;
    /// Opcodes from here on are private records of other writers (skipped by readers).
    pub const PRIVATE: u8 = 0x80;
}

/// The most bytes a torn tail holds [bytes]: 4 MiB. A killed qcar run leaves one unfinished
/// chunk (the writer closes a chunk at 1 MiB of messages at most, compressed to less), so a
/// record that runs past the end of the file with more than this after its start is a
/// damaged length, not a cut.
pub const MAX_TORN_TAIL_BYTES: u64 = 4 << 20;

/// Fewest zeros at the end of a file [bytes] that are read as a file system's unwritten tail
/// rather than as data that happens to end in zeros.
pub(super) const MIN_ZERO_TAIL_BYTES: u64 = 64;

/// Walks the records of an MCAP file of `len` bytes (after the magic) by their headers (an
/// opcode byte, a little-endian u64 length, that many bytes), reading only the headers and
/// seeking over the bodies, and tells a torn tail (what a killed run or a cut copy leaves,
/// see [`Tail`]) from damage in the middle: an opcode MCAP does not define (0x00, 0x10 …
/// 0x7F: zeros or overwritten bytes), a header record after the start, a footer that is not
/// the file's last record, a chunk or message index whose length disagrees with the sizes
/// inside it, the writer's placeholder length on a chunk whose header is not the
/// placeholder's, a length over [`MAX_RECORD_BYTES`], and a record that runs past the end
/// of the file more than [`MAX_TORN_TAIL_BYTES`] from it. Zeros from anywhere to the end of
/// the file (at least [`MIN_ZERO_TAIL_BYTES`]) are a torn tail: the records up to the first
/// of them are walked.
pub(super) fn scan_records(file: &mut File, len: u64) -> io::Result<Scan> {
    let zeros_from = trailing_zeros_start(file, len)?;
    let zero_tail = len - zeros_from >= MIN_ZERO_TAIL_BYTES;
    let end = if zero_tail { zeros_from } else { len };
    let mut scan = walk_records(file, end, len, zeros_from)?;
    if zero_tail && scan.damage.is_none() {
        // a complete record whose own last few bytes are zeros (an index entry of zeros)
        // ends inside the run of zeros: it is kept
        if scan.tail == Tail::CutRecord && scan.end + 9 <= zeros_from {
            use std::io::{Read as _, Seek as _, SeekFrom};
            let mut header = [0u8; 9];
            file.seek(SeekFrom::Start(scan.end))?;
            file.read_exact(&mut header)?;
            let length = u64::from_le_bytes(header[1..].try_into().unwrap());
            if let Some(record_end) = (scan.end + 9).checked_add(length)
                && record_end <= len
                && record_end - zeros_from.min(record_end) < MIN_ZERO_TAIL_BYTES
            {
                scan = walk_records(file, record_end, len, zeros_from)?;
            }
        }
        if scan.damage.is_none() {
            scan.tail = Tail::Zeros;
            // more zeros than a killed run's tail: data the file system lost, or overwritten
            if len - zeros_from > MAX_TORN_TAIL_BYTES {
                scan.damage = Some(format!(
                    "at byte {zeros_from} of {len}: the last {} bytes are zeros, more than a \
                     killed run leaves ({MAX_TORN_TAIL_BYTES} bytes): the file system lost \
                     data, or the file was overwritten",
                    len - zeros_from
                ));
            }
        }
    }
    Ok(scan)
}

/// [`scan_records`] over the first `end` bytes of a file of `len` bytes.
pub(super) fn walk_records(
    file: &mut File,
    end: u64,
    len: u64,
    zeros_from: u64,
) -> io::Result<Scan> {
    let walk = Walk {
        end,
        len,
        zeros_from,
    };
    let mut at = mcap::MAGIC.len() as u64;
    loop {
        if at == end {
            return Ok(walk.torn(at, Tail::Clean));
        }
        if end - at < 9 {
            return Ok(walk.torn(at, Tail::CutRecord));
        }
        let mut header = [0u8; 9];
        read_at(file, at, &mut header)?;
        let record = Header {
            at,
            opcode: header[0],
            length: u64_at(&header, 1),
        };
        if let Some(scan) = walk.check(file, &record)? {
            return Ok(scan);
        }
        at = record.body() + record.length;
    }
}

/// A record's header in the walk of [`walk_records`].
pub(super) struct Header {
    /// Where the record starts [bytes from the start of the file].
    at: u64,
    /// Its opcode.
    opcode: u8,
    /// The length of its body it declares [bytes].
    length: u64,
}

impl Header {
    /// Where the body starts, after the opcode and the length.
    fn body(&self) -> u64 {
        self.at + 9
    }
}

/// The bounds of the walk of [`walk_records`]: the first `end` bytes of a file of `len`
/// bytes whose trailing zeros start at `zeros_from`.
pub(super) struct Walk {
    end: u64,
    len: u64,
    zeros_from: u64,
}

impl Walk {
    /// The walk ends at `at` with a torn tail (or none).
    fn torn(&self, at: u64, tail: Tail) -> Scan {
        Scan {
            end: at,
            tail,
            damage: None,
        }
    }

    /// The walk ends at `at`, at damage.
    fn damaged(&self, at: u64, why: String) -> Scan {
        Scan {
            end: at,
            tail: Tail::CutRecord,
            damage: Some(format!("at byte {at} of {}: {why}", self.len)),
        }
    }

    /// A record cut by the end of the data is a torn tail only if it could be the last one
    /// written: no more than a torn tail's bytes from its start to the end.
    fn cut(&self, at: u64, what: &str, length: u64) -> Scan {
        if self.end - at <= MAX_TORN_TAIL_BYTES {
            self.torn(at, Tail::CutRecord)
        } else {
            self.damaged(
                at,
                format!(
                    "{what} that declares {length} bytes, more than the {} left; a torn tail \
                     is at most {MAX_TORN_TAIL_BYTES} bytes, so the length is damaged",
                    self.end - at - 9
                ),
            )
        }
    }

    /// Whether the body of record `r` ends within the data.
    fn fits(&self, r: &Header) -> bool {
        r.body()
            .checked_add(r.length)
            .is_some_and(|e| e <= self.end)
    }

    /// The end of the walk at record `r`, or `None` to go on after it.
    fn check(&self, file: &mut File, r: &Header) -> io::Result<Option<Scan>> {
        let at = r.at;
        if r.opcode == 0 && at >= self.zeros_from {
            // a few zeros after a complete record, to the end: the unwritten tail too
            return Ok(Some(self.torn(at, Tail::Zeros)));
        }
        if r.opcode == 0 || (op::LAST < r.opcode && r.opcode < op::PRIVATE) {
            return Ok(Some(self.damaged(
                at,
                format!(
                    "{:#04x} is not an MCAP record (zeroed or overwritten bytes)",
                    r.opcode
                ),
            )));
        }
        let end = match r.opcode {
            op::HEADER if at != mcap::MAGIC.len() as u64 => {
                Some(self.damaged(at, "a second header record".to_string()))
            }
            op::FOOTER => Some(self.footer(file, r)?),
            op::CHUNK if r.length == u64::MAX => Some(self.placeholder_chunk(file, r)?),
            op::CHUNK => self.chunk(file, r)?,
            op::MESSAGE_INDEX => self.message_index(file, r)?,
            _ => None,
        };
        if end.is_some() {
            return Ok(end);
        }
        if !self.fits(r) {
            if r.length > MAX_RECORD_BYTES as u64 {
                return Ok(Some(self.damaged(
                    at,
                    format!(
                        "a record (opcode {:#04x}) that declares {} bytes, more than the file \
                         holds and than any record qcar reads ({MAX_RECORD_BYTES} bytes)",
                        r.opcode, r.length
                    ),
                )));
            }
            let what = format!("a record (opcode {:#04x})", r.opcode);
            return Ok(Some(self.cut(at, &what, r.length)));
        }
        Ok(None)
    }

    /// A footer (20 bytes) is the last record, followed only by the magic.
    fn footer(&self, file: &mut File, r: &Header) -> io::Result<Scan> {
        let (at, len) = (r.at, self.len);
        let after = r.body() + 20;
        if r.length == 20 && after + 8 == len && self.end == len {
            let mut magic = [0u8; 8];
            read_at(file, after, &mut magic)?;
            if magic[..] == mcap::MAGIC[..] {
                return Ok(self.torn(len, Tail::Finished));
            }
        }
        if self.end - at <= 9 + 20 + 8 && r.length == 20 {
            // the footer or the magic after it cut short: a finish that was killed
            return Ok(self.torn(at, Tail::CutRecord));
        }
        Ok(self.damaged(
            at,
            format!(
                "a footer record {} bytes before the end of the file",
                len - at
            ),
        ))
    }

    /// A chunk with the writer's placeholder length: start and end time 0, uncompressed
    /// size and CRC all ones (what of it the file holds), and the file's last record.
    fn placeholder_chunk(&self, file: &mut File, r: &Header) -> io::Result<Scan> {
        let at = r.at;
        let mut fixed = [0u8; 28];
        let n = (self.end - r.body()).min(28) as usize;
        read_at(file, r.body(), &mut fixed[..n])?;
        let placeholder = [0u8; 16]
            .iter()
            .chain([0xffu8; 12].iter())
            .copied()
            .collect::<Vec<u8>>();
        if fixed[..n] != placeholder[..n] {
            return Ok(self.damaged(
                at,
                "a chunk with the writer's placeholder length whose header is not the \
                 placeholder's (bytes of 0xff over a chunk?)"
                    .to_string(),
            ));
        }
        if self.end - at > MAX_TORN_TAIL_BYTES {
            return Ok(self.damaged(
                at,
                format!(
                    "an unfinished chunk {} bytes before the end: a killed run's unfinished \
                     chunk is its last record, at most {MAX_TORN_TAIL_BYTES} bytes",
                    self.end - at
                ),
            ));
        }
        Ok(self.torn(at, Tail::UnfinishedChunk))
    }

    /// A chunk: start, end time, uncompressed size (3 × u64), CRC (u32), the compression
    /// (u32 length + name), the compressed size (u64), then the records, whose length must
    /// be the chunk's less its header.
    fn chunk(&self, file: &mut File, r: &Header) -> io::Result<Option<Scan>> {
        let (at, body, length) = (r.at, r.body(), r.length);
        let fits = self.fits(r);
        let mut fixed = [0u8; 32];
        if self.end - body < 32 {
            return Ok(Some(self.cut(at, "a chunk", length)));
        }
        read_at(file, body, &mut fixed)?;
        let name_len = u64::from(u32::from_le_bytes(fixed[28..32].try_into().unwrap()));
        if name_len > 64 || (fits && 32 + name_len + 8 > length) {
            return Ok(Some(self.damaged(
                at,
                format!("a chunk whose compression name is {name_len} bytes long"),
            )));
        }
        let size_at = body + 32 + name_len;
        if size_at + 8 > self.end {
            return Ok(Some(self.cut(at, "a chunk", length)));
        }
        let mut size = [0u8; 8];
        read_at(file, size_at, &mut size)?;
        let compressed = u64::from_le_bytes(size);
        if (32 + name_len + 8).checked_add(compressed) != Some(length) {
            return Ok(Some(self.damaged(
                at,
                format!(
                    "a chunk {length} bytes long whose header says {compressed} bytes of \
                     records"
                ),
            )));
        }
        if !fits {
            return Ok(Some(self.cut(at, "a chunk", length)));
        }
        // an uncompressed chunk's records are read from the file as they are: their headers
        // must tile the chunk exactly (a length past the chunk's end made the reader run on
        // into the next records, or into the end of the file)
        if name_len == 0
            && let Some(why) = untiled_records(file, size_at + 8, body + length)?
        {
            return Ok(Some(
                self.damaged(at, format!("an uncompressed chunk {why}")),
            ));
        }
        Ok(None)
    }

    /// A message index: channel id (u16), the entries' byte length (u32), 16 bytes per
    /// entry; checked whenever the file holds them, whether or not the record fits.
    fn message_index(&self, file: &mut File, r: &Header) -> io::Result<Option<Scan>> {
        let (at, body, length) = (r.at, r.body(), r.length);
        if length < 6 {
            return Ok(Some(
                self.damaged(at, format!("a message index {length} bytes long")),
            ));
        }
        if self.end - body >= 6 {
            let mut fixed = [0u8; 6];
            read_at(file, body, &mut fixed)?;
            let entries = u64::from(u32::from_le_bytes(fixed[2..6].try_into().unwrap()));
            if entries + 6 != length || entries % 16 != 0 {
                return Ok(Some(self.damaged(
                    at,
                    format!(
                        "a message index {length} bytes long whose entries take {entries} \
                         bytes"
                    ),
                )));
            }
        }
        if !self.fits(r) {
            return Ok(Some(self.cut(at, "a message index", length)));
        }
        Ok(None)
    }
}

/// Reads `buf.len()` bytes of `file` at `pos`.
pub(super) fn read_at(file: &mut File, pos: u64, buf: &mut [u8]) -> io::Result<()> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    file.seek(SeekFrom::Start(pos))?;
    file.read_exact(buf)
}

/// The little-endian u64 at byte `i` of `b`.
pub(super) fn u64_at(b: &[u8], i: usize) -> u64 {
    u64::from_le_bytes(b[i..i + 8].try_into().unwrap())
}

/// Whether the record headers in `[from, to)` of `file` tile it exactly: `None` if they
/// do, else what is wrong. Reads the range at once (a chunk, at most the record bound the
/// walk allows).
pub(super) fn untiled_records(file: &mut File, from: u64, to: u64) -> io::Result<Option<String>> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let n = (to - from) as usize;
    if n > MAX_RECORD_BYTES {
        return Ok(Some(format!("of {n} bytes, more than {MAX_RECORD_BYTES}")));
    }
    let mut buf = vec![0u8; n];
    file.seek(SeekFrom::Start(from))?;
    file.read_exact(&mut buf)?;
    let mut at = 0usize;
    while at < n {
        if n - at < 9 {
            return Ok(Some(format!(
                "whose last {} bytes are too few for a record header",
                n - at
            )));
        }
        let length = u64::from_le_bytes(buf[at + 1..at + 9].try_into().unwrap());
        // a chunk holds schemas, channels and messages (and other writers' private records)
        let opcode = buf[at];
        if !matches!(opcode, 0x03..=0x05) && opcode < op::PRIVATE {
            return Ok(Some(format!(
                "that holds a record of opcode {opcode:#04x} at offset {at} (a chunk holds \
                 schemas, channels and messages)"
            )));
        }
        match (at as u64 + 9).checked_add(length) {
            Some(next) if next <= n as u64 => at = next as usize,
            _ => {
                return Ok(Some(format!(
                    "whose record at offset {at} (opcode {:#04x}) declares {length} bytes, past \
                     the chunk's end",
                    buf[at]
                )));
            }
        }
    }
    Ok(None)
}

/// Where the run of zeros that ends the file of `len` bytes starts (`len` when its last byte
/// is not zero), read backwards in blocks.
pub(super) fn trailing_zeros_start(file: &mut File, len: u64) -> io::Result<u64> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let floor = mcap::MAGIC.len() as u64;
    let mut start = len;
    let mut block = vec![0u8; 64 << 10];
    while start > floor {
        let n = (start - floor).min(block.len() as u64) as usize;
        file.seek(SeekFrom::Start(start - n as u64))?;
        file.read_exact(&mut block[..n])?;
        match block[..n].iter().rposition(|&b| b != 0) {
            Some(i) => return Ok(start - n as u64 + i as u64 + 1),
            None => start -= n as u64,
        }
    }
    Ok(start)
}

/// The start of the record of the complete records (from the magic on) that holds byte
/// `pos` (the last record's start when `pos` lies beyond them).
pub(super) fn record_holding(file: &mut File, pos: u64) -> io::Result<u64> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let mut at = mcap::MAGIC.len() as u64;
    loop {
        let mut header = [0u8; 9];
        file.seek(SeekFrom::Start(at))?;
        if file.read_exact(&mut header).is_err() {
            return Ok(at);
        }
        let length = u64::from_le_bytes(header[1..].try_into().unwrap());
        match (at + 9).checked_add(length) {
            Some(next) if next <= pos => at = next,
            _ => return Ok(at),
        }
    }
}
