//! Opening files, plain or gzip, and reading them line by line in large blocks.

use crate::error::{ErrorKind, ReadError};
use crate::mapped_file::MappedFile;
use flate2::read::MultiGzDecoder;
use std::fs::File;
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A readable stream of a file's content, decompressed where the file is gzip.
///
/// Gzip is recognised by its magic bytes, not by the `.gz` extension, so a renamed file
/// still reads.
pub struct Source {
    path: PathBuf,
    inner: Box<dyn Read + Send>,
    /// Bytes the stream will yield, where known (plain files and bytes): lets readers size
    /// their buffers once instead of growing them.
    len: Option<u64>,
    /// The whole file, mapped (see [`Source::open_mapped`]); `inner` then reads the same bytes.
    map: Option<Arc<MappedFile>>,
}

const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// Files shorter than this are read, not mapped: mapping and unmapping cost more than
/// copying a few pages.
pub const MAP_MIN_BYTES: u64 = 1 << 20;

/// The bytes of a mapped file as a stream's buffer.
struct MapBytes(Arc<MappedFile>);

impl AsRef<[u8]> for MapBytes {
    fn as_ref(&self) -> &[u8] {
        &self.0
    }
}

impl Source {
    /// Opens `path`.
    pub fn open(path: impl AsRef<Path>) -> Result<Source, ReadError> {
        Source::open_with(path.as_ref(), None)
    }

    /// Opens `path`, mapping it into memory where it is a plain (not gzip), nonempty regular
    /// file of at least `min_bytes` (`average` maps from [`MAP_MIN_BYTES`]). Readers then
    /// parse the file's pages in place: no copy out of the page cache and no buffers of
    /// their own for the rows (the copy and the first touch of fresh buffers were a tenth
    /// of `average`'s time on one snapshot).
    ///
    /// A file that another program truncates while it is mapped makes the process receive
    /// SIGBUS where it reads past the new end; the `granavg` binary turns that signal into
    /// one error line. A file that grows (an engine appending snapshots) is read as it was
    /// when opened.
    pub fn open_mapped(path: impl AsRef<Path>, min_bytes: u64) -> Result<Source, ReadError> {
        Source::open_with(path.as_ref(), Some(min_bytes))
    }

    /// [`Source::open_mapped`] with `min_bytes` where `map_from` gives it, else
    /// [`Source::open`] (as [`crate::ReadOptions::map_files_from`] says).
    pub fn open_with(path: &Path, map_from: Option<u64>) -> Result<Source, ReadError> {
        let path = path.to_path_buf();
        refuse_streams(&path)?;
        let mut file = File::open(&path).map_err(|e| ReadError::io(&path, &e))?;
        let mut magic = [0u8; 2];
        let n = match read_full(&mut file, &mut magic) {
            (_, Some(e)) => return Err(ReadError::io(&path, &e)),
            (n, None) => n,
        };
        let gzip = n == 2 && magic == GZIP_MAGIC;
        let meta = file.metadata().ok();
        let len = if gzip {
            None
        } else {
            meta.as_ref().map(|m| m.len())
        };
        let mappable = !gzip
            && map_from.is_some_and(|min| {
                meta.is_some_and(|m| m.is_file() && m.len() > 0 && m.len() >= min)
            });
        if mappable {
            // SAFETY: the map is only ever read. Its bytes change under us only where another
            // program writes the file while we read it, which gives wrong tokens (reported as
            // bad rows, as a read() racing with the writer would), or truncates it, which
            // raises SIGBUS (see above); no reference into the map outlives it (readers hold
            // it by `Arc`).
            if let Ok(m) = unsafe { MappedFile::map(&file) } {
                let m = Arc::new(m);
                return Ok(Source {
                    path,
                    inner: Box::new(io::Cursor::new(MapBytes(m.clone()))),
                    len,
                    map: Some(m),
                });
            }
        }
        let prefix = io::Cursor::new(magic[..n].to_vec());
        let chained = prefix.chain(file);
        let inner: Box<dyn Read + Send> = if gzip {
            Box::new(MultiGzDecoder::new(io::BufReader::with_capacity(
                1 << 16,
                chained,
            )))
        } else {
            Box::new(chained)
        };
        Ok(Source {
            path,
            inner,
            len,
            map: None,
        })
    }

    /// A source over bytes in memory (gzip recognised as for files), named `path` in errors.
    pub fn from_bytes(path: impl Into<PathBuf>, bytes: Vec<u8>) -> Source {
        if !bytes.starts_with(&GZIP_MAGIC) {
            return Source::from_text(path, bytes);
        }
        Source {
            path: path.into(),
            inner: Box::new(MultiGzDecoder::new(io::Cursor::new(bytes))),
            len: None,
            map: None,
        }
    }

    /// A source over text in memory, read as it is (no gzip sniffing), named `path` in errors.
    pub fn from_text(path: impl Into<PathBuf>, text: Vec<u8>) -> Source {
        let len = Some(text.len() as u64);
        Source {
            path: path.into(),
            inner: Box::new(io::Cursor::new(text)),
            len,
            map: None,
        }
    }

    /// The path errors name.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Bytes the stream will yield, where known without reading it (not for gzip).
    pub fn len_hint(&self) -> Option<u64> {
        self.len
    }

    /// The decompressed stream.
    pub fn into_reader(self) -> Box<dyn Read + Send> {
        self.inner
    }

    /// Splits into path and stream.
    pub fn into_parts(self) -> (PathBuf, Box<dyn Read + Send>) {
        (self.path, self.inner)
    }

    /// The first `max` decompressed bytes of `path` (fewer if the file is shorter), for
    /// sniffing formats by content.
    pub fn head(path: impl AsRef<Path>, max: usize) -> Result<Vec<u8>, ReadError> {
        let src = Source::open(path.as_ref())?;
        let mut buf = vec![0u8; max];
        let mut r = src.inner;
        let (n, failed) = read_full(&mut r, &mut buf);
        match failed {
            // What was read still tells the format; the reader then meets the failure
            // again where it can say at which line (a gzip file cut short, mostly).
            Some(_) if n > 0 => {}
            Some(e) => return Err(ReadError::io(path.as_ref(), &e)),
            None => {}
        }
        buf.truncate(n);
        Ok(buf)
    }
}

/// Refuses an input that is a stream (a pipe, a FIFO, `/dev/stdin`, a terminal): every
/// input is opened more than once (its first bytes tell the format, then it is read), and a
/// stream gives its bytes only once, so `info <(cat dump)` said 0 snapshots with status 0
/// and a FIFO whose writer had finished hung the second open forever (acceptance probe 14).
/// Asked of the file system before the open, which blocks on a FIFO without a writer.
pub(crate) fn refuse_streams(path: &Path) -> Result<(), ReadError> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if let Ok(m) = std::fs::metadata(path) {
            let t = m.file_type();
            let what = if t.is_fifo() {
                Some("a pipe")
            } else if t.is_char_device() {
                Some("a character device (a terminal?)")
            } else if t.is_socket() {
                Some("a socket")
            } else {
                None
            };
            if let Some(what) = what {
                return Err(ReadError::in_file(
                    path,
                    format!("is {what}, not a file: granavg reads each input more than once (its first bytes tell the format), so give it a file (save the stream first; gzip files are read as they are)"),
                ));
            }
        }
    }
    Ok(())
}

/// Reads until `buf` is full or the stream ends; how many bytes, and the error that
/// stopped it early, if one did.
fn read_full(r: &mut dyn Read, buf: &mut [u8]) -> (usize, Option<io::Error>) {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return (n, Some(e)),
        }
    }
    (n, None)
}

/// The message of a read that failed: a gzip stream that ends inside a deflate block is a
/// file cut short, which is worth saying.
fn read_failed(e: &io::Error) -> String {
    if e.to_string().contains("deflate") || e.kind() == io::ErrorKind::UnexpectedEof {
        format!("read failed: {e} (the compressed file looks cut short)")
    } else {
        format!("read failed: {e}")
    }
}

/// Lines of a [`Source`], read in large blocks, with 1-based line numbers for errors.
///
/// [`LineReader::next_line`] hands out one line at a time (headers); the bulk path
/// [`LineReader::read_lines_into`] copies many whole lines at once into a caller's buffer
/// (data blocks, which are then parsed in parallel). No allocation happens per line.
pub struct LineReader {
    path: PathBuf,
    inner: Box<dyn Read + Send>,
    /// Bytes of the stream not yet read into `buf`, where known.
    unread: Option<u64>,
    buf: Buffer,
    /// The read buffer, kept while `buf` is a mapped file.
    spare: Vec<u8>,
    start: usize,
    end: usize,
    eof: bool,
    line: u64,
}

/// Lines handed out in place: the map, their byte range in it and how many there are.
pub type MappedLines = (Arc<MappedFile>, std::ops::Range<usize>, u64);

/// Where a [`LineReader`]'s lines are: a buffer it reads into, or a whole mapped file (then
/// `start..end` is the part not handed out yet and nothing is ever read).
enum Buffer {
    Read(Vec<u8>),
    Mapped(Arc<MappedFile>),
}

impl std::ops::Deref for Buffer {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            Buffer::Read(v) => v,
            Buffer::Mapped(m) => m,
        }
    }
}

/// Block size for reads; lines longer than this grow the buffer up to [`MAX_LINE`].
const BLOCK: usize = 1 << 20;
/// A "line" longer than this is not text of any format we read.
pub const MAX_LINE: usize = 64 << 20;

impl LineReader {
    /// Reads lines of `source`.
    pub fn new(source: Source) -> LineReader {
        let mut r = LineReader {
            path: PathBuf::new(),
            inner: Box::new(io::empty()),
            unread: None,
            buf: Buffer::Read(Vec::new()),
            spare: Vec::new(),
            start: 0,
            end: 0,
            eof: false,
            line: 0,
        };
        r.restart(source);
        r
    }

    /// Starts over on `source`, as [`LineReader::new`] would, keeping the buffer.
    pub fn restart(&mut self, mut source: Source) {
        self.unread = source.len_hint();
        let map = source.map.take();
        let (path, inner) = source.into_parts();
        self.path = path;
        self.inner = inner;
        self.start = 0;
        self.end = 0;
        self.eof = false;
        self.line = 0;
        let held = std::mem::replace(&mut self.buf, Buffer::Read(Vec::new()));
        if let Buffer::Read(v) = held {
            self.spare = v;
        }
        self.buf = match map {
            Some(m) => {
                self.end = m.len();
                self.eof = true;
                self.unread = Some(0);
                Buffer::Mapped(m)
            }
            None => {
                let mut v = std::mem::take(&mut self.spare);
                if v.is_empty() {
                    v = vec![0u8; BLOCK];
                }
                Buffer::Read(v)
            }
        };
    }

    /// Up to `n` whole lines at once, in place in the mapped file: the map, their byte range
    /// and how many lines there are (fewer than `n` only at the end of the file). `None`
    /// where the file is read, not mapped. A last line without its newline is an error
    /// ([`LineReader::unterminated`]), blanks alone excepted, which are left out.
    pub fn take_mapped_lines(&mut self, n: u64) -> Option<Result<MappedLines, ReadError>> {
        let Buffer::Mapped(m) = &self.buf else {
            return None;
        };
        let avail = &m[self.start..self.end];
        let (got, mut take) = crate::newlines::first_line_ends(avail, n);
        if got < n && take < avail.len() {
            if !is_blank(&avail[take..]) {
                return Some(Err(self.unterminated(self.line + got + 1)));
            }
            take = avail.len();
        }
        let range = self.start..self.start + take;
        let m = m.clone();
        self.start += take;
        self.line += got;
        Some(Ok((m, range, got)))
    }

    /// See [`ReadError::unterminated`].
    fn unterminated(&self, line: u64) -> ReadError {
        ReadError::unterminated(&self.path, line)
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of the last line handed out (0 before the first).
    pub fn line(&self) -> u64 {
        self.line
    }

    /// Bytes not yet handed out (buffered plus unread), where the stream's length is known.
    pub fn remaining_bytes(&self) -> Option<u64> {
        self.unread.map(|u| u + (self.end - self.start) as u64)
    }

    /// An error at the last line handed out.
    pub fn error(&self, message: impl Into<String>) -> ReadError {
        ReadError::at_line(&self.path, self.line.max(1), message)
    }

    /// An error at line `line`.
    pub fn error_at(&self, line: u64, message: impl Into<String>) -> ReadError {
        ReadError::at_line(&self.path, line, message)
    }

    /// An error for a file that ends where `expected` should follow.
    pub fn truncated(&self, expected: &str) -> ReadError {
        ReadError::at_line(
            &self.path,
            self.line + 1,
            format!("file ends where {expected} was expected"),
        )
        .with_kind(ErrorKind::Truncated)
    }

    /// Refills the buffer keeping `buf[start..end]`; returns the number of new bytes.
    fn fill(&mut self) -> Result<usize, ReadError> {
        let Buffer::Read(buf) = &mut self.buf else {
            return Ok(0);
        };
        if self.eof {
            return Ok(0);
        }
        if self.start > 0 {
            buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        if self.end == buf.len() {
            if buf.len() >= MAX_LINE {
                return Err(ReadError::at_line(
                    &self.path,
                    self.line + 1,
                    format!("line longer than {} MiB: not a text dump", MAX_LINE >> 20),
                ));
            }
            let n = (buf.len() * 2).min(MAX_LINE);
            buf.resize(n, 0);
        }
        loop {
            match self.inner.read(&mut buf[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(0);
                }
                Ok(k) => {
                    self.end += k;
                    if let Some(u) = &mut self.unread {
                        *u = u.saturating_sub(k as u64);
                    }
                    return Ok(k);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    return Err(
                        ReadError::at_line(&self.path, self.line + 1, read_failed(&e))
                            .with_kind(ErrorKind::Io),
                    )
                }
            }
        }
    }

    /// The next line without its `\n` (and `\r`), or `None` at the end of the file.
    pub fn next_line(&mut self) -> Result<Option<&[u8]>, ReadError> {
        Ok(self.next_range()?.map(|(s, e)| trim_cr(&self.buf[s..e])))
    }

    /// The next line, as [`LineReader::next_line`] would return it, without consuming it.
    pub fn peek_line(&mut self) -> Result<Option<&[u8]>, ReadError> {
        let line = self.line;
        Ok(self.next_range()?.map(|(s, e)| {
            self.start = s;
            self.line = line;
            trim_cr(&self.buf[s..e])
        }))
    }

    /// The next line that is not blank, or `None` at the end.
    pub fn next_nonblank(&mut self) -> Result<Option<&[u8]>, ReadError> {
        while let Some((s, e)) = self.next_range()? {
            if !self.buf[s..e].iter().all(|b| b.is_ascii_whitespace()) {
                return Ok(Some(trim_cr(&self.buf[s..e])));
            }
        }
        Ok(None)
    }

    /// Byte range of the next line in the buffer (valid until the next read).
    fn next_range(&mut self) -> Result<Option<(usize, usize)>, ReadError> {
        let mut scanned = self.start;
        loop {
            if let Some(k) = memchr::memchr(b'\n', &self.buf[scanned..self.end]) {
                let nl = scanned + k;
                let s = self.start;
                self.start = nl + 1;
                self.line += 1;
                return Ok(Some((s, nl)));
            }
            let before = self.start;
            scanned = self.end;
            if self.fill()? == 0 {
                if self.start == self.end || is_blank(&self.buf[self.start..self.end]) {
                    self.start = self.end;
                    return Ok(None);
                }
                return Err(self.unterminated(self.line + 1));
            }
            // fill() moved the kept bytes to the front.
            scanned -= before - self.start;
        }
    }

    /// Appends up to `n` whole lines to `out`, each ending in `\n` (one is added to a last
    /// line that lacks it). Returns how many lines were appended: fewer than `n` only at
    /// the end of the file. `out` grows with the data actually read, never with `n`.
    ///
    /// Past the lines already buffered, the stream is read straight into `out` in blocks
    /// (one copy fewer than through the line buffer); what follows the n-th line goes back
    /// into the line buffer for the next call.
    pub fn read_lines_into(&mut self, n: u64, out: &mut Vec<u8>) -> Result<u64, ReadError> {
        self.reserve_for(n, out);
        let mut got = 0u64;
        let base = out.len();
        // Where the line being read begins in `out`.
        let mut line_start = out.len();
        if n > 0 && self.start < self.end {
            let avail = &self.buf[self.start..self.end];
            let after;
            (got, after) = crate::newlines::first_line_ends(avail, n);
            let take = if got == n { after } else { avail.len() };
            line_start += after;
            out.extend_from_slice(&avail[..take]);
            self.start += take;
        }
        while got < n && !self.eof {
            let from = out.len();
            // Read about what the lines still to come take, at the length of those read so
            // far: what follows the n-th line is copied back into the line buffer, and
            // reading a whole block each time copied most bytes twice more.
            let ask = if got == 0 {
                BLOCK
            } else {
                let per = (line_start - base) as u64 / got.max(1);
                let rest = per.saturating_mul(n - got);
                (rest + rest / 8 + 4096).min(BLOCK as u64) as usize
            };
            let k = match (&mut self.inner).take(ask as u64).read_to_end(out) {
                Ok(k) => k,
                Err(e) => {
                    return Err(ReadError::at_line(
                        &self.path,
                        self.line + got + 1,
                        read_failed(&e),
                    )
                    .with_kind(ErrorKind::Io))
                }
            };
            if k == 0 {
                self.eof = true;
                break;
            }
            if let Some(u) = &mut self.unread {
                *u = u.saturating_sub(k as u64);
            }
            let (more, after) = crate::newlines::first_line_ends(&out[from..], n - got);
            if more > 0 {
                got += more;
                line_start = from + after;
            }
            if got == n {
                // At most one block follows the n-th line, and the buffer holds a block.
                let rest = out.len() - line_start;
                if let Buffer::Read(buf) = &mut self.buf {
                    buf[..rest].copy_from_slice(&out[line_start..]);
                }
                self.start = 0;
                self.end = rest;
                out.truncate(line_start);
            } else if out.len() - line_start >= MAX_LINE {
                return Err(self.error_at(
                    self.line + got + 1,
                    format!("line longer than {} MiB: not a text dump", MAX_LINE >> 20),
                ));
            }
        }
        if got < n && out.len() > line_start {
            if !is_blank(&out[line_start..]) {
                return Err(self.unterminated(self.line + got + 1));
            }
            out.truncate(line_start);
        }
        self.line += got;
        Ok(got)
    }
}

impl LineReader {
    /// Reserves `out` once for `n` lines of the length of the next buffered one (plus a
    /// margin), but never beyond what is left of the file: growing a block of tens of MB by
    /// doubling copies it and faults in every page twice, which profiling showed as a fifth
    /// of a run's time. A wrong estimate costs only one more growth.
    fn reserve_for(&mut self, n: u64, out: &mut Vec<u8>) {
        let Some(unread) = self.unread else {
            return;
        };
        let avail = &self.buf[self.start..self.end];
        let Some(first) = memchr::memchr(b'\n', avail) else {
            return;
        };
        let left = unread + avail.len() as u64;
        let want = (n.saturating_mul(first as u64 + 1) / 16 * 17).min(left);
        let want = usize::try_from(want).unwrap_or(usize::MAX);
        if want > out.capacity() - out.len() {
            out.reserve(want);
        }
    }
}

/// Whether `b` holds only blanks (what may follow a file's last newline).
fn is_blank(b: &[u8]) -> bool {
    b.iter().all(|&c| matches!(c, b' ' | b'\t' | b'\r'))
}

fn trim_cr(l: &[u8]) -> &[u8] {
    match l.last() {
        Some(b'\r') => &l[..l.len() - 1],
        _ => l,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reader(text: &[u8]) -> LineReader {
        LineReader::new(Source::from_bytes("t", text.to_vec()))
    }

    #[test]
    fn lines_and_blocks_mix_with_line_numbers() {
        let mut r = reader(b"a\r\nbb\n1\n2\n3\nlast\n");
        assert_eq!(r.next_line().unwrap(), Some(&b"a"[..]));
        assert_eq!(r.next_line().unwrap(), Some(&b"bb"[..]));
        let mut out = Vec::new();
        assert_eq!(r.read_lines_into(2, &mut out).unwrap(), 2);
        assert_eq!(out, b"1\n2\n");
        assert_eq!(r.line(), 4);
        out.clear();
        assert_eq!(r.read_lines_into(10, &mut out).unwrap(), 2);
        assert_eq!(out, b"3\nlast\n");
        assert_eq!(r.line(), 6);
        assert_eq!(r.next_line().unwrap(), None);
    }

    #[test]
    fn long_lines_cross_block_boundaries() {
        let mut text = Vec::new();
        for i in 0..5000 {
            text.extend(format!("{i} {}\n", "x".repeat(i % 700)).bytes());
        }
        let mut r = reader(&text);
        for i in 0..2000 {
            let l = r.next_line().unwrap().unwrap();
            assert!(l.starts_with(format!("{i} ").as_bytes()));
        }
        let mut out = Vec::new();
        assert_eq!(r.read_lines_into(3000, &mut out).unwrap(), 3000);
        assert!(out.starts_with(b"2000 "));
        assert_eq!(r.next_line().unwrap(), None);
    }

    /// Blocks of lines larger than the read block go straight into the caller's buffer; the
    /// bytes after the last requested line come back for the next call, line numbers stay
    /// right, and an unterminated last line is an error at its line.
    #[test]
    fn direct_reads_give_back_the_rest() {
        let mut text = Vec::new();
        for i in 0..40_000 {
            text.extend(format!("{i} {}\n", "y".repeat(i % 97)).bytes());
        }
        text.extend(b"tail without newline");
        let mut r = reader(&text);
        let mut out = Vec::new();
        let mut next = 0usize;
        for (k, n) in [1u64, 25_000, 3, 10_000, 2].into_iter().enumerate() {
            out.clear();
            assert_eq!(r.read_lines_into(n, &mut out).unwrap(), n);
            let lines: Vec<&[u8]> = out.split(|&b| b == b'\n').collect();
            assert_eq!(lines.len() as u64, n + 1, "call {k}");
            for l in &lines[..n as usize] {
                assert!(l.starts_with(format!("{next} ").as_bytes()), "call {k}");
                next += 1;
            }
            assert_eq!(r.line(), next as u64);
            let l = r.next_line().unwrap().unwrap();
            assert!(l.starts_with(format!("{next} ").as_bytes()));
            next += 1;
        }
        out.clear();
        let left = 40_000 - next as u64;
        let e = r.read_lines_into(left + 5, &mut out).unwrap_err();
        assert_eq!(e.to_string(), format!("t:40001: {UNTERMINATED}"));
        // Blanks after the last newline are no line.
        let mut blank_tail = text[..text.len() - b"tail without newline".len()].to_vec();
        blank_tail.extend(b" \t ");
        let mut r = reader(&blank_tail);
        out.clear();
        assert_eq!(r.read_lines_into(50_000, &mut out).unwrap(), 40_000);
        assert!(out.ends_with(b"y\n"));
        assert_eq!(r.next_line().unwrap(), None);
    }

    const UNTERMINATED: &str = "the file ends inside this line (no newline after it): it looks \
        truncated; engines end every line with a newline, so add one if the line is complete";

    /// A last line without its newline is an error at that line, line by line as in bulk;
    /// blanks after the last newline are not a line.
    #[test]
    fn an_unterminated_last_line_is_an_error() {
        let mut r = reader(b"ITEM: TIMESTEP\n5\n7.634070148223194");
        assert_eq!(r.next_line().unwrap(), Some(&b"ITEM: TIMESTEP"[..]));
        assert_eq!(r.next_line().unwrap(), Some(&b"5"[..]));
        let e = r.next_line().unwrap_err();
        assert_eq!(e.to_string(), format!("t:3: {UNTERMINATED}"));
        let mut r = reader(b"1 2\n3 4\n \r");
        assert_eq!(r.next_line().unwrap(), Some(&b"1 2"[..]));
        assert_eq!(r.next_line().unwrap(), Some(&b"3 4"[..]));
        assert_eq!(r.next_line().unwrap(), None);
    }

    /// A mapped file hands out the same lines, line numbers and bulk blocks as the same
    /// bytes read through the buffer, and a reader moves between mapped and read files.
    #[test]
    fn mapped_files_give_the_lines_of_read_files() {
        let dir = std::env::temp_dir().join(format!("granavg-map-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut text = Vec::new();
        for i in 0..40_000 {
            text.extend(format!("{i} {}\r\n", "z".repeat(i % 53)).bytes());
        }
        text.extend(b"last line without newline");
        let path = dir.join("lines.txt");
        std::fs::write(&path, &text).unwrap();
        let small = dir.join("small.txt");
        std::fs::write(&small, b"one\ntwo\n").unwrap();
        assert!(Source::open_mapped(&path, 0).unwrap().map.is_some());
        assert!(Source::open_mapped(&path, text.len() as u64 + 1)
            .unwrap()
            .map
            .is_none());
        assert!(Source::open(&path).unwrap().map.is_none());

        let mut read = reader(&text);
        let mut mapped = LineReader::new(Source::open_mapped(&path, 0).unwrap());
        assert_eq!(mapped.remaining_bytes(), Some(text.len() as u64));
        for _ in 0..1000 {
            assert_eq!(mapped.next_line().unwrap(), read.next_line().unwrap());
        }
        let (mut a, mut b) = (Vec::new(), Vec::new());
        assert_eq!(mapped.read_lines_into(5000, &mut a).unwrap(), 5000);
        assert_eq!(read.read_lines_into(5000, &mut b).unwrap(), 5000);
        assert_eq!((a, mapped.line()), (b, read.line()));
        // In place: 30 000 lines, then the rest, whose last line has no newline: the error
        // of the read path, at the same line.
        let (map, r, got) = mapped.take_mapped_lines(30_000).unwrap().unwrap();
        let mut want = Vec::new();
        assert_eq!(read.read_lines_into(30_000, &mut want).unwrap(), got);
        assert_eq!(&map[r], &want[..]);
        let Some(Err(e)) = mapped.take_mapped_lines(10_000) else {
            panic!("the unterminated last line was taken");
        };
        let e_read = read.read_lines_into(10_000, &mut want).unwrap_err();
        assert_eq!(e_read.to_string(), format!("t:40001: {UNTERMINATED}"));
        assert!(e
            .to_string()
            .ends_with(&format!("lines.txt:40001: {UNTERMINATED}")));
        assert!(read.take_mapped_lines(1).is_none());
        // With a blank tail instead, the rest are whole lines.
        let blank = dir.join("blank.txt");
        let mut blank_text = text[..text.len() - b"last line without newline".len()].to_vec();
        blank_text.extend(b"  ");
        std::fs::write(&blank, &blank_text).unwrap();
        let mut mapped_blank = LineReader::new(Source::open_mapped(&blank, 0).unwrap());
        let (map, r, got) = mapped_blank.take_mapped_lines(50_000).unwrap().unwrap();
        assert_eq!(got, 40_000);
        assert!(map[r.clone()].starts_with(b"0 \r\n"));
        assert_eq!(&map[r], &blank_text[..]);
        assert_eq!(mapped_blank.line(), 40_000);
        assert_eq!(mapped_blank.next_line().unwrap(), None);

        // Readers of other formats take the stream: a mapped source yields the file's bytes.
        let mut all = Vec::new();
        Source::open_mapped(&path, 0)
            .unwrap()
            .into_reader()
            .read_to_end(&mut all)
            .unwrap();
        assert_eq!(all, text);
        // Gzip is never mapped: it is read and decompressed.
        let gz = dir.join("lines.gz");
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        std::io::Write::write_all(&mut e, &text).unwrap();
        std::fs::write(&gz, e.finish().unwrap()).unwrap();
        let src = Source::open_mapped(&gz, 0).unwrap();
        assert!(src.map.is_none());
        all.clear();
        src.into_reader().read_to_end(&mut all).unwrap();
        assert_eq!(all, text);

        // Mapped, then read, then mapped again.
        mapped.restart(Source::open(&small).unwrap());
        assert_eq!(mapped.next_line().unwrap(), Some(&b"one"[..]));
        mapped.restart(Source::open_mapped(&small, 0).unwrap());
        let (map, r, got) = mapped.take_mapped_lines(5).unwrap().unwrap();
        assert_eq!((&map[r], got), (&b"one\ntwo\n"[..], 2));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn gzip_is_recognised_by_content() {
        use flate2::write::GzEncoder;
        use std::io::Write;
        let mut e = GzEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all(b"ITEM: TIMESTEP\n5\n").unwrap();
        let mut r = reader(&e.finish().unwrap());
        assert_eq!(r.next_line().unwrap(), Some(&b"ITEM: TIMESTEP"[..]));
        assert_eq!(r.next_nonblank().unwrap(), Some(&b"5"[..]));
    }
}
