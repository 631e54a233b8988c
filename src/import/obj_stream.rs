//! The OBJ text on its way to `tobj`, and the scan beside tobj's parse that records what tobj
//! does not report: smoothing groups, face, line and point counts, and indices tobj cannot read
//! right. The scan runs on a second thread, so it costs the parse nothing but a core that would
//! otherwise idle: over a text in memory (and files up to [`WHOLE_FILE_BYTES`], read at once)
//! while tobj reads the same bytes, and over larger files block by block as a reading thread
//! hands them to tobj, so no copy of the whole file is kept.
//!
//! The scan is a guard too. tobj resolves an index into its arrays with unchecked arithmetic,
//! which wraps (overflow checks are off for tobj in every profile) for a relative index before
//! the start of the file and for a normal index past 2^62: it can read a wrong texture
//! coordinate or normal without an error. Such a line is recorded, and the import fails there.

use std::io::{BufRead, Read};
use std::path::Path;
use std::sync::mpsc;

use super::{ImportError, MAX_FILE_BYTES, Progress, open_limited};

/// The largest smoothing group kept apart from the others.
pub(super) const MAX_SMOOTHING_GROUP: u32 = (1 << 31) - 1;

/// Bytes per block handed to tobj by the reading thread (plus the rest of the line it ends in):
/// the first blocks are small, so the parse starts at once, and each doubles up to the most.
const FIRST_BLOCK_BYTES: usize = 16 << 10;
const BLOCK_BYTES: usize = 1 << 20;
/// Blocks read ahead of the parse.
const BLOCKS_AHEAD: usize = 4;
/// Whole files up to this size are read at once; larger ones stream from the reading thread.
const WHOLE_FILE_BYTES: u64 = 1 << 20;
/// Texts in memory shorter than this are scanned before the parse, on the parse's thread: a
/// thread's start costs more.
const SCAN_ALONGSIDE_BYTES: usize = 64 << 10;
/// A parse of a text in memory reports its progress (and sees a cancel) every this many bytes.
const REPORT_BYTES: usize = 1 << 20;
/// An index of at least this magnitude is refused: no file holds that many elements, and tobj's
/// arithmetic wraps for normal indices past about 2^62.
const MAX_INDEX_MAGNITUDE: u64 = 1 << 62;

/// Where the OBJ text comes from.
#[derive(Clone, Copy)]
pub(super) enum Source<'a> {
    Bytes(&'a [u8]),
    File(&'a Path),
}

/// What the scan records that tobj does not report.
#[derive(Debug, Default)]
pub(super) struct Scan {
    /// Where the smoothing group changes: (index of the first face with three or more corners
    /// after the change, the group). Faces before any `s` are in group 1 (smooth); 0 is `s off`.
    pub group_runs: Vec<(usize, u32)>,
    pub has_smoothing_groups: bool,
    /// Faces with three or more corners.
    pub faces: usize,
    /// `f` lines of any length (tobj keeps only those of three or more corners).
    pub face_lines: usize,
    /// `l` lines and `f` lines of two corners.
    pub lines: usize,
    /// `p` lines and `f` lines of one corner.
    pub points: usize,
    /// The first line with an index tobj may read wrong: 0, relative (negative) before the start
    /// of the file, or of magnitude [`MAX_INDEX_MAGNITUDE`] or more.
    pub misread_index_line: Option<usize>,
    /// Counts of `v`, `vt` and `vn` lines seen.
    seen: [i64; 3],
    line_number: usize,
    group: u32,
}

impl Scan {
    /// The smoothing group of each of `count` faces from face `start` on.
    pub fn groups(&self, start: usize, count: usize) -> Vec<u32> {
        let mut out = Vec::with_capacity(count);
        let run_at = self.group_runs.partition_point(|&(first, _)| first <= start);
        let mut group = if run_at == 0 { 1 } else { self.group_runs[run_at - 1].1 };
        let mut runs = self.group_runs[run_at..].iter().peekable();
        for face in start..start + count {
            while let Some(&&(first, g)) = runs.peek() {
                if first > face {
                    break;
                }
                group = g;
                runs.next();
            }
            out.push(group);
        }
        out
    }

    /// The scan of a whole text.
    pub(super) fn of(text: &[u8]) -> Self {
        let mut scan = Self::default();
        scan.block(text);
        scan
    }

    /// Scans the lines of `block` (a last line may lack its line end).
    fn block(&mut self, block: &[u8]) {
        let mut rest = block;
        while !rest.is_empty() {
            let (line, after) = match memchr::memchr(b'\n', rest) {
                Some(end) => (&rest[..end], &rest[end + 1..]),
                None => (rest, &[][..]),
            };
            rest = after;
            self.line_number += 1;
            if !self.line(line) && self.misread_index_line.is_none() {
                self.misread_index_line = Some(self.line_number);
            }
        }
    }

    /// One line; `false` where it holds an index tobj may read wrong.
    #[inline]
    fn line(&mut self, line: &[u8]) -> bool {
        // The lines of most files, without splitting words.
        match line {
            [b'v', b' ' | b'\t', ..] => self.seen[0] += 1,
            [b'v', b't', b' ' | b'\t', ..] => self.seen[1] += 1,
            [b'v', b'n', b' ' | b'\t', ..] => self.seen[2] += 1,
            [b'f', b' ' | b'\t', rest @ ..] => return self.face(rest),
            [b'#', ..] | [] => {}
            _ => return self.other_line(line),
        }
        true
    }

    /// A line of another kind, or one with leading whitespace.
    fn other_line(&mut self, line: &[u8]) -> bool {
        let trimmed = line.trim_ascii_start();
        let Some(&first) = trimmed.first() else { return true };
        if !first.is_ascii() {
            // A line may start with Unicode whitespace, which tobj skips too.
            let text = String::from_utf8_lossy(line);
            let mut words = text.split_whitespace();
            let keyword = words.next().unwrap_or_default().as_bytes().to_vec();
            let rest = words.collect::<Vec<_>>().join(" ");
            return self.element(&keyword, rest.as_bytes());
        }
        let keyword_len = trimmed.iter().position(u8::is_ascii_whitespace).unwrap_or(trimmed.len());
        let (keyword, rest) = trimmed.split_at(keyword_len);
        self.element(keyword, rest)
    }

    /// An `f` line's corners (after the keyword).
    #[inline]
    fn face(&mut self, corners: &[u8]) -> bool {
        let (words, suspect) = corner_words(corners);
        let misread = suspect && self.misread_index(corners);
        self.face_lines += 1;
        match words {
            0 => {}
            1 => self.points += 1,
            2 => self.lines += 1,
            _ => self.faces += 1,
        }
        !misread
    }

    fn element(&mut self, keyword: &[u8], rest: &[u8]) -> bool {
        match keyword {
            b"v" => self.seen[0] += 1,
            b"vt" => self.seen[1] += 1,
            b"vn" => self.seen[2] += 1,
            b"f" => return self.face(rest),
            b"l" | b"p" => {
                if keyword == b"l" {
                    self.lines += 1;
                } else {
                    self.points += 1;
                }
                return !self.misread_index(rest);
            }
            b"s" => {
                self.has_smoothing_groups = true;
                let word = rest.split(u8::is_ascii_whitespace).find(|w| !w.is_empty());
                let group = match word {
                    None | Some(b"off" | b"0") => 0,
                    // Groups past 2^31 - 1 share one: the mesh builder keys flat faces with the
                    // top bit.
                    Some(n) => std::str::from_utf8(n)
                        .ok()
                        .and_then(|n| n.parse::<u32>().ok())
                        .map_or(1, |g| g.min(MAX_SMOOTHING_GROUP)),
                };
                if group != self.current_group() {
                    self.group_runs.push((self.faces, group));
                }
                self.group = group;
            }
            _ => {}
        }
        true
    }

    fn current_group(&self) -> u32 {
        if self.group_runs.is_empty() { 1 } else { self.group }
    }

    /// Whether a corner's relative index counts back past the first element of its kind.
    /// Whether a corner's index is one tobj reads wrong without an error: 0 (tobj takes it for
    /// a missing index), relative and counting back past the first element of its kind, or of
    /// magnitude [`MAX_INDEX_MAGNITUDE`] or more. Corners are split as tobj splits them (at
    /// Unicode whitespace).
    fn misread_index(&self, corners: &[u8]) -> bool {
        let misread = |corner: &[u8]| {
            corner.split(|&b| b == b'/').take(3).enumerate().any(|(slot, part)| {
                let Some(index) = std::str::from_utf8(part).ok().and_then(|p| p.parse::<i64>().ok()) else {
                    return false;
                };
                index == 0 || self.seen[slot].saturating_add(index) < 0 || index.unsigned_abs() >= MAX_INDEX_MAGNITUDE
            })
        };
        if corners.is_ascii() {
            corners.split(u8::is_ascii_whitespace).any(misread)
        } else {
            String::from_utf8_lossy(corners).split_whitespace().any(|c| misread(c.as_bytes()))
        }
    }
}

/// Eight bytes of `bytes` from `at` as one word, padded with spaces past the end. A short
/// tail is shifted out of the last eight bytes (or assembled in a register), never copied
/// through memory: the copy's store, then load, stalls.
#[inline]
fn chunk(bytes: &[u8], at: usize) -> u64 {
    const SPACES: u64 = 0x2020_2020_2020_2020;
    let eight = |from: usize| u64::from_le_bytes(bytes[from..from + 8].try_into().unwrap_or_default());
    if at + 8 <= bytes.len() {
        return eight(at);
    }
    let n = bytes.len() - at;
    if bytes.len() >= 8 {
        return (eight(bytes.len() - 8) >> (8 * (8 - n))) | (SPACES << (8 * n));
    }
    bytes[at..].iter().enumerate().fold(SPACES, |x, (i, &b)| (x & !(0xff << (8 * i))) | (u64::from(b) << (8 * i)))
}

const HIGH_BITS: u64 = 0x8080_8080_8080_8080;
const LOW_SEVEN: u64 = 0x7f7f_7f7f_7f7f_7f7f;

/// What [`Scan::face`] needs of a face's corners: their words (split at bytes up to b' ', as
/// tobj's split at whitespace does wherever tobj can read the corners) counted up to 3, and
/// whether an index may need a closer look ([`Scan::misread_index`]): a `-`, an index starting
/// with `0`, or eight bytes without a separator or `/` (an index of 15 digits or more has such
/// eight). Eight bytes at a time, without branches per byte.
#[inline]
fn corner_words(corners: &[u8]) -> (u32, bool) {
    let mut words = 0;
    let mut suspect = 0;
    // The high bit of the byte after the last separator, and after the last separator or `/`
    // (the line's start counts as both).
    let mut after_separator = 0x80;
    let mut after_boundary = 0x80;
    for at in (0..corners.len()).step_by(8) {
        let x = chunk(corners, at);
        let separators = bytes_below(x, 0x21);
        let word_bytes = !separators & HIGH_BITS;
        // Up to three word starts in this chunk, each set bit cleared in turn.
        let mut starts = word_bytes & ((separators << 8) | after_separator);
        for _ in 0..3 {
            words += u32::from(starts != 0);
            starts &= starts.wrapping_sub(1);
        }
        let boundaries = separators | bytes_equal(x, b'/');
        let zeros = bytes_equal(x, b'0');
        suspect |= bytes_equal(x, b'-') | (zeros & ((boundaries << 8) | after_boundary)) | u64::from(boundaries == 0);
        after_separator = separators >> 56;
        after_boundary = boundaries >> 56;
    }
    (words.min(3), suspect != 0)
}

/// The high bit of each byte of `x` below `limit` (at most 0x80), exactly: no carry crosses
/// bytes.
#[inline]
fn bytes_below(x: u64, limit: u8) -> u64 {
    let at_least = (((x & LOW_SEVEN) + u64::from(0x80 - limit) * 0x0101_0101_0101_0101) | x) & HIGH_BITS;
    !at_least & HIGH_BITS
}

/// The high bit of each byte of `x` that is `byte`, exactly.
#[inline]
fn bytes_equal(x: u64, byte: u8) -> u64 {
    let differs = x ^ (u64::from(byte) * 0x0101_0101_0101_0101);
    // A byte of `differs` is zero where `x` holds `byte`; any other sets its high bit here.
    !((((differs & LOW_SEVEN) + LOW_SEVEN) | differs) & HIGH_BITS) & HIGH_BITS
}

/// The reader tobj parses from.
pub(super) enum TextReader<'a, 'p> {
    Memory(MemoryReader<'a, 'p>),
    Stream(StreamReader<'p>),
}

impl std::io::Read for TextReader<'_, '_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        read_buffered(self, out)
    }
}

impl BufRead for TextReader<'_, '_> {
    #[inline]
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        match self {
            Self::Memory(r) => r.fill_buf(),
            Self::Stream(r) => r.fill_buf(),
        }
    }

    #[inline]
    fn consume(&mut self, amount: usize) {
        match self {
            Self::Memory(r) => r.at += amount,
            Self::Stream(r) => r.at += amount,
        }
    }

    /// tobj reads its text line by line (`BufRead::lines`). Checked one line at a time, as
    /// `read_line` does by default, the UTF-8 check and its call cost about 8 % of the parse on
    /// small files. Instead a text in memory is checked a stretch of lines at a time, a streamed
    /// block on the reading thread, and each line is copied from what was checked.
    fn read_line(&mut self, line: &mut String) -> std::io::Result<usize> {
        match self {
            Self::Memory(r) => r.read_line(line),
            Self::Stream(r) => r.read_line(line),
        }
    }
}

/// `Read::read` of a reader that keeps its own buffer: what `fill_buf` has, as far as `out` holds.
fn read_buffered(reader: &mut impl BufRead, out: &mut [u8]) -> std::io::Result<usize> {
    let available = reader.fill_buf()?;
    let n = available.len().min(out.len());
    out[..n].copy_from_slice(&available[..n]);
    reader.consume(n);
    Ok(n)
}

/// `BufRead::read_line` as the standard library does it: the bytes up to and with the next
/// line end, appended to `line` if they are UTF-8 (else an error, and `line` is left as it was).
fn read_line_checked(reader: &mut impl BufRead, line: &mut String) -> std::io::Result<usize> {
    let mut bytes = Vec::new();
    let read = reader.read_until(b'\n', &mut bytes)?;
    let text = String::from_utf8(bytes)
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "stream did not contain valid UTF-8"))?;
    line.push_str(&text);
    Ok(read)
}

/// How far the parse has come, reported to the import's progress.
struct ParseProgress<'p> {
    path: &'p Path,
    progress: &'p Progress,
    total: u64,
    /// The parse (0 to 1 of the bytes) is reported as this range of the import's fraction.
    fractions: (f32, f32),
}

impl ParseProgress<'_> {
    /// Reports `consumed` bytes parsed; fails once the import is cancelled.
    fn report(&self, consumed: u64) -> std::io::Result<()> {
        let fraction = consumed as f32 / self.total.max(1) as f32;
        let (from, to) = self.fractions;
        self.progress
            .set(self.path, "parsing", from + (to - from) * fraction)
            .map_err(|_| std::io::Error::other("import cancelled"))
    }
}

/// A text in memory, read as a slice is, with a report every [`REPORT_BYTES`].
pub(super) struct MemoryReader<'a, 'p> {
    text: &'a [u8],
    at: usize,
    next_report: usize,
    progress: ParseProgress<'p>,
    /// The lines from `checked_from` on, known to be UTF-8 (they end with a line end or the
    /// text's end).
    checked: &'a str,
    checked_from: usize,
    /// Lines before this are read as `read_line` reads them by default: a stretch here is not
    /// UTF-8, and the line that is not is where the parse fails.
    unchecked_until: usize,
}

impl<'a> MemoryReader<'a, '_> {
    #[inline]
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.at >= self.next_report {
            self.progress.report(self.at as u64)?;
            self.next_report = self.at + REPORT_BYTES;
        }
        Ok(&self.text[self.at.min(self.text.len())..])
    }

    /// The next line (with its line end) appended to `line`, from a stretch of lines checked as
    /// UTF-8 at once.
    fn read_line(&mut self, line: &mut String) -> std::io::Result<usize> {
        let checked_to = self.checked_from + self.checked.len();
        if self.at < self.checked_from || self.at >= checked_to {
            if self.at >= self.text.len() {
                self.fill_buf()?;
                return Ok(0);
            }
            if self.at < self.unchecked_until || !self.check_from_here() {
                return read_line_checked(self, line);
            }
        }
        if self.at >= self.next_report {
            self.progress.report(self.at as u64)?;
            self.next_report = self.at + REPORT_BYTES;
        }
        // `at` is at a line's start, so at a character's; a reader moved otherwise reads on as
        // by default.
        let Some(rest) = self.checked.get(self.at - self.checked_from..) else {
            return read_line_checked(self, line);
        };
        let len = memchr::memchr(b'\n', rest.as_bytes()).map_or(rest.len(), |end| end + 1);
        line.push_str(&rest[..len]);
        self.at += len;
        Ok(len)
    }

    /// Checks the lines of about [`CHECKED_BYTES`] from the current one on; `false` where they
    /// are not UTF-8.
    fn check_from_here(&mut self) -> bool {
        let text: &'a [u8] = self.text;
        let start = self.at;
        let mut end = (start + CHECKED_BYTES).min(text.len());
        end = memchr::memchr(b'\n', &text[end..]).map_or(text.len(), |at| end + at + 1);
        if let Ok(checked) = std::str::from_utf8(&text[start..end]) {
            (self.checked, self.checked_from) = (checked, start);
            true
        } else {
            self.unchecked_until = end;
            false
        }
    }
}

impl std::io::Read for MemoryReader<'_, '_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        read_buffered(self, out)
    }
}

impl BufRead for MemoryReader<'_, '_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        MemoryReader::fill_buf(self)
    }

    fn consume(&mut self, amount: usize) {
        self.at += amount;
    }
}

/// Bytes of lines checked as UTF-8 at once by [`MemoryReader::read_line`].
const CHECKED_BYTES: usize = 64 << 10;

/// A block of the text from the reading thread.
enum Block {
    /// Whole lines, checked as UTF-8 on the reading thread: the parse copies them as they are.
    Lines(String),
    /// Bytes the parse checks line by line (not UTF-8, or a part of one long line).
    Bytes(Vec<u8>),
}

impl Block {
    fn bytes(&self) -> &[u8] {
        match self {
            Self::Lines(text) => text.as_bytes(),
            Self::Bytes(bytes) => bytes,
        }
    }

    fn into_bytes(self) -> Vec<u8> {
        match self {
            Self::Lines(text) => text.into_bytes(),
            Self::Bytes(bytes) => bytes,
        }
    }
}

/// Blocks of whole lines from the reading thread, in the order read.
pub(super) struct StreamReader<'p> {
    blocks: mpsc::Receiver<std::io::Result<Block>>,
    spare: mpsc::Sender<Vec<u8>>,
    current: Block,
    at: usize,
    consumed: u64,
    progress: ParseProgress<'p>,
}

impl StreamReader<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.at >= self.current.bytes().len() {
            self.consumed += self.current.bytes().len() as u64;
            let _ = self.spare.send(std::mem::replace(&mut self.current, Block::Bytes(Vec::new())).into_bytes());
            self.at = 0;
            self.progress.report(self.consumed)?;
            match self.blocks.recv() {
                Ok(Ok(block)) => self.current = block,
                Ok(Err(e)) => return Err(e),
                // The reading thread has sent everything.
                Err(mpsc::RecvError) => {}
            }
        }
        Ok(&self.current.bytes()[self.at..])
    }

    /// The next line appended to `line`: copied from a block of checked lines, else read and
    /// checked as `read_line` does by default.
    fn read_line(&mut self, line: &mut String) -> std::io::Result<usize> {
        if self.at >= self.current.bytes().len() {
            self.fill_buf()?;
        }
        // `at` is at a line's start (so at a character's) in a block of whole lines.
        let rest = match &self.current {
            Block::Lines(text) => text.get(self.at..).filter(|rest| !rest.is_empty()),
            Block::Bytes(_) => None,
        };
        let Some(rest) = rest else { return read_line_checked(self, line) };
        let len = memchr::memchr(b'\n', rest.as_bytes()).map_or(rest.len(), |end| end + 1);
        line.push_str(&rest[..len]);
        self.at += len;
        Ok(len)
    }
}

impl std::io::Read for StreamReader<'_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        read_buffered(self, out)
    }
}

impl BufRead for StreamReader<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        StreamReader::fill_buf(self)
    }

    fn consume(&mut self, amount: usize) {
        self.at += amount;
    }
}

/// Feeds the text of `source` to `parse` with the scan beside it; returns what `parse` returned
/// and the scan (or why the file could not be read). `fractions` is the range of the import's
/// progress the parse covers.
pub(super) fn parse_scanned<T>(
    path: &Path,
    source: Source<'_>,
    progress: &Progress,
    fractions: (f32, f32),
    parse: impl FnOnce(&mut TextReader<'_, '_>) -> T,
) -> (T, Result<Scan, ImportError>) {
    let read_error = |source: std::io::Error| ImportError::Read { path: path.into(), source };
    let whole;
    let text: &[u8] = match source {
        Source::Bytes(bytes) => bytes,
        Source::File(file_path) => {
            let read = open_limited(file_path).and_then(|(file, len)| {
                if len > WHOLE_FILE_BYTES {
                    return Ok(Err((file, len)));
                }
                let mut text = Vec::with_capacity(len as usize + 1);
                file.take(WHOLE_FILE_BYTES + 1).read_to_end(&mut text)?;
                Ok(Ok(text))
            });
            match read {
                Ok(Ok(text)) => {
                    whole = text;
                    &whole
                }
                Ok(Err((file, len))) => return stream(path, file, len, progress, fractions, parse),
                Err(e) => {
                    let parsed = parse(&mut memory_reader(&[], path, progress, fractions));
                    return (parsed, Err(read_error(e)));
                }
            }
        }
    };
    let mut reader = memory_reader(text, path, progress, fractions);
    if text.len() < SCAN_ALONGSIDE_BYTES {
        let scan = Scan::of(text);
        return (parse(&mut reader), Ok(scan));
    }
    std::thread::scope(|scope| {
        let scanning = std::thread::Builder::new().name("obj scan".into()).spawn_scoped(scope, || Scan::of(text));
        let parsed = parse(&mut reader);
        let scan = match scanning {
            Ok(scanning) => {
                scanning.join().map_err(|_| read_error(std::io::Error::other("the scanning thread failed")))
            }
            // No thread to spare: scan after the parse.
            Err(_) => Ok(Scan::of(text)),
        };
        (parsed, scan)
    })
}

fn memory_reader<'a, 'p>(
    text: &'a [u8],
    path: &'p Path,
    progress: &'p Progress,
    fractions: (f32, f32),
) -> TextReader<'a, 'p> {
    let progress = ParseProgress { path, progress, total: text.len() as u64, fractions };
    TextReader::Memory(MemoryReader {
        text,
        at: 0,
        next_report: 0,
        progress,
        checked: "",
        checked_from: 0,
        unchecked_until: 0,
    })
}

/// The parse fed by the reading thread, which scans each block before handing it on.
fn stream<T>(
    path: &Path,
    file: std::fs::File,
    len: u64,
    progress: &Progress,
    fractions: (f32, f32),
    parse: impl FnOnce(&mut TextReader<'_, '_>) -> T,
) -> (T, Result<Scan, ImportError>) {
    let read_error = |source: std::io::Error| ImportError::Read { path: path.into(), source };
    let (block_tx, block_rx) = mpsc::sync_channel(BLOCKS_AHEAD);
    let (spare_tx, spare_rx) = mpsc::channel::<Vec<u8>>();
    std::thread::scope(|scope| {
        let reading = std::thread::Builder::new()
            .name("obj read".into())
            .spawn_scoped(scope, move || read_blocks(file, &block_tx, &spare_rx));
        let reading = match reading {
            Ok(r) => r,
            Err(e) => {
                let parsed = parse(&mut memory_reader(&[], path, progress, fractions));
                return (parsed, Err(read_error(e)));
            }
        };
        let progress = ParseProgress { path, progress, total: len, fractions };
        let mut reader = TextReader::Stream(StreamReader {
            blocks: block_rx,
            spare: spare_tx,
            current: Block::Bytes(Vec::new()),
            at: 0,
            consumed: 0,
            progress,
        });
        let parsed = parse(&mut reader);
        // Dropping the reader stops a read the parse no longer wants (after a parse error).
        drop(reader);
        let read = reading.join().unwrap_or_else(|_| Err(std::io::Error::other("the reading thread failed")));
        (parsed, read.map_err(read_error))
    })
}

/// The reading thread: reads `file` in blocks of whole lines, scans each and sends it on;
/// returns the scan.
fn read_blocks(
    file: std::fs::File,
    blocks: &mpsc::SyncSender<std::io::Result<Block>>,
    spare: &mpsc::Receiver<Vec<u8>>,
) -> std::io::Result<Scan> {
    let mut scan = Scan::default();
    let mut file = file.take(MAX_FILE_BYTES);
    let mut tail: Vec<u8> = Vec::new();
    let mut block_bytes = FIRST_BLOCK_BYTES;
    loop {
        let mut buffer = spare.try_recv().unwrap_or_else(|_| Vec::with_capacity(BLOCK_BYTES + 4096));
        buffer.clear();
        buffer.append(&mut tail);
        let mut eof = false;
        while buffer.len() < block_bytes {
            let filled = buffer.len();
            buffer.resize(block_bytes.max(filled + 4096), 0);
            match file.read(&mut buffer[filled..]) {
                Ok(0) => {
                    buffer.truncate(filled);
                    eof = true;
                    break;
                }
                Ok(n) => buffer.truncate(filled + n),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => buffer.truncate(filled),
                Err(e) => {
                    let _ = blocks.send(Err(std::io::Error::new(e.kind(), e.to_string())));
                    return Err(e);
                }
            }
        }
        if !eof && let Some(last_newline) = memchr::memrchr(b'\n', &buffer) {
            tail.extend_from_slice(&buffer[last_newline + 1..]);
            buffer.truncate(last_newline + 1);
        }
        if buffer.is_empty() && eof {
            return Ok(scan);
        }
        scan.block(&buffer);
        // Checked here, beside the parse, so the parse need not check each line.
        let block = if buffer.ends_with(b"\n") || eof {
            String::from_utf8(buffer).map_or_else(|e| Block::Bytes(e.into_bytes()), Block::Lines)
        } else {
            Block::Bytes(buffer)
        };
        if blocks.send(Ok(block)).is_err() || eof {
            return Ok(scan);
        }
        block_bytes = (block_bytes * 2).min(BLOCK_BYTES);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan_all(text: &str) -> Scan {
        Scan::of(text.as_bytes())
    }

    /// The lines `BufRead::lines` gives, as text or as the kind of error.
    fn lines_of(reader: impl BufRead) -> Vec<Result<String, std::io::ErrorKind>> {
        reader.lines().map(|line| line.map_err(|e| e.kind())).collect()
    }

    #[test]
    fn a_text_in_memory_gives_the_lines_the_standard_reader_gives() {
        let progress = Progress::default();
        // A character of three bytes across the end of the first checked stretch, a line that
        // is not UTF-8 past it (only its stretch is read line by line), line ends of both kinds,
        // and no line end at the end.
        let mut long = "v 1 2 3\r\n".repeat(CHECKED_BYTES / 9);
        while long.len() < CHECKED_BYTES - 1 {
            long.push('#');
        }
        long.push_str("\u{20ac} tail\n");
        let mut bad = long.clone().into_bytes();
        bad.extend_from_slice(b"f 1 2 \xff3\n");
        bad.extend_from_slice("v 0 0 0\n".repeat(CHECKED_BYTES / 4).as_bytes());
        bad.extend_from_slice("# \u{e9}\nv 1 1 1".as_bytes());
        let texts: [&[u8]; 6] = [b"", b"\n", b"v 1 2 3", b"\xc3\n\n", long.as_bytes(), &bad];
        for text in texts {
            let mut reader = memory_reader(text, Path::new("t.obj"), &progress, (0.0, 1.0));
            assert_eq!(
                lines_of(&mut reader),
                lines_of(std::io::Cursor::new(text)),
                "{:?}",
                &text[..text.len().min(20)]
            );
        }
    }

    #[test]
    fn a_streamed_file_gives_the_lines_the_standard_reader_gives() {
        // Past a whole read, so it streams: a first line longer than the first blocks (so blocks
        // end inside it, one inside a character), a line that is not UTF-8, and a last line
        // with no line end.
        let mut text = "# ".repeat(40_000).into_bytes();
        text.extend_from_slice("\u{20ac}".repeat(20_000).as_bytes());
        text.extend_from_slice(b"\n");
        text.extend_from_slice("v 1 2 3\r\n".repeat(150_000).as_bytes());
        text.extend_from_slice(b"# \xe9t\xe9\n");
        text.extend_from_slice("f 1 2 3\n".repeat(100_000).as_bytes());
        text.extend_from_slice(b"v 0 0 0");
        assert!(text.len() as u64 > WHOLE_FILE_BYTES);
        let dir = std::env::temp_dir().join(format!("lantern-obj-stream-lines-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("long.obj");
        std::fs::write(&file, &text).unwrap();
        let progress = Progress::default();
        let (lines, scan) =
            parse_scanned(Path::new("x.obj"), Source::File(&file), &progress, (0.0, 1.0), |reader| lines_of(reader));
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(scan.unwrap().faces, 100_000);
        let expected = lines_of(std::io::Cursor::new(&text));
        assert_eq!(lines.len(), expected.len());
        assert!(lines == expected, "the streamed lines differ from the standard reader's");
    }

    #[test]
    fn smoothing_groups_are_recorded_as_runs_of_faces() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\ns off\nf 1 2 3\nf 1 2\ns 2\nf 1 2 3\nf 1 2 3\n";
        let scan = scan_all(text);
        assert_eq!((scan.faces, scan.face_lines, scan.lines, scan.points), (4, 5, 1, 0));
        assert_eq!(scan.groups(0, 4), [1, 0, 2, 2]);
        assert_eq!(scan.groups(2, 2), [2, 2]);
    }

    #[test]
    fn an_index_tobj_would_misread_is_recorded_at_its_line_and_the_scan_goes_on() {
        let mut scan = Scan::default();
        scan.block(b"v 0 0 0\nv -1 -2 0\nf -1 -2 1\n");
        assert_eq!(scan.misread_index_line, None, "relative indices within the file");
        scan.block(b"vt 0 0\nf 1/-2 2/-1 1/-1\nf 1 2 3\nf 1 2 -3\n");
        assert_eq!(scan.misread_index_line, Some(5));
        assert_eq!(scan.faces, 4, "counted past the bad line");

        // A normal index past 2^62 wraps in tobj's arithmetic; 2^62 - 1 does not need the check.
        let huge = Scan::of(b"v 0 0 0\nvn 0 0 1\nf 1//1 1//1 1//4611686018427387904\n");
        assert_eq!(huge.misread_index_line, Some(3));
        assert_eq!(Scan::of(b"f 1//1 1//1 1//4611686018427387903\n").misread_index_line, None);

        // Corners split at Unicode whitespace, as tobj splits them: the -9 is a texture
        // coordinate index (slot 1), before the start of the file's one texture coordinate.
        let unicode = Scan::of("vt 0 0\nvn 0 0 1\nf 1/1/1\u{a0}2/-9/1 3/1/1\n".as_bytes());
        assert_eq!(unicode.misread_index_line, Some(3));
        // An index 0 is no index to tobj.
        assert_eq!(Scan::of(b"vt 0 0\nf 1/1 2/0 3/1\n").misread_index_line, Some(2));
        assert_eq!(Scan::of(b"vt 0 0\nf 1/1 2/10 3/1\n").misread_index_line, None);
        // Lines and points are checked too (tobj reads their indices before it skips them).
        assert_eq!(Scan::of(b"v 0 0 0\nl 1 -2\n").misread_index_line, Some(2));
    }

    #[test]
    fn corner_words_agree_with_splitting_the_words() {
        // Lines of separators, digits, slashes and dashes; every length up to 40 bytes, so every
        // alignment of the eight-byte steps is met.
        let alphabet = [b' ', b'\t', b'\r', b'1', b'2', b'/', b'-', b'9', b'0', b'0'];
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for case in 0..20_000 {
            let len = case % 41;
            let line: Vec<u8> = (0..len)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    alphabet[(state % alphabet.len() as u64) as usize]
                })
                .collect();
            let words = line.split(|&b| b <= b' ').filter(|w| !w.is_empty()).count().min(3) as u32;
            let (counted, suspect) = corner_words(&line);
            assert_eq!(counted, words, "{:?}", String::from_utf8_lossy(&line));
            let parts = || line.split(|&b| b <= b' ' || b == b'/');
            let zero_first = parts().any(|part| part.first() == Some(&b'0'));
            if line.contains(&b'-') || zero_first || parts().any(|part| part.len() >= 15) {
                assert!(suspect, "{:?} holds what needs a closer look", String::from_utf8_lossy(&line));
            }
            if !line.contains(&b'-') && !zero_first && parts().all(|part| part.len() < 8) {
                assert!(!suspect, "{:?} needs no closer look", String::from_utf8_lossy(&line));
            }
        }
    }

    #[test]
    fn the_parse_reads_the_whole_text_and_the_scan_names_the_bad_line() {
        let text = "v 0 0 0\n".repeat(200_000) + "vt 0 0\nf 1/-2 2/1 3/1\n" + &"f 1 2 3\n".repeat(10);
        let dir = std::env::temp_dir().join(format!("lantern-obj-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("bad.obj");
        std::fs::write(&file, &text).unwrap();
        // In memory (scanned beside the parse) and from a file larger than a whole read
        // (streamed, scanned block by block).
        for source in [Source::Bytes(text.as_bytes()), Source::File(&file)] {
            let progress = Progress::default();
            let (lines, scan) = parse_scanned(Path::new("x.obj"), source, &progress, (0.0, 1.0), |reader| {
                reader.lines().map_while(Result::ok).count()
            });
            assert_eq!(lines, 200_012);
            let scan = scan.unwrap();
            assert_eq!(scan.misread_index_line, Some(200_002));
            assert_eq!((scan.faces, scan.face_lines), (11, 11));
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
