//! The restart file: the resolved scene and every bit of state the next step reads
//! (positions, velocities, forces, the neighbour list with its history), so that a
//! continued run is bit-identical to an uninterrupted one.
//!
//! Layout: little-endian; length-prefixed byte strings, u64 and f64 values; a trailing
//! FNV-1a checksum of everything before it.

/// First record of every restart file.
pub const MAGIC: &[u8] = b"granavg-sim restart v1";

/// Appends values to a byte buffer.
#[derive(Default)]
pub struct ByteWriter {
    buf: Vec<u8>,
}

impl ByteWriter {
    pub fn new() -> Self {
        ByteWriter::default()
    }
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    pub fn vec(&mut self, v: &granavg_model::Vector) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
    pub fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.buf.extend_from_slice(b);
    }
    /// The buffer with its checksum.
    pub fn finish(mut self) -> Vec<u8> {
        let h = fnv(&self.buf);
        self.u64(h);
        self.buf
    }
}

fn fnv(b: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &x in b {
        h ^= x as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Reads what [`ByteWriter`] wrote, checking the checksum first.
pub struct ByteReader<'a> {
    buf: &'a [u8],
    pos: usize,
    end: usize,
    ok: bool,
}

impl<'a> ByteReader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        let ok = buf.len() >= 8 && {
            let (body, tail) = buf.split_at(buf.len() - 8);
            u64::from_le_bytes(tail.try_into().unwrap()) == fnv(body)
        };
        ByteReader {
            buf,
            pos: 0,
            end: buf.len().saturating_sub(8),
            ok,
        }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if !self.ok {
            return Err("checksum mismatch: the file is damaged or truncated".into());
        }
        if self.pos + n > self.end {
            return Err(format!("ends early at byte {} (wanted {n} more)", self.pos));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    pub fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    pub fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
    pub fn vec(&mut self) -> Result<granavg_model::Vector, String> {
        Ok(granavg_model::Vector::new(
            self.f64()?,
            self.f64()?,
            self.f64()?,
        ))
    }
    pub fn bytes(&mut self) -> Result<&'a [u8], String> {
        let n = self.u64()? as usize;
        self.take(n)
    }
    pub fn at_end(&self) -> bool {
        self.pos == self.end
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_damage() {
        let mut w = ByteWriter::new();
        w.bytes(MAGIC);
        w.f64(-0.1);
        w.u64(7);
        let b = w.finish();
        let mut r = ByteReader::new(&b);
        assert_eq!(r.bytes().unwrap(), MAGIC);
        assert_eq!(r.f64().unwrap().to_bits(), (-0.1f64).to_bits());
        assert_eq!(r.u64().unwrap(), 7);
        assert!(r.at_end());
        let mut bad = b.clone();
        bad[10] ^= 1;
        assert!(ByteReader::new(&bad)
            .u64()
            .unwrap_err()
            .contains("checksum"));
    }
}
