//! Text rows formatted on all threads of the current rayon pool, written in row order.

use rayon::prelude::*;
use std::io::{self, Write};

/// Rows one task formats into one buffer. Fixed (not derived from the thread count), and
/// each row's text depends on that row alone, so the bytes never depend on the threads.
const CHUNK_ROWS: usize = 16;
/// Chunks formatted while the previous batch is written: small enough that the buffers
/// stay in cache (a 246-column fields.json row is 6.5 kB; batches of 13 MB made the JSON
/// rows 40 % slower than one reused line buffer), large enough to share among threads.
const BATCH_CHUNKS: usize = 8;

/// Writes the text of every row of `rows` to `w`, in order; `format(i, row, out)` appends
/// the text of row `i` to `out`. Formatting of one batch overlaps writing of the previous.
pub fn write_rows<W, F>(w: &mut W, rows: &[Vec<f64>], format: F) -> io::Result<()>
where
    W: Write + Send,
    F: Fn(usize, &[f64], &mut Vec<u8>) + Sync,
{
    let batch_rows = CHUNK_ROWS * BATCH_CHUNKS;
    let fill = |bufs: &mut Vec<Vec<u8>>, first: usize| {
        let batch = &rows[first..rows.len().min(first + batch_rows)];
        let chunks = batch.len().div_ceil(CHUNK_ROWS);
        bufs.resize_with(chunks, Vec::new);
        bufs.par_iter_mut()
            .zip(batch.par_chunks(CHUNK_ROWS))
            .enumerate()
            .for_each(|(k, (buf, chunk))| {
                buf.clear();
                for (j, row) in chunk.iter().enumerate() {
                    format(first + k * CHUNK_ROWS + j, row, buf);
                }
            });
    };
    let put = |w: &mut W, bufs: &[Vec<u8>]| bufs.iter().try_for_each(|b| w.write_all(b));
    let mut ready = Vec::new();
    let mut next = Vec::new();
    fill(&mut ready, 0);
    let mut first = batch_rows;
    while first < rows.len() {
        let (written, ()) = rayon::join(|| put(w, &ready), || fill(&mut next, first));
        written?;
        std::mem::swap(&mut ready, &mut next);
        first += batch_rows;
    }
    put(w, &ready)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Row `i`'s text at its place for table sizes around the chunk and batch edges, on
    /// one and on three threads.
    #[test]
    fn rows_come_out_in_order_whatever_the_threads() {
        let batch = CHUNK_ROWS * BATCH_CHUNKS;
        for n in [
            0,
            1,
            CHUNK_ROWS - 1,
            CHUNK_ROWS + 1,
            batch,
            batch + 1,
            3 * batch + 7,
        ] {
            let rows: Vec<Vec<f64>> = (0..n).map(|i| vec![i as f64, 0.5]).collect();
            let want: String = (0..n).map(|i| format!("{i}:{i},0.5\n")).collect();
            for threads in [1, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut out = Vec::new();
                pool.install(|| {
                    write_rows(&mut out, &rows, |i, row, buf| {
                        writeln!(buf, "{i}:{},{}", row[0], row[1]).unwrap();
                    })
                })
                .unwrap();
                assert_eq!(String::from_utf8(out).unwrap(), want, "{n} rows, {threads}");
            }
        }
    }
}
