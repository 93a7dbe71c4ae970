//! Opening files, plain or gzip, and reading them line by line in large blocks.

use crate::error::{ErrorKind, ReadError};
use flate2::read::MultiGzDecoder;
use std::fs::File;
use std::io::{self, Read};
use std::path::{Path, PathBuf};

/// A readable stream of a file's content, decompressed where the file is gzip.
///
/// Gzip is recognised by its magic bytes, not by the `.gz` extension, so a renamed file
/// still reads.
pub struct Source {
    path: PathBuf,
    inner: Box<dyn Read + Send>,
}

const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

impl Source {
    /// Opens `path`.
    pub fn open(path: impl AsRef<Path>) -> Result<Source, ReadError> {
        let path = path.as_ref().to_path_buf();
        let mut file = File::open(&path).map_err(|e| ReadError::io(&path, &e))?;
        let mut magic = [0u8; 2];
        let n = read_full(&mut file, &mut magic).map_err(|e| ReadError::io(&path, &e))?;
        let prefix = io::Cursor::new(magic[..n].to_vec());
        let chained = prefix.chain(file);
        let inner: Box<dyn Read + Send> = if n == 2 && magic == GZIP_MAGIC {
            Box::new(MultiGzDecoder::new(io::BufReader::with_capacity(
                1 << 16,
                chained,
            )))
        } else {
            Box::new(chained)
        };
        Ok(Source { path, inner })
    }

    /// A source over bytes in memory (gzip recognised as for files), named `path` in errors.
    pub fn from_bytes(path: impl Into<PathBuf>, bytes: Vec<u8>) -> Source {
        let path = path.into();
        let inner: Box<dyn Read + Send> = if bytes.starts_with(&GZIP_MAGIC) {
            Box::new(MultiGzDecoder::new(io::Cursor::new(bytes)))
        } else {
            Box::new(io::Cursor::new(bytes))
        };
        Source { path, inner }
    }

    /// The path errors name.
    pub fn path(&self) -> &Path {
        &self.path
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
        let n = read_full(&mut r, &mut buf).map_err(|e| ReadError::io(path.as_ref(), &e))?;
        buf.truncate(n);
        Ok(buf)
    }
}

fn read_full(r: &mut dyn Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// Lines of a [`Source`], read in large blocks, with 1-based line numbers for errors.
///
/// [`LineReader::next_line`] hands out one line at a time (headers); the bulk path
/// [`LineReader::read_lines_into`] copies many whole lines at once into a caller's buffer
/// (data blocks, which are then parsed in parallel). No allocation happens per line.
pub struct LineReader {
    path: PathBuf,
    inner: Box<dyn Read + Send>,
    buf: Vec<u8>,
    start: usize,
    end: usize,
    eof: bool,
    line: u64,
}

/// Block size for reads; lines longer than this grow the buffer up to [`MAX_LINE`].
const BLOCK: usize = 1 << 20;
/// A "line" longer than this is not text of any format we read.
pub const MAX_LINE: usize = 64 << 20;

impl LineReader {
    /// Reads lines of `source`.
    pub fn new(source: Source) -> LineReader {
        let (path, inner) = source.into_parts();
        LineReader {
            path,
            inner,
            buf: vec![0u8; BLOCK],
            start: 0,
            end: 0,
            eof: false,
            line: 0,
        }
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of the last line handed out (0 before the first).
    pub fn line(&self) -> u64 {
        self.line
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
        if self.eof {
            return Ok(0);
        }
        if self.start > 0 {
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        if self.end == self.buf.len() {
            if self.buf.len() >= MAX_LINE {
                return Err(self.error_at(
                    self.line + 1,
                    format!("line longer than {} MiB: not a text dump", MAX_LINE >> 20),
                ));
            }
            let n = (self.buf.len() * 2).min(MAX_LINE);
            self.buf.resize(n, 0);
        }
        loop {
            match self.inner.read(&mut self.buf[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(0);
                }
                Ok(k) => {
                    self.end += k;
                    return Ok(k);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    return Err(ReadError::at_line(
                        &self.path,
                        self.line + 1,
                        format!("read failed: {e}"),
                    )
                    .with_kind(ErrorKind::Io))
                }
            }
        }
    }

    /// The next line without its `\n` (and `\r`), or `None` at the end of the file.
    pub fn next_line(&mut self) -> Result<Option<&[u8]>, ReadError> {
        Ok(self.next_range()?.map(|(s, e)| trim_cr(&self.buf[s..e])))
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
                if self.start == self.end {
                    return Ok(None);
                }
                // The last line has no newline.
                let s = self.start;
                self.start = self.end;
                self.line += 1;
                return Ok(Some((s, self.end)));
            }
            // fill() moved the kept bytes to the front.
            scanned -= before - self.start;
        }
    }

    /// Appends up to `n` whole lines to `out`, each ending in `\n` (one is added to a last
    /// line that lacks it). Returns how many lines were appended: fewer than `n` only at
    /// the end of the file. `out` grows with the data actually read, never with `n`.
    pub fn read_lines_into(&mut self, n: u64, out: &mut Vec<u8>) -> Result<u64, ReadError> {
        let mut got = 0u64;
        while got < n {
            if self.start == self.end && self.fill()? == 0 {
                break;
            }
            let avail = &self.buf[self.start..self.end];
            let mut last_nl = None;
            for k in memchr::memchr_iter(b'\n', avail) {
                got += 1;
                last_nl = Some(k);
                if got == n {
                    break;
                }
            }
            match last_nl {
                Some(k) => {
                    out.extend_from_slice(&avail[..=k]);
                    self.start += k + 1;
                }
                None => {
                    // No whole line buffered: read more, or take the unterminated last line.
                    if self.fill()? == 0 {
                        if self.start < self.end {
                            out.extend_from_slice(&self.buf[self.start..self.end]);
                            out.push(b'\n');
                            self.start = self.end;
                            got += 1;
                        }
                        break;
                    }
                }
            }
        }
        self.line += got;
        Ok(got)
    }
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
        let mut r = reader(b"a\r\nbb\n1\n2\n3\nlast");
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
