//! The OBJ text on its way to `tobj`: a second thread reads the file in blocks of whole lines
//! and scans each block (smoothing groups, face, line and point counts, relative indices) before
//! handing it to tobj's parse, so reading and scanning cost the parse nothing but a core that
//! would otherwise idle, and no copy of the whole file is kept.
//!
//! The scan is also a guard: tobj overflows on a relative (negative) index before the start of
//! the file, so a block holding one never reaches it.

use std::io::{BufRead, Read};
use std::path::Path;
use std::sync::mpsc;

use super::{ImportError, MAX_FILE_BYTES, Progress};

/// The largest smoothing group kept apart from the others.
pub(super) const MAX_SMOOTHING_GROUP: u32 = (1 << 31) - 1;

/// Bytes per block handed to tobj (plus the rest of the line it ends in): the first blocks are
/// small, so the parse starts as soon as a little is scanned, and each doubles up to the most.
const FIRST_BLOCK_BYTES: usize = 16 << 10;
const BLOCK_BYTES: usize = 1 << 20;
/// Blocks read ahead of the parse.
const BLOCKS_AHEAD: usize = 4;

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
    /// The first line whose relative index reaches before the start of the file: the scan
    /// stopped there, and tobj did not see it.
    pub relative_index_past_start: Option<usize>,
    /// Counts of `v`, `vt` and `vn` lines seen.
    seen: [i64; 3],
    /// Whether relative indices are checked (`false` only for [`Scan::unguarded`]).
    guard: Guard,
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

    /// The scan of a whole text without the guard, for a text whose guard stopped where tobj's
    /// own reading would not.
    pub fn unguarded(text: &[u8]) -> Self {
        let mut scan = Self { guard: Guard(false), ..Self::default() };
        scan.block(text);
        scan
    }

    /// Scans the complete lines of `block`; returns `false` at a line tobj must not see.
    fn block(&mut self, block: &[u8]) -> bool {
        let mut start = 0;
        for end in memchr::memchr_iter(b'\n', block).chain((block.last() != Some(&b'\n')).then_some(block.len())) {
            let line = &block[start..end];
            start = end + 1;
            self.line_number += 1;
            if !self.line(line) {
                self.relative_index_past_start = Some(self.line_number);
                return false;
            }
        }
        true
    }

    /// One line; `false` where it holds a relative index before the start of the file.
    fn line(&mut self, line: &[u8]) -> bool {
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

    fn element(&mut self, keyword: &[u8], rest: &[u8]) -> bool {
        match keyword {
            b"v" => self.seen[0] += 1,
            b"vt" => self.seen[1] += 1,
            b"vn" => self.seen[2] += 1,
            b"f" | b"l" | b"p" => {
                if self.guard.0 && memchr::memchr(b'-', rest).is_some() && self.reaches_before_start(rest) {
                    return false;
                }
                match keyword {
                    b"f" => {
                        self.face_lines += 1;
                        match rest.split(u8::is_ascii_whitespace).filter(|w| !w.is_empty()).take(3).count() {
                            0 => {}
                            1 => self.points += 1,
                            2 => self.lines += 1,
                            _ => self.faces += 1,
                        }
                    }
                    b"l" => self.lines += 1,
                    _ => self.points += 1,
                }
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
    fn reaches_before_start(&self, corners: &[u8]) -> bool {
        corners.split(u8::is_ascii_whitespace).filter(|w| !w.is_empty()).any(|corner| {
            corner.split(|&b| b == b'/').take(3).enumerate().any(|(slot, part)| {
                part.first() == Some(&b'-')
                    && std::str::from_utf8(part)
                        .ok()
                        .and_then(|p| p.parse::<i64>().ok())
                        .is_some_and(|index| self.seen[slot].saturating_add(index) < 0)
            })
        })
    }
}

/// Whether the scan checks relative indices (on by default).
#[derive(Debug)]
struct Guard(bool);

impl Default for Guard {
    fn default() -> Self {
        Self(true)
    }
}

/// A block of whole lines.
enum Block<'a> {
    Borrowed(&'a [u8]),
    Owned(Vec<u8>),
}

impl Block<'_> {
    fn bytes(&self) -> &[u8] {
        match self {
            Block::Borrowed(b) => b,
            Block::Owned(v) => v,
        }
    }
}

/// The parse's side: blocks in the order read, each scanned before it arrives.
struct ScannedReader<'a, 'p> {
    blocks: mpsc::Receiver<std::io::Result<Block<'a>>>,
    spare: mpsc::Sender<Vec<u8>>,
    current: Block<'a>,
    at: usize,
    consumed: u64,
    total: u64,
    path: &'p Path,
    progress: &'p Progress,
    /// The parse (0 to 1 of the bytes) is reported as this range of the import's fraction.
    fractions: (f32, f32),
}

impl std::io::Read for ScannedReader<'_, '_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let available = self.fill_buf()?;
        let n = available.len().min(out.len());
        out[..n].copy_from_slice(&available[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for ScannedReader<'_, '_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.at >= self.current.bytes().len() {
            let done = std::mem::replace(&mut self.current, Block::Borrowed(&[]));
            self.consumed += done.bytes().len() as u64;
            if let Block::Owned(buffer) = done {
                let _ = self.spare.send(buffer);
            }
            self.at = 0;
            let fraction = self.consumed as f32 / self.total.max(1) as f32;
            let (from, to) = self.fractions;
            if self.progress.set(self.path, "parsing", from + (to - from) * fraction).is_err() {
                return Err(std::io::Error::other("import cancelled"));
            }
            match self.blocks.recv() {
                Ok(Ok(block)) => self.current = block,
                Ok(Err(e)) => return Err(e),
                // The scan has sent everything.
                Err(mpsc::RecvError) => {}
            }
        }
        Ok(&self.current.bytes()[self.at..])
    }

    fn consume(&mut self, amount: usize) {
        self.at += amount;
    }
}

/// Feeds the text of `source` to `parse` through the scanning thread; returns what `parse`
/// returned and the scan (or why the file could not be read). `fractions` is the range of the
/// import's progress the parse covers.
pub(super) fn parse_scanned<T>(
    path: &Path,
    source: Source<'_>,
    progress: &Progress,
    fractions: (f32, f32),
    parse: impl FnOnce(&mut dyn BufRead) -> T,
) -> (T, Result<Scan, ImportError>) {
    let (block_tx, block_rx) = mpsc::sync_channel(BLOCKS_AHEAD);
    let (spare_tx, spare_rx) = mpsc::channel::<Vec<u8>>();
    std::thread::scope(|scope| {
        let scanner = std::thread::Builder::new()
            .name("obj scan".into())
            .spawn_scoped(scope, move || scan_source(path, source, &block_tx, &spare_rx));
        let scanner = match scanner {
            Ok(s) => s,
            Err(e) => {
                let mut empty = std::io::empty();
                let error = ImportError::Read { path: path.into(), source: e };
                return (parse(&mut empty), Err(error));
            }
        };
        let total = match source {
            Source::Bytes(b) => b.len() as u64,
            Source::File(p) => std::fs::metadata(p).map_or(0, |m| m.len()),
        };
        let mut reader = ScannedReader {
            blocks: block_rx,
            spare: spare_tx,
            current: Block::Borrowed(&[]),
            at: 0,
            consumed: 0,
            total,
            path,
            progress,
            fractions,
        };
        let parsed = parse(&mut reader);
        // Dropping the reader stops a scan the parse no longer wants (after a parse error).
        drop(reader);
        let scan = scanner.join().unwrap_or_else(|_| {
            Err(ImportError::Read { path: path.into(), source: std::io::Error::other("the scanning thread failed") })
        });
        (parsed, scan)
    })
}

/// The scanning thread: reads `source` in blocks of whole lines, scans each and sends it on.
fn scan_source<'a>(
    path: &Path,
    source: Source<'a>,
    blocks: &mpsc::SyncSender<std::io::Result<Block<'a>>>,
    spare: &mpsc::Receiver<Vec<u8>>,
) -> Result<Scan, ImportError> {
    let mut scan = Scan::default();
    let stop = |scan: &Scan, blocks: &mpsc::SyncSender<std::io::Result<Block<'a>>>| {
        let message = format!("a relative index before the start of the file at line {}", scan.line_number);
        let _ = blocks.send(Err(std::io::Error::other(message)));
    };
    match source {
        Source::Bytes(bytes) => {
            let mut start = 0;
            let mut block_bytes = FIRST_BLOCK_BYTES;
            while start < bytes.len() {
                let end = (start + block_bytes).min(bytes.len());
                block_bytes = (block_bytes * 2).min(BLOCK_BYTES);
                let end = memchr::memchr(b'\n', &bytes[end..]).map_or(bytes.len(), |n| end + n + 1);
                let block = &bytes[start..end];
                start = end;
                if !scan.block(block) {
                    stop(&scan, blocks);
                    break;
                }
                if blocks.send(Ok(Block::Borrowed(block))).is_err() {
                    break;
                }
            }
        }
        Source::File(file_path) => {
            let read_error = |source: std::io::Error| ImportError::Read { path: path.into(), source };
            let file = std::fs::File::open(file_path).map_err(read_error)?;
            let meta = file.metadata().map_err(read_error)?;
            if !meta.is_file() {
                return Err(read_error(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file")));
            }
            if meta.len() > MAX_FILE_BYTES {
                return Err(read_error(std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!("{} bytes is more than the {MAX_FILE_BYTES} Lantern reads from a file", meta.len()),
                )));
            }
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
                            return Err(read_error(e));
                        }
                    }
                }
                if !eof && let Some(last_newline) = memchr::memrchr(b'\n', &buffer) {
                    tail.extend_from_slice(&buffer[last_newline + 1..]);
                    buffer.truncate(last_newline + 1);
                }
                if buffer.is_empty() && eof {
                    break;
                }
                if !scan.block(&buffer) {
                    stop(&scan, blocks);
                    break;
                }
                if blocks.send(Ok(Block::Owned(buffer))).is_err() || eof {
                    break;
                }
                block_bytes = (block_bytes * 2).min(BLOCK_BYTES);
            }
        }
    }
    Ok(scan)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan_all(text: &str, block: usize) -> Scan {
        let mut scan = Scan::default();
        for chunk in text.as_bytes().chunks(block) {
            // Blocks split at line ends, as the reader does.
            assert!(scan.block(chunk));
        }
        scan
    }

    #[test]
    fn smoothing_groups_are_recorded_as_runs_of_faces() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\ns off\nf 1 2 3\nf 1 2\ns 2\nf 1 2 3\nf 1 2 3\n";
        let scan = scan_all(text, text.len());
        assert_eq!((scan.faces, scan.face_lines, scan.lines, scan.points), (4, 5, 1, 0));
        assert_eq!(scan.groups(0, 4), [1, 0, 2, 2]);
        assert_eq!(scan.groups(2, 2), [2, 2]);
    }

    #[test]
    fn a_relative_index_before_the_start_stops_the_scan_at_its_line() {
        let mut scan = Scan::default();
        assert!(scan.block(b"v 0 0 0\nv -1 -2 0\nf -1 -2 1\n"));
        assert!(!scan.block(b"vt 0 0\nf 1/-2 2/-1 1/-1\n"));
        assert_eq!(scan.relative_index_past_start, Some(5));
    }

    #[test]
    fn a_stream_with_a_bad_index_never_reaches_the_parse() {
        let text = "v 0 0 0\n".repeat(200_000) + "f -1 -2 -200001\n" + &"f 1 2 3\n".repeat(10);
        let progress = Progress::default();
        let (seen, scan) =
            parse_scanned(Path::new("x.obj"), Source::Bytes(text.as_bytes()), &progress, (0.0, 1.0), |reader| {
                let mut lines = 0;
                for line in reader.lines() {
                    match line {
                        Ok(l) => assert!(!l.contains("-200001"), "the bad line was handed on"),
                        Err(_) => break,
                    }
                    lines += 1;
                }
                lines
            });
        assert!(seen < 200_001, "{seen} lines handed on");
        assert_eq!(scan.unwrap().relative_index_past_start, Some(200_001));
    }
}
