//! VTK XML files (`.vtu`, `.vtp`), as YADE's VTKRecorder writes them: ASCII data arrays, or
//! appended raw data, zlib-compressed or not.
//!
//! A small reader of our own rather than vtkio's: on YADE's own `intrs` files vtkio 0.6 panics
//! (empty `Verts` arrays) or drops the cell data (more cell values than cells, which
//! VTKRecorder writes for periodic interactions). See docs/formats-yade-mercury.md.

use super::data::{CellKind, VtkData};
use super::tokens::parse_finite;
use crate::error::ReadError;
use std::io::Read;
use std::path::Path;

/// The bytes after AppendedData's `_` marker.
struct Appended<'a> {
    data: &'a [u8],
    base64: bool,
}

/// Base64 characters, skipping whitespace, decoded in units (each unit ends with its own
/// padding, as VTK writes a header and its payload).
#[derive(Clone)]
struct Base64Chars<'a> {
    src: &'a [u8],
    pos: usize,
}

impl<'a> Base64Chars<'a> {
    fn new(src: &'a [u8]) -> Self {
        Base64Chars { src, pos: 0 }
    }

    fn next_char(&mut self) -> Option<u8> {
        while let Some(&c) = self.src.get(self.pos) {
            self.pos += 1;
            if !c.is_ascii_whitespace() {
                return Some(c);
            }
        }
        None
    }

    /// Decodes one unit of `n` bytes (4·⌈n/3⌉ characters) into `out`.
    fn decode(&mut self, n: usize, out: &mut Vec<u8>) -> Option<()> {
        let val = |c: u8| -> Option<u32> {
            Some(match c {
                b'A'..=b'Z' => (c - b'A') as u32,
                b'a'..=b'z' => (c - b'a') as u32 + 26,
                b'0'..=b'9' => (c - b'0') as u32 + 52,
                b'+' => 62,
                b'/' => 63,
                b'=' => 0,
                _ => return None,
            })
        };
        let mut left = n;
        while left > 0 {
            let mut g = 0u32;
            for _ in 0..4 {
                g = (g << 6) | val(self.next_char()?)?;
            }
            let bytes = [(g >> 16) as u8, (g >> 8) as u8, g as u8];
            let k = left.min(3);
            out.extend_from_slice(&bytes[..k]);
            left -= k;
        }
        Some(())
    }
}

/// How a file lays out its binary arrays: the `VTKFile` element's `byte_order`,
/// `header_type` and `compressor`.
#[derive(Debug, Clone, Copy)]
struct Encoding {
    little_endian: bool,
    header_u64: bool,
    compressed: bool,
}

impl Default for Encoding {
    fn default() -> Encoding {
        Encoding {
            little_endian: true,
            header_u64: false,
            compressed: false,
        }
    }
}

/// Buffers kept from array to array of one file: a cell section's connectivity and
/// offsets (which come as two arrays and are checked together), and the decoded bytes.
#[derive(Default)]
struct ArrayBuffers {
    conn: Vec<f64>,
    offs: Vec<f64>,
    scratch: Vec<u8>,
}

#[derive(Default)]
struct ArrayTag {
    ty: String,
    name: String,
    components: usize,
    format: String,
    offset: Option<usize>,
    section: String,
    text: String,
}

/// Parses the VTK XML `bytes` of `path` into `out` (buffers reused). Only the first piece
/// is read; more than one is an error.
pub fn parse_xml(path: &Path, bytes: &[u8], out: &mut VtkData) -> Result<(), ReadError> {
    out.clear();
    let err = |msg: String| ReadError::in_file(path, msg);
    // The XML part ends where raw appended data begins.
    let appended_at = find(bytes, b"<AppendedData");
    let header_end = appended_at.unwrap_or(bytes.len());
    let header = std::str::from_utf8(&bytes[..header_end]).map_err(|e| {
        err(format!(
            "XML header is not UTF-8 (byte {})",
            e.valid_up_to()
        ))
    })?;
    let raw: Option<Appended> = match appended_at {
        Some(a) => {
            let rest = &bytes[a..];
            let gt =
                find(rest, b">").ok_or_else(|| err("unterminated <AppendedData> tag".into()))?;
            let tag = std::str::from_utf8(&rest[..gt]).unwrap_or("");
            let base64 = match attr(tag, "encoding") {
                None | Some("raw") => false,
                Some("base64") => true,
                Some(enc) => {
                    return Err(err(format!(
                        "AppendedData encoding '{enc}' is not supported (expected raw or base64)"
                    )))
                }
            };
            let us = find(&rest[gt..], b"_")
                .ok_or_else(|| err("AppendedData has no '_' marker".into()))?;
            Some(Appended {
                data: &rest[gt + us + 1..],
                base64,
            })
        }
        None => None,
    };

    let mut enc = Encoding::default();
    let mut pieces = 0usize;
    let mut n_points: Option<usize> = None;
    let mut stack: Vec<String> = Vec::new();
    let mut current: Option<ArrayTag> = None;
    let mut bufs = ArrayBuffers::default();
    let mut pos = 0usize;
    let h = header.as_bytes();
    while pos < h.len() {
        let lt = match find(&h[pos..], b"<") {
            Some(i) => pos + i,
            None => break,
        };
        if let Some(a) = current.as_mut() {
            // Text directly inside a DataArray (nested InformationKey elements are skipped).
            if stack.last().map(|s| s.as_str()) == Some("DataArray") {
                a.text.push_str(&header[pos..lt]);
            }
        }
        let rest = &header[lt..];
        if rest.starts_with("<?") {
            pos = lt
                + rest
                    .find("?>")
                    .ok_or_else(|| err("unterminated <? ?>".into()))?
                + 2;
            continue;
        }
        if rest.starts_with("<!--") {
            pos = lt
                + rest
                    .find("-->")
                    .ok_or_else(|| err("unterminated comment".into()))?
                + 3;
            continue;
        }
        let gt = rest
            .find('>')
            .ok_or_else(|| err("unterminated tag".into()))?;
        let tag = &rest[1..gt];
        pos = lt + gt + 1;
        if let Some(name) = tag.strip_prefix('/') {
            let name = name.trim();
            if stack.pop().as_deref() != Some(name) {
                return Err(err(format!(
                    "closing </{name}> does not match the open element"
                )));
            }
            if name == "DataArray" && !stack.iter().any(|s| s == "DataArray") {
                if let Some(a) = current.take() {
                    finish_array(path, a, raw.as_ref(), enc, out, &mut bufs)?;
                }
            }
            continue;
        }
        let self_closing = tag.ends_with('/');
        let tag = tag.trim_end_matches('/');
        let name = tag.split_ascii_whitespace().next().unwrap_or("");
        match name {
            "VTKFile" => {
                if let Some(t) = attr(tag, "type") {
                    out.dataset.push_str(t);
                }
                enc.little_endian = attr(tag, "byte_order") != Some("BigEndian");
                enc.header_u64 = attr(tag, "header_type") == Some("UInt64");
                enc.compressed = match attr(tag, "compressor") {
                    None | Some("") => false,
                    Some("vtkZLibDataCompressor") => true,
                    Some(c) => {
                        return Err(err(format!(
                            "compressor {c} is not supported (only vtkZLibDataCompressor)"
                        )))
                    }
                };
            }
            "Piece" => {
                pieces += 1;
                if pieces > 1 {
                    return Err(err("more than one <Piece> is not supported".into()));
                }
                n_points = Some(usize_attr(path, tag, "NumberOfPoints")?.unwrap_or(0));
            }
            "DataArray" => {
                let section = stack.last().cloned().unwrap_or_default();
                let components = usize_attr(path, tag, "NumberOfComponents")?.unwrap_or(1);
                if components == 0 || components > 64 {
                    return Err(err(format!(
                        "DataArray has NumberOfComponents {components}"
                    )));
                }
                let a = ArrayTag {
                    ty: attr(tag, "type").unwrap_or("").to_string(),
                    name: attr(tag, "Name").unwrap_or("").to_string(),
                    components,
                    format: attr(tag, "format").unwrap_or("ascii").to_string(),
                    offset: usize_attr(path, tag, "offset")?,
                    section,
                    text: String::new(),
                };
                if self_closing {
                    finish_array(path, a, raw.as_ref(), enc, out, &mut bufs)?;
                } else {
                    current = Some(a);
                }
            }
            _ => {}
        }
        if !self_closing {
            stack.push(name.to_string());
        }
    }
    if current.is_some() || stack.iter().any(|s| s == "VTKFile") && appended_at.is_none() {
        return Err(err("file ends inside an element (truncated?)".into()));
    }
    let np = n_points.ok_or_else(|| err("no <Piece> element".into()))?;
    if let Some(&c) = out.connectivity.iter().find(|&&c| c >= np) {
        return Err(err(format!(
            "a cell names point {c}, but there are {np} points"
        )));
    }
    if out.points.len() != 3 * np {
        return Err(err(format!(
            "Points hold {} values, NumberOfPoints {np} needs {}",
            out.points.len(),
            3 * np
        )));
    }
    Ok(())
}

fn finish_array(
    path: &Path,
    a: ArrayTag,
    raw: Option<&Appended>,
    enc: Encoding,
    out: &mut VtkData,
    bufs: &mut ArrayBuffers,
) -> Result<(), ReadError> {
    let mut values = Vec::new();
    decode(path, &a, raw, enc, &mut values, &mut bufs.scratch)?;
    let ArrayBuffers { conn, offs, .. } = bufs;
    let err = |msg: String| ReadError::in_file(path, msg);
    match a.section.as_str() {
        "Points" => out.points = values,
        "PointData" | "CellData" => {
            let arr = if a.section == "PointData" {
                out.push_point_array()
            } else {
                out.push_cell_array()
            };
            arr.name.push_str(&a.name);
            arr.components = a.components;
            if values.len() % a.components != 0 {
                return Err(err(format!(
                    "array {} holds {} values, not a multiple of its {} components",
                    a.name,
                    values.len(),
                    a.components
                )));
            }
            arr.values = values;
        }
        "Lines" | "Verts" | "Polys" | "Strips" | "Cells" => {
            match a.name.as_str() {
                "connectivity" => *conn = values,
                "offsets" => {
                    *offs = values;
                    if !offs.is_empty() {
                        if out.cell_kind != CellKind::None {
                            return Err(err(format!(
                                "{} cells besides other cells are not supported",
                                a.section
                            )));
                        }
                        out.cell_kind = match a.section.as_str() {
                            "Lines" => CellKind::Lines,
                            "Verts" => CellKind::Vertices,
                            "Cells" => CellKind::Cells,
                            _ => CellKind::Polygons,
                        };
                        let mut prev = 0usize;
                        out.connectivity.clear();
                        out.offsets.clear();
                        for &o in offs.iter() {
                            let o = o as usize;
                            if o < prev || o > conn.len() {
                                return Err(err(format!("{} offsets are not increasing within the {} connectivity values", a.section, conn.len())));
                            }
                            prev = o;
                            out.offsets.push(o);
                        }
                        out.connectivity.extend(conn.iter().map(|&c| c as usize));
                    }
                }
                _ => {}
            }
        }
        _ => {}
    }
    Ok(())
}

fn decode(
    path: &Path,
    a: &ArrayTag,
    raw: Option<&Appended>,
    enc: Encoding,
    values: &mut Vec<f64>,
    scratch: &mut Vec<u8>,
) -> Result<(), ReadError> {
    let Encoding {
        little_endian,
        header_u64,
        compressed,
    } = enc;
    let err = |msg: String| ReadError::in_file(path, format!("array {}: {msg}", a.name));
    let width = match a.ty.as_str() {
        "Int8" | "UInt8" => 1,
        "Int16" | "UInt16" => 2,
        "Int32" | "UInt32" | "Float32" => 4,
        "Int64" | "UInt64" | "Float64" => 8,
        t => return Err(err(format!("unknown type '{t}'"))),
    };
    match a.format.as_str() {
        "ascii" => {
            for (i, t) in a.text.split_ascii_whitespace().enumerate() {
                match parse_finite(t) {
                    Some(v) => values.push(v),
                    None => {
                        return Err(err(format!(
                            "value {} is '{t}', expected a finite number",
                            i + 1
                        )))
                    }
                }
            }
            Ok(())
        }
        "appended" | "binary" => {
            let hs = if header_u64 { 8 } else { 4 };
            let truncated = || err("binary data is truncated".into());
            // Where the array's bytes (raw) or base64 characters begin.
            let (src, base64): (&[u8], bool) = if a.format == "binary" {
                (a.text.as_bytes(), true)
            } else {
                let raw = raw.ok_or_else(|| {
                    err("format appended but the file has no AppendedData".into())
                })?;
                let off = a
                    .offset
                    .ok_or_else(|| err("format appended without an offset".into()))?;
                let src = raw
                    .data
                    .get(off..)
                    .ok_or_else(|| err(format!("offset {off} is beyond the appended data")))?;
                (src, raw.base64)
            };
            let uint = |b: &[u8], i: usize| -> Option<usize> {
                let s = b.get(i * hs..(i + 1) * hs)?;
                let v = if hs == 8 {
                    let a: [u8; 8] = s.try_into().ok()?;
                    if little_endian {
                        u64::from_le_bytes(a)
                    } else {
                        u64::from_be_bytes(a)
                    }
                } else {
                    let a: [u8; 4] = s.try_into().ok()?;
                    (if little_endian {
                        u32::from_le_bytes(a)
                    } else {
                        u32::from_be_bytes(a)
                    }) as u64
                };
                usize::try_from(v).ok()
            };
            // The header (block table, or byte count) and then the payload. In base64 VTK
            // encodes the header and the payload separately, each with its own padding.
            let mut header: Vec<u8> = Vec::new();
            let body: Vec<u8>;
            let body_raw: &[u8];
            let mut chars = Base64Chars::new(src);
            let header_len = if compressed {
                if base64 {
                    // 3 ints are 12 or 24 bytes: whole base64 groups, so they decode alone.
                    let mut first = chars.clone();
                    first.decode(3 * hs, &mut header).ok_or_else(truncated)?;
                } else {
                    header.extend_from_slice(src.get(..3 * hs).ok_or_else(truncated)?);
                }
                let nb = uint(&header, 0).ok_or_else(truncated)?;
                // The block table must be in the file before anything is sized from it.
                let len = nb
                    .checked_add(3)
                    .and_then(|n| n.checked_mul(hs))
                    .ok_or_else(truncated)?;
                if len > src.len() {
                    return Err(truncated());
                }
                len
            } else {
                hs
            };
            header.clear();
            if base64 {
                chars
                    .decode(header_len, &mut header)
                    .ok_or_else(truncated)?;
            } else {
                header.extend_from_slice(src.get(..header_len).ok_or_else(truncated)?);
            }
            let payload_len = if compressed {
                let nb = uint(&header, 0).ok_or_else(truncated)?;
                let mut total = 0usize;
                for b in 0..nb {
                    total = total
                        .checked_add(uint(&header, 3 + b).ok_or_else(truncated)?)
                        .ok_or_else(truncated)?;
                }
                total
            } else {
                uint(&header, 0).ok_or_else(truncated)?
            };
            if base64 {
                if payload_len / 3 * 4 > src.len() {
                    return Err(truncated());
                }
                let mut b = Vec::new();
                chars.decode(payload_len, &mut b).ok_or_else(truncated)?;
                body = b;
                body_raw = &body;
            } else {
                body_raw = src
                    .get(header_len..header_len.checked_add(payload_len).ok_or_else(truncated)?)
                    .ok_or_else(truncated)?;
            }
            scratch.clear();
            if compressed {
                let nb = uint(&header, 0).ok_or_else(truncated)?;
                let bs = uint(&header, 1).ok_or_else(truncated)?;
                let last = uint(&header, 2).ok_or_else(truncated)?;
                let mut at = 0usize;
                for b in 0..nb {
                    let cs = uint(&header, 3 + b).ok_or_else(truncated)?;
                    let block = body_raw.get(at..at + cs).ok_or_else(truncated)?;
                    let before = scratch.len();
                    let want = if b + 1 == nb && last != 0 { last } else { bs };
                    flate2::read::ZlibDecoder::new(block)
                        .take(want as u64 + 1)
                        .read_to_end(scratch)
                        .map_err(|e| err(format!("zlib block {b}: {e}")))?;
                    if scratch.len() - before != want {
                        return Err(err(format!(
                            "zlib block {b} holds {} bytes, expected {want}",
                            scratch.len() - before
                        )));
                    }
                    at += cs;
                }
            } else {
                scratch.extend_from_slice(body_raw);
            }
            if scratch.len() % width != 0 {
                return Err(err(format!(
                    "{} bytes are not a whole number of {}",
                    scratch.len(),
                    a.ty
                )));
            }
            for (i, c) in scratch.chunks_exact(width).enumerate() {
                let v = to_f64(&a.ty, c, little_endian);
                if !v.is_finite() {
                    return Err(err(format!(
                        "value {} is {v}, expected a finite number",
                        i + 1
                    )));
                }
                values.push(v);
            }
            Ok(())
        }
        f => Err(err(format!(
            "format '{f}' is not supported (write ascii, or appended raw)"
        ))),
    }
}

fn to_f64(ty: &str, c: &[u8], le: bool) -> f64 {
    macro_rules! conv {
        ($t:ty, $n:expr) => {{
            let mut a = [0u8; $n];
            a.copy_from_slice(c);
            (if le {
                <$t>::from_le_bytes(a)
            } else {
                <$t>::from_be_bytes(a)
            }) as f64
        }};
    }
    match ty {
        "Int8" => conv!(i8, 1),
        "UInt8" => conv!(u8, 1),
        "Int16" => conv!(i16, 2),
        "UInt16" => conv!(u16, 2),
        "Int32" => conv!(i32, 4),
        "UInt32" => conv!(u32, 4),
        "Float32" => conv!(f32, 4),
        "Int64" => conv!(i64, 8),
        "UInt64" => conv!(u64, 8),
        _ => conv!(f64, 8),
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// The value of attribute `key` in a start tag (double-quoted).
fn attr<'a>(tag: &'a str, key: &str) -> Option<&'a str> {
    let mut rest = tag;
    while let Some(i) = rest.find(key) {
        let before_ok = i == 0 || rest.as_bytes()[i - 1].is_ascii_whitespace();
        let after = &rest[i + key.len()..];
        let after_t = after.trim_start();
        if before_ok && after_t.starts_with('=') {
            let v = after_t[1..].trim_start();
            if let Some(v) = v.strip_prefix('"') {
                return v.find('"').map(|e| &v[..e]);
            }
            return None;
        }
        rest = after;
    }
    None
}

fn usize_attr(path: &Path, tag: &str, key: &str) -> Result<Option<usize>, ReadError> {
    match attr(tag, key) {
        None => Ok(None),
        Some(v) => v.trim().parse::<usize>().map(Some).map_err(|_| {
            ReadError::in_file(
                path,
                format!("attribute {key}=\"{v}\": expected a non-negative integer"),
            )
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attributes_are_found_by_whole_name() {
        let t = r#"DataArray type="Float64" Name="forceN" NumberOfComponents="3" format="ascii""#;
        assert_eq!(attr(t, "Name"), Some("forceN"));
        assert_eq!(attr(t, "type"), Some("Float64"));
        assert_eq!(attr(t, "NumberOfComponents"), Some("3"));
        assert_eq!(attr(t, "offset"), None);
    }

    #[test]
    fn appended_zlib_round_trip() {
        use std::io::Write;
        // Two Float64 values in one zlib block, as VTK writes them (UInt32 header).
        let payload: Vec<u8> = [1.5f64, -2.25]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&payload).unwrap();
        let comp = z.finish().unwrap();
        let mut raw = Vec::new();
        for v in [1u32, 16, 16, comp.len() as u32] {
            raw.extend(v.to_le_bytes());
        }
        raw.extend(&comp);
        let mut file = br#"<?xml version="1.0"?>
<VTKFile type="PolyData" byte_order="LittleEndian" header_type="UInt32" compressor="vtkZLibDataCompressor">
<PolyData><Piece NumberOfPoints="0"><PointData></PointData><CellData>
<DataArray type="Float64" Name="f" format="appended" offset="0"/>
</CellData><Points><DataArray type="Float32" NumberOfComponents="3" format="ascii"></DataArray></Points></Piece></PolyData>
<AppendedData encoding="raw">
 _"#
        .to_vec();
        file.extend(&raw);
        file.extend(b"\n</AppendedData></VTKFile>\n");
        let mut d = VtkData::default();
        parse_xml(Path::new("t.vtp"), &file, &mut d).unwrap();
        assert_eq!(d.cell_array("f").unwrap().values, vec![1.5, -2.25]);
        // A truncated block table is an error, not a panic.
        let cut = &file[..file.len() - raw.len() - 30 + 8];
        assert!(parse_xml(Path::new("t.vtp"), cut, &mut d).is_err());
    }
}
