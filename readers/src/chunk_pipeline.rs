//! Reading a snapshot's data rows in chunks of whole lines, each chunk parsed on the rayon
//! pool while the next one is read.
//!
//! Reading a whole 60 MB block first and parsing it afterwards left the read (the copy out of
//! the page cache, the line count, and above all the first touch of a fresh 60 MB buffer)
//! serial and ahead of all parsing: a quarter of a run in the profile (docs/performance.md).
//! Here the calling thread reads chunks of about [`CHUNK_BYTES`] into a few recycled buffers
//! and hands each to the pool, so reading overlaps parsing and no buffer is ever larger than
//! a chunk. Which thread parses which chunk never changes a value: every chunk writes its own
//! rows, and the error reported is always that of the first bad row in file order.

use crate::error::ReadError;
use crate::lammps::text::RowError;
use crate::mapped_file::MappedFile;
use crate::source::LineReader;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// About this many bytes of text per chunk: small enough to stay in a core's cache between
/// the read and the parse, large enough that spawning a task costs nothing next to it.
pub const CHUNK_BYTES: usize = 512 * 1024;

/// Rows allocated at once where the length of the input is unknown (gzip), before growing.
const UNKNOWN_LENGTH_ROWS: usize = 1 << 16;

/// Mutable views of consecutive rows of every column of a table.
pub trait RowSlices: Send {
    /// Splits off the first `n` rows (there are at least `n`).
    fn take_front(&mut self, n: usize) -> Self;
}

/// Columns that can grow and hand out views of their rows.
pub trait RowTable {
    type Rows<'a>: RowSlices
    where
        Self: 'a;
    /// Grows every column in use to `n` rows, keeping the rows before.
    fn grow(&mut self, n: usize);
    /// Views of rows `from..` of every column in use.
    fn rows_from(&mut self, from: usize) -> Self::Rows<'_>;
    /// What parsing needs besides the text (the column plan).
    type Plan: Sync + ?Sized;
    /// Parses the rows of one chunk of `text` into `rows` (exactly as many); on error the
    /// 0-based row within the chunk.
    fn parse(
        plan: &Self::Plan,
        text: &[u8],
        rows: &mut Self::Rows<'_>,
    ) -> Result<(), (usize, RowError)>;
}

/// What a pipelined read found.
#[derive(Debug)]
pub struct Outcome {
    /// Lines read: the rows asked for, or fewer where the file ends first.
    pub lines: u64,
    /// The first bad row (0-based among the rows read), if any.
    pub error: Option<(u64, RowError)>,
}

/// Reusable chunk buffers of one reader.
#[derive(Default)]
pub struct ChunkPipeline {
    free: Vec<Vec<u8>>,
    own: Vec<u8>,
}

/// A chunk read and waiting for rows to parse into.
struct Pending {
    text: Text,
    lines: usize,
}

/// Where a chunk's bytes are.
enum Text {
    /// In one of the recycled buffers: parsed on the pool, then the buffer goes back.
    Pooled(Vec<u8>),
    /// In the reader's own buffer, taken when every pooled one is in flight: parsed by the
    /// reader itself.
    Own(Vec<u8>),
    /// In place in a mapped file.
    Mapped(Arc<MappedFile>, Range<usize>),
}

impl ChunkPipeline {
    /// Reads `count` rows from `lines` into `table` (whose columns the caller has emptied),
    /// parsing them with the table's parser and `plan`. `min_row_bytes` is the fewest bytes a
    /// valid row takes with its newline: the rows are allocated for what the rest of the
    /// input can hold, never from `count` alone.
    pub fn read<T: RowTable>(
        &mut self,
        lines: &mut LineReader,
        count: u64,
        min_row_bytes: usize,
        table: &mut T,
        plan: &T::Plan,
    ) -> Result<Outcome, ReadError> {
        let want = usize::try_from(count).unwrap_or(usize::MAX);
        let fits = lines
            .remaining_bytes()
            .map(|b| usize::try_from(b / min_row_bytes.max(1) as u64 + 1).unwrap_or(usize::MAX));
        let mut cap = want.min(fits.unwrap_or(UNKNOWN_LENGTH_ROWS));
        let in_flight_max = rayon::current_num_threads() * 3;
        // Rows handed out to parsers so far, and the bytes of the chunks read (for the
        // lines-per-chunk estimate).
        let mut rows_done = 0usize;
        let mut bytes_read = 0usize;
        let mut pending: Option<Pending> = None;
        let first_error = AtomicUsize::new(usize::MAX);
        let mapped_in_flight = AtomicUsize::new(0);
        let errors: Mutex<Vec<(usize, RowError)>> = Mutex::new(Vec::new());
        let free = Mutex::new(std::mem::take(&mut self.free));
        let mut pooled_total = free.lock().map_or(0, |f| f.len());
        let mut own = std::mem::take(&mut self.own);
        let mut eof = false;
        let mut result = Ok(());
        loop {
            table.grow(cap);
            let mut rows = table.rows_from(rows_done);
            let mut room = cap - rows_done;
            let errors = &errors;
            let first_error = &first_error;
            let mapped_in_flight = &mapped_in_flight;
            let free_ref = &free;
            rayon::in_place_scope(|s| {
                loop {
                    let chunk = match pending.take() {
                        Some(p) => p,
                        None => {
                            if rows_done == want || eof {
                                break;
                            }
                            // Lines per chunk from the bytes per line seen so far.
                            let per = if rows_done == 0 {
                                1024
                            } else {
                                (CHUNK_BYTES * rows_done / bytes_read.max(1)).max(16)
                            };
                            let k = per.min(want - rows_done);
                            if let Some(taken) = lines.take_mapped_lines(k as u64) {
                                let (map, range, got) = match taken {
                                    Ok(t) => t,
                                    Err(e) => {
                                        result = Err(e);
                                        break;
                                    }
                                };
                                // A mapped file: the chunk is parsed where it lies, so no
                                // buffer is taken. The cut (a newline count) brings the
                                // chunk into this core's cache: with as many chunks in
                                // flight as there would be buffers, the reader parses the
                                // next one itself while it is still there, instead of
                                // running through the whole file ahead of the parsers.
                                let got = got as usize;
                                if got < k {
                                    eof = true;
                                }
                                bytes_read += range.len();
                                pending = Some(Pending {
                                    text: Text::Mapped(map, range),
                                    lines: got,
                                });
                                continue;
                            }
                            let recycled = free_ref.lock().ok().and_then(|mut f| f.pop());
                            let (mut buf, pooled) = match recycled {
                                Some(b) => (b, true),
                                None if pooled_total < in_flight_max => {
                                    pooled_total += 1;
                                    (Vec::with_capacity(CHUNK_BYTES * 2), true)
                                }
                                None => (std::mem::take(&mut own), false),
                            };
                            buf.clear();
                            match lines.read_lines_into(k as u64, &mut buf) {
                                Ok(got) => {
                                    let got = got as usize;
                                    if got < k {
                                        eof = true;
                                    }
                                    bytes_read += buf.len();
                                    Pending {
                                        text: if pooled {
                                            Text::Pooled(buf)
                                        } else {
                                            Text::Own(buf)
                                        },
                                        lines: got,
                                    }
                                }
                                Err(e) => {
                                    result = Err(e);
                                    if !pooled {
                                        own = buf;
                                    }
                                    break;
                                }
                            }
                        }
                    };
                    if chunk.lines == 0 {
                        give_back(chunk, free_ref, &mut own);
                        continue;
                    }
                    if chunk.lines > room {
                        pending = Some(chunk);
                        break;
                    }
                    let mut part = rows.take_front(chunk.lines);
                    let row0 = rows_done;
                    rows_done += chunk.lines;
                    room -= chunk.lines;
                    let job = move |buf: &[u8], part: &mut T::Rows<'_>| {
                        if row0 > first_error.load(Ordering::Relaxed) {
                            return;
                        }
                        if let Err((i, e)) = T::parse(plan, buf, part) {
                            first_error.fetch_min(row0 + i, Ordering::Relaxed);
                            if let Ok(mut v) = errors.lock() {
                                v.push((row0 + i, e));
                            }
                        }
                    };
                    match chunk.text {
                        Text::Pooled(buf) => s.spawn(move |_| {
                            job(&buf, &mut part);
                            if let Ok(mut f) = free_ref.lock() {
                                f.push(buf);
                            }
                        }),
                        // Every pooled buffer is in flight: parse here, which also keeps
                        // the reader from running ahead of the parsers.
                        Text::Own(buf) => {
                            job(&buf, &mut part);
                            own = buf;
                        }
                        Text::Mapped(map, range) => {
                            if mapped_in_flight.load(Ordering::Relaxed) < in_flight_max {
                                mapped_in_flight.fetch_add(1, Ordering::Relaxed);
                                s.spawn(move |_| {
                                    job(&map[range], &mut part);
                                    mapped_in_flight.fetch_sub(1, Ordering::Relaxed);
                                });
                            } else {
                                job(&map[range], &mut part);
                            }
                        }
                    }
                }
            });
            if result.is_err() || pending.is_none() {
                break;
            }
            // The input held more rows than its length suggested (short rows, which are
            // errors, or an unknown length): grow and go on.
            let need = rows_done + pending.as_ref().map_or(0, |p| p.lines);
            cap = want.min(need.max(cap.saturating_mul(2)));
        }
        self.free = free.into_inner().unwrap_or_default();
        self.own = own;
        result?;
        let error = errors
            .into_inner()
            .unwrap_or_default()
            .into_iter()
            .min_by_key(|(row, _)| *row)
            .map(|(row, e)| (row as u64, e));
        Ok(Outcome {
            lines: rows_done as u64,
            error,
        })
    }
}

fn give_back(chunk: Pending, free: &Mutex<Vec<Vec<u8>>>, own: &mut Vec<u8>) {
    match chunk.text {
        Text::Pooled(buf) => {
            if let Ok(mut f) = free.lock() {
                f.push(buf);
            }
        }
        Text::Own(buf) => *own = buf,
        Text::Mapped(..) => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::Source;
    use std::io::Write;

    /// One integer per row.
    struct Ints<'s>(&'s mut Vec<u64>);

    struct IntRows<'a>(&'a mut [u64]);

    impl<'a> RowSlices for IntRows<'a> {
        fn take_front(&mut self, n: usize) -> IntRows<'a> {
            let (a, b) = std::mem::take(&mut self.0).split_at_mut(n);
            self.0 = b;
            IntRows(a)
        }
    }

    impl RowTable for Ints<'_> {
        type Rows<'a>
            = IntRows<'a>
        where
            Self: 'a;
        type Plan = ();

        fn grow(&mut self, n: usize) {
            self.0.resize(n, 0);
        }

        fn rows_from(&mut self, from: usize) -> IntRows<'_> {
            IntRows(&mut self.0[from..])
        }

        fn parse(_: &(), text: &[u8], rows: &mut IntRows<'_>) -> Result<(), (usize, RowError)> {
            let mut n = 0;
            for (i, line) in crate::lammps::text::lines(text).enumerate() {
                let t = std::str::from_utf8(line).unwrap_or("");
                rows.0[i] = t.parse().map_err(|_| {
                    (
                        i,
                        RowError::Bad {
                            col: 0,
                            token: t.to_string(),
                            integer: true,
                        },
                    )
                })?;
                n += 1;
            }
            assert_eq!(n, rows.0.len(), "a chunk gets exactly its rows");
            Ok(())
        }
    }

    fn text(rows: usize) -> Vec<u8> {
        let mut t = Vec::new();
        for i in 0..rows {
            writeln!(t, "{}", i * 7 + 3).unwrap();
        }
        t
    }

    fn gz(bytes: &[u8]) -> Vec<u8> {
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all(bytes).unwrap();
        e.finish().unwrap()
    }

    fn read(
        bytes: Vec<u8>,
        count: u64,
        min_row_bytes: usize,
        threads: usize,
    ) -> (Vec<u64>, Outcome, LineReader) {
        read_from(
            Source::from_bytes("t", bytes),
            count,
            min_row_bytes,
            threads,
        )
    }

    /// As [`read`], from a file mapped into memory.
    fn read_mapped(
        bytes: &[u8],
        count: u64,
        min_row_bytes: usize,
        threads: usize,
    ) -> (Vec<u64>, Outcome, LineReader) {
        use std::sync::atomic::AtomicU32;
        static N: AtomicU32 = AtomicU32::new(0);
        let k = N.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!("granavg-pipe-{}-{k}", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        let source = Source::open_mapped(&path, 0).unwrap();
        // The map holds the pages: the name can go at once.
        std::fs::remove_file(&path).unwrap();
        read_from(source, count, min_row_bytes, threads)
    }

    fn read_from(
        source: Source,
        count: u64,
        min_row_bytes: usize,
        threads: usize,
    ) -> (Vec<u64>, Outcome, LineReader) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut lines = LineReader::new(source);
        let mut pipe = ChunkPipeline::default();
        let mut v = Vec::new();
        let out = pool
            .install(|| pipe.read(&mut lines, count, min_row_bytes, &mut Ints(&mut v), &()))
            .unwrap();
        v.truncate(out.lines as usize);
        (v, out, lines)
    }

    #[test]
    fn rows_land_in_file_order_whatever_the_chunks_and_threads() {
        let n = 300_000;
        let want: Vec<u64> = (0..n as u64).map(|i| i * 7 + 3).collect();
        let t = text(n);
        assert!(t.len() > 4 * CHUNK_BYTES, "several chunks");
        for threads in [1, 2, 5] {
            // Known length; unknown length (gzip: the rows grow from 65536 by doubling);
            // a row bound that undercounts the rows (they grow as well).
            for (bytes, min) in [(t.clone(), 2), (gz(&t), 2), (t.clone(), 9)] {
                let (v, out, _) = read(bytes, n as u64, min, threads);
                assert_eq!(out.lines, n as u64);
                assert!(out.error.is_none());
                assert_eq!(v, want, "threads {threads}, min_row_bytes {min}");
            }
            for min in [2, 9] {
                let (v, out, _) = read_mapped(&t, n as u64, min, threads);
                assert_eq!((out.lines, out.error.is_none()), (n as u64, true));
                assert_eq!(v, want, "mapped, threads {threads}, min_row_bytes {min}");
            }
        }
    }

    #[test]
    fn stops_after_count_rows_and_leaves_the_rest_to_the_next_read() {
        let mut t = text(5000);
        t.extend_from_slice(b"ITEM: TIMESTEP\n");
        let (v, out, mut lines) = read(t, 5000, 2, 2);
        assert_eq!((out.lines, v.len(), v[4999]), (5000, 5000, 4999 * 7 + 3));
        assert_eq!(lines.next_line().unwrap(), Some(&b"ITEM: TIMESTEP"[..]));
        assert_eq!(lines.line(), 5001);
    }

    #[test]
    fn a_short_file_gives_the_lines_it_has() {
        let mut t = text(2500);
        let (v, out, _) = read_mapped(&t, 4000, 2, 2);
        assert_eq!((out.lines, v.len(), v[2499]), (2500, 2500, 2499 * 7 + 3));
        let (v, out, _) = read(t.clone(), 4000, 2, 2);
        assert_eq!((out.lines, v.len(), v[2499]), (2500, 2500, 2499 * 7 + 3));
        // Its last line cut before the newline: an error at that line, mapped or read.
        t.pop();
        let path = std::env::temp_dir().join(format!("granavg-pipe-cut-{}", std::process::id()));
        std::fs::write(&path, &t).unwrap();
        for source in [
            Source::open_mapped(&path, 0).unwrap(),
            Source::open(&path).unwrap(),
        ] {
            let mut lines = LineReader::new(source);
            let mut v = Vec::new();
            let e = ChunkPipeline::default()
                .read(&mut lines, 4000, 2, &mut Ints(&mut v), &())
                .unwrap_err();
            assert!(
                e.to_string()
                    .contains(":2500: the file ends inside this line"),
                "{e}"
            );
        }
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn a_mapped_file_leaves_what_follows_the_rows_to_the_next_read() {
        let mut t = text(5000);
        t.extend_from_slice(b"ITEM: TIMESTEP\n");
        let (v, out, mut lines) = read_mapped(&t, 5000, 2, 2);
        assert_eq!((out.lines, v.len(), v[4999]), (5000, 5000, 4999 * 7 + 3));
        assert_eq!(lines.next_line().unwrap(), Some(&b"ITEM: TIMESTEP"[..]));
        assert_eq!(lines.line(), 5001);
    }

    #[test]
    fn the_first_bad_row_in_file_order_is_reported() {
        let n = 200_000;
        let mut t = text(n);
        // Bad rows in the last chunks and one earlier: the earlier one is the error.
        let starts: Vec<usize> = std::iter::once(0)
            .chain(memchr::memchr_iter(b'\n', &t).map(|k| k + 1))
            .collect();
        for row in [199_990, 150_001, 120_000] {
            t[starts[row]] = b'x';
        }
        for threads in [1, 2, 4] {
            for (out, how) in [
                (read(t.clone(), n as u64, 2, threads).1, "read"),
                (read_mapped(&t, n as u64, 2, threads).1, "mapped"),
            ] {
                assert_eq!(out.lines, n as u64);
                let (row, e) = out.error.expect("an error");
                assert_eq!(row, 120_000, "{how}, threads {threads}");
                assert!(matches!(e, RowError::Bad { col: 0, .. }));
            }
        }
    }

    #[test]
    fn zero_rows_read_nothing() {
        let (v, out, mut lines) = read(b"ITEM: X\n".to_vec(), 0, 2, 2);
        assert_eq!((out.lines, v.len()), (0, 0));
        assert_eq!(lines.next_line().unwrap(), Some(&b"ITEM: X"[..]));
    }
}
