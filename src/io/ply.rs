//! PLY point clouds: ASCII, binary little endian and binary big endian.
//!
//! The reader keeps the `vertex` element's `x`, `y`, `z` (any scalar type, narrowed to `f32`)
//! and `red`, `green`, `blue` when all three exist (`uchar` as is; other integer types scaled
//! from their full range, float types from [0, 1]). Every other vertex property and every other
//! element (faces, list properties) is skipped. Headers that claim more data than the file holds
//! fail before any allocation; truncated data and non-finite coordinates are errors naming the
//! vertex; data left after the last declared element (a header claiming fewer records than the
//! file holds) is an error too, found for binary files from the file length before any record
//! is read. The writer produces Pi-Long's layout: binary little endian `float x, y, z` and
//! `uchar red, green, blue` when the cloud has colours.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use crate::io::InputError;
use crate::method::cloud::PointCloud;

mod general;
mod write;
use general::{read_vertices_general, skip_element};
pub use write::{write_ply, write_ply_points};

/// Longest header accepted, bytes: a header is text of a few hundred bytes, so anything longer
/// is a binary file without `end_header`.
const MAX_HEADER_BYTES: u64 = 1 << 20;
/// Points reserved up front when the count could not be checked against a file length.
const UNCHECKED_RESERVE: usize = 1 << 20;
/// Read buffer of [`read_ply_file`], bytes.
const FILE_BUFFER_BYTES: usize = 4 << 20;

/// Why a PLY file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum PlyError {
    /// The bytes could not be read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// The first line is not `ply`.
    #[error("does not start with the line \"ply\"; is this a PLY file?")]
    NotPly,
    /// A header line is malformed.
    #[error("header line {line}: {problem}")]
    Header {
        /// Line number, from 1.
        line: usize,
        /// What is wrong.
        problem: String,
    },
    /// No `vertex` element is declared.
    #[error("the header declares no \"vertex\" element, so there are no points to read")]
    NoVertexElement,
    /// A needed vertex property is missing or is a list.
    #[error("the vertex element has no scalar property \"{0}\"; atoll needs x, y and z")]
    MissingProperty(&'static str),
    /// The header claims more data than follows it.
    #[error(
        "the header claims {count} \"{element}\" records, needing at least {needed_bytes} bytes, \
         but only {available_bytes} bytes follow the header; the file is truncated or its \
         header is wrong"
    )]
    HeaderClaimsTooMuch {
        /// Element name.
        element: String,
        /// Claimed record count.
        count: u64,
        /// Bytes those records need at least.
        needed_bytes: u128,
        /// Bytes after the header.
        available_bytes: u64,
    },
    /// The data ends early.
    #[error("data ends after {read} of {count} \"{element}\" records; the file is truncated")]
    Truncated {
        /// Element name.
        element: String,
        /// Complete records read.
        read: u64,
        /// Records the header claims.
        count: u64,
    },
    /// More data follows the last declared element than the header accounts for.
    #[error(
        "the header claims {count} \"{element}\" records, but {left} {unit} of data follow the \
         last declared element{}; the header's counts are wrong (was the file appended to or \
         its header rewritten?)",
        data_records.map(|n| format!(" (the data holds {n} records)")).unwrap_or_default()
    )]
    TrailingData {
        /// Element name (the vertices).
        element: String,
        /// Records the header claims.
        count: u64,
        /// Records the data holds, when that follows from its length (binary, vertices last).
        data_records: Option<u64>,
        /// How much data is left over, in `unit`s.
        left: u64,
        /// `"bytes"` (binary) or `"non-empty lines"` (ASCII).
        unit: &'static str,
    },
    /// An ASCII value does not parse.
    #[error("\"{element}\" record {record}, property \"{property}\": {token:?} is not a number")]
    BadNumber {
        /// Element name.
        element: String,
        /// Record index, from 0.
        record: u64,
        /// Property name.
        property: String,
        /// The text found (cut to 256 bytes).
        token: String,
    },
    /// A list length is negative or not an integer.
    #[error("\"{element}\" record {record}, list \"{property}\": length {value} is not a count")]
    BadListCount {
        /// Element name.
        element: String,
        /// Record index, from 0.
        record: u64,
        /// Property name.
        property: String,
        /// The length found.
        value: f64,
    },
    /// A coordinate is NaN, infinite or beyond `f32`.
    #[error(
        "vertex {index} has a non-finite position ({}, {}, {}) (NaN, infinite or beyond 32-bit \
         float range); remove such points before export",
        position[0], position[1], position[2]
    )]
    NonFinite {
        /// Vertex index, from 0.
        index: u64,
        /// The coordinates as stored.
        position: [f64; 3],
    },
}

/// Storage type of a PLY scalar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// The value stored in the first `size()` bytes of `b` (missing bytes read as zero).
    #[inline(always)]
    fn decode(self, b: &[u8], big_endian: bool) -> f64 {
        #[inline(always)]
        fn arr<const N: usize>(b: &[u8], big_endian: bool) -> [u8; N] {
            let mut a = [0u8; N];
            for (d, s) in a.iter_mut().zip(b) {
                *d = *s;
            }
            if big_endian {
                a.reverse();
            }
            a
        }
        match self {
            Scalar::I8 => f64::from(i8::from_le_bytes(arr(b, false))),
            Scalar::U8 => f64::from(b.first().copied().unwrap_or(0)),
            Scalar::I16 => f64::from(i16::from_le_bytes(arr(b, big_endian))),
            Scalar::U16 => f64::from(u16::from_le_bytes(arr(b, big_endian))),
            Scalar::I32 => f64::from(i32::from_le_bytes(arr(b, big_endian))),
            Scalar::U32 => f64::from(u32::from_le_bytes(arr(b, big_endian))),
            Scalar::F32 => f64::from(f32::from_le_bytes(arr(b, big_endian))),
            Scalar::F64 => f64::from_le_bytes(arr(b, big_endian)),
        }
    }

    /// An 8-bit colour channel from a value of this type: `uchar` as is, other integers scaled
    /// from their full positive range, floats from [0, 1].
    fn to_color(self, v: f64) -> u8 {
        let full = match self {
            Scalar::U8 => return v.clamp(0.0, 255.0) as u8,
            Scalar::I8 => 127.0,
            Scalar::I16 => 32_767.0,
            Scalar::U16 => 65_535.0,
            Scalar::I32 => 2_147_483_647.0,
            Scalar::U32 => 4_294_967_295.0,
            Scalar::F32 | Scalar::F64 => 1.0,
        };
        let scaled = (v / full * 255.0).round();
        if scaled.is_nan() {
            0
        } else {
            scaled.clamp(0.0, 255.0) as u8
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PropKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Property {
    name: String,
    kind: PropKind,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
}

impl Element {
    /// Record size in bytes when every property is a scalar.
    fn fixed_size(&self) -> Option<usize> {
        self.props.iter().try_fold(0usize, |acc, p| match p.kind {
            PropKind::Scalar(s) => Some(acc + s.size()),
            PropKind::List { .. } => None,
        })
    }

    /// Fewest bytes one record can take in `format`.
    fn min_record_bytes(&self, format: Format) -> u128 {
        match format {
            // One character and one separator per value (lists: at least their length).
            Format::Ascii => 2 * self.props.len() as u128,
            _ => self
                .props
                .iter()
                .map(|p| match p.kind {
                    PropKind::Scalar(s) => s.size() as u128,
                    PropKind::List { count, .. } => count.size() as u128,
                })
                .sum(),
        }
    }

    /// Index of the scalar property `name`.
    fn scalar(&self, name: &str) -> Option<(usize, Scalar)> {
        self.props
            .iter()
            .enumerate()
            .find_map(|(i, p)| match p.kind {
                PropKind::Scalar(s) if p.name == name => Some((i, s)),
                _ => None,
            })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Debug, Clone)]
struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Bytes of the header, `end_header` line included.
    bytes: u64,
}

fn header_error(line: usize, problem: impl Into<String>) -> PlyError {
    PlyError::Header {
        line,
        problem: problem.into(),
    }
}

fn read_header<R: BufRead>(r: &mut R) -> Result<Header, PlyError> {
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut bytes = 0u64;
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    loop {
        line_no += 1;
        buf.clear();
        let n = Read::take(&mut *r, MAX_HEADER_BYTES - bytes).read_until(b'\n', &mut buf)?;
        bytes += n as u64;
        if n == 0 || buf.last() != Some(&b'\n') {
            if line_no == 1 {
                return Err(PlyError::NotPly);
            }
            let problem = if bytes >= MAX_HEADER_BYTES {
                "no end_header within the first 1 MiB"
            } else {
                "the file ends before end_header"
            };
            return Err(header_error(line_no, problem));
        }
        let Ok(text) = std::str::from_utf8(&buf) else {
            if line_no == 1 {
                return Err(PlyError::NotPly);
            }
            return Err(header_error(line_no, "not ASCII text"));
        };
        let words: Vec<&str> = text.split_ascii_whitespace().collect();
        if line_no == 1 {
            if words != ["ply"] {
                return Err(PlyError::NotPly);
            }
            continue;
        }
        match words.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::BinaryLe,
                    "binary_big_endian" => Format::BinaryBe,
                    other => {
                        return Err(header_error(line_no, format!("unknown format {other:?}")))
                    }
                });
            }
            ["element", name, count] => {
                let count = count.parse::<u64>().map_err(|_| {
                    header_error(line_no, format!("element count {count:?} is not a count"))
                })?;
                elements.push(Element {
                    name: (*name).to_owned(),
                    count,
                    props: Vec::new(),
                });
            }
            ["property", rest @ ..] => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| header_error(line_no, "property before any element"))?;
                let scalar = |t: &str| {
                    Scalar::parse(t).ok_or_else(|| {
                        header_error(line_no, format!("unknown property type {t:?}"))
                    })
                };
                let (kind, name) = match rest {
                    ["list", count, item, name] => (
                        PropKind::List {
                            count: scalar(count)?,
                            item: scalar(item)?,
                        },
                        name,
                    ),
                    [t, name] if *t != "list" => (PropKind::Scalar(scalar(t)?), name),
                    _ => return Err(header_error(line_no, "malformed property line")),
                };
                element.props.push(Property {
                    name: (*name).to_owned(),
                    kind,
                });
            }
            ["end_header"] => {
                let format = format
                    .ok_or_else(|| header_error(line_no, "no format line before end_header"))?;
                return Ok(Header {
                    format,
                    elements,
                    bytes,
                });
            }
            [word, ..] => {
                return Err(header_error(
                    line_no,
                    format!("unknown header keyword {word:?}"),
                ))
            }
        }
    }
}

/// Where the vertex element keeps what atoll reads.
struct VertexLayout {
    xyz: [(usize, Scalar); 3],
    rgb: Option<[(usize, Scalar); 3]>,
}

impl VertexLayout {
    fn new(vertex: &Element) -> Result<VertexLayout, PlyError> {
        let need = |name| vertex.scalar(name).ok_or(PlyError::MissingProperty(name));
        let xyz = [need("x")?, need("y")?, need("z")?];
        let rgb = ["red", "green", "blue"]
            .iter()
            .map(|c| vertex.scalar(c))
            .collect::<Option<Vec<_>>>()
            .or_else(|| {
                ["diffuse_red", "diffuse_green", "diffuse_blue"]
                    .iter()
                    .map(|c| vertex.scalar(c))
                    .collect()
            })
            .and_then(|v| <[_; 3]>::try_from(v).ok());
        Ok(VertexLayout { xyz, rgb })
    }
}

/// Collects vertices while checking them.
struct Sink {
    cloud: PointCloud,
}

impl Sink {
    #[inline(always)]
    fn push(&mut self, xyz: [f64; 3], rgb: Option<[u8; 3]>) -> Result<(), PlyError> {
        let p = xyz.map(|v| v as f32);
        if !p.iter().all(|v| v.is_finite()) {
            return Err(self.non_finite(xyz));
        }
        self.cloud.positions.push(p);
        if let (Some(colors), Some(c)) = (self.cloud.colors.as_mut(), rgb) {
            colors.push(c);
        }
        Ok(())
    }

    /// [`Sink::push`] for positions already stored as `f32`.
    #[inline(always)]
    fn push_f32(&mut self, p: [f32; 3], rgb: Option<[u8; 3]>) -> Result<(), PlyError> {
        if !p.iter().all(|v| v.is_finite()) {
            return Err(self.non_finite(p.map(f64::from)));
        }
        self.cloud.positions.push(p);
        if let (Some(colors), Some(c)) = (self.cloud.colors.as_mut(), rgb) {
            colors.push(c);
        }
        Ok(())
    }

    #[cold]
    fn non_finite(&self, position: [f64; 3]) -> PlyError {
        PlyError::NonFinite {
            index: self.cloud.positions.len() as u64,
            position,
        }
    }
}

/// Reads a PLY cloud from any buffered reader (see the module docs for what is kept).
/// Positions are in the file's own units and frame.
///
/// ```
/// use atoll::io::ply::read_ply;
/// let text = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
///             property float z\nend_header\n0 0 0\n1.5 2 -3\n";
/// let cloud = read_ply(text.as_bytes()).unwrap();
/// assert_eq!(cloud.positions, vec![[0.0, 0.0, 0.0], [1.5, 2.0, -3.0]]);
/// assert!(cloud.colors.is_none());
/// ```
pub fn read_ply<R: BufRead>(mut r: R) -> Result<PointCloud, PlyError> {
    let header = read_header(&mut r)?;
    read_body(&mut r, &header, None)
}

/// Reads the PLY cloud at `path` (fast: whole records are decoded from a large buffer, and
/// the header's counts are checked against the file length first). Errors name the path.
///
/// ```
/// use atoll::method::cloud::PointCloud;
/// use atoll::io::ply::{read_ply_file, write_ply};
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("cloud.ply");
/// let cloud = PointCloud { positions: vec![[1.0, 2.0, 3.0]], colors: Some(vec![[9, 8, 7]]) };
/// write_ply(std::fs::File::create(&path).unwrap(), &cloud).unwrap();
/// assert_eq!(read_ply_file(&path).unwrap(), cloud);
/// ```
pub fn read_ply_file(path: &Path) -> Result<PointCloud, InputError> {
    let err = |e: PlyError| InputError::new(path, e);
    let file = File::open(path).map_err(|e| InputError::new(path, e))?;
    let len = file.metadata().map_err(|e| InputError::new(path, e))?.len();
    let mut r = BufReader::with_capacity(FILE_BUFFER_BYTES, file);
    let header = read_header(&mut r).map_err(err)?;
    read_body(&mut r, &header, Some(len.saturating_sub(header.bytes))).map_err(err)
}

fn read_body<R: BufRead>(
    r: &mut R,
    header: &Header,
    available_bytes: Option<u64>,
) -> Result<PointCloud, PlyError> {
    let vertex_at = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or(PlyError::NoVertexElement)?;
    let vertex = &header.elements[vertex_at];
    let layout = VertexLayout::new(vertex)?;
    if let Some(available) = available_bytes {
        // ASCII data may lack the final separator.
        let slack = u128::from(header.format == Format::Ascii);
        let mut needed = 0u128;
        for e in &header.elements[..=vertex_at] {
            needed += u128::from(e.count) * e.min_record_bytes(header.format);
            if needed > u128::from(available) + slack {
                return Err(PlyError::HeaderClaimsTooMuch {
                    element: e.name.clone(),
                    count: e.count,
                    needed_bytes: needed,
                    available_bytes: available,
                });
            }
        }
    }
    if let Some(available) = available_bytes {
        check_exact_length(header, vertex_at, available)?;
    }
    for e in &header.elements[..vertex_at] {
        skip_element(r, e, header.format)?;
    }
    // The count is trusted for the reservation only once checked against the file length.
    let count = usize::try_from(vertex.count).unwrap_or(usize::MAX);
    let reserve = if available_bytes.is_some() {
        count
    } else {
        count.min(UNCHECKED_RESERVE)
    };
    let mut sink = Sink {
        cloud: PointCloud {
            positions: Vec::with_capacity(reserve),
            colors: layout.rgb.map(|_| Vec::with_capacity(reserve)),
        },
    };
    match (header.format, vertex.fixed_size()) {
        (Format::BinaryLe | Format::BinaryBe, Some(size)) => {
            read_vertices_fixed(r, vertex, &layout, size, header.format, &mut sink)?
        }
        _ => read_vertices_general(r, vertex, &layout, header.format, &mut sink)?,
    }
    for e in &header.elements[vertex_at + 1..] {
        skip_element(r, e, header.format)?;
    }
    check_nothing_left(r, header, vertex_at)?;
    Ok(sink.cloud)
}

/// Records the data holds when the vertices are the last element and `left` bytes follow the
/// declared ones (binary, fixed-size vertices only).
fn data_records(header: &Header, vertex_at: usize, left: u64) -> Option<u64> {
    let vertex = &header.elements[vertex_at];
    let size = vertex.fixed_size().filter(|&s| s > 0)? as u64;
    (vertex_at + 1 == header.elements.len() && header.format != Format::Ascii)
        .then(|| vertex.count.saturating_add(left / size))
}

/// Binary data with fixed-size records has an exact length: refuses a file longer than its
/// header declares before reading a record (the fast path's check).
fn check_exact_length(header: &Header, vertex_at: usize, available: u64) -> Result<(), PlyError> {
    if header.format == Format::Ascii {
        return Ok(());
    }
    let mut exact = 0u128;
    for e in &header.elements {
        let Some(size) = e.fixed_size() else {
            return Ok(());
        };
        exact += u128::from(e.count) * size as u128;
    }
    match u64::try_from(u128::from(available).saturating_sub(exact)) {
        Ok(0) => Ok(()),
        left => {
            let left = left.unwrap_or(u64::MAX);
            Err(trailing(header, vertex_at, left, "bytes"))
        }
    }
}

fn trailing(header: &Header, vertex_at: usize, left: u64, unit: &'static str) -> PlyError {
    let vertex = &header.elements[vertex_at];
    PlyError::TrailingData {
        element: vertex.name.clone(),
        count: vertex.count,
        data_records: data_records(header, vertex_at, left),
        left,
        unit,
    }
}

/// After the last declared element the data must end: binary files hold no further byte,
/// ASCII files only blank lines.
fn check_nothing_left<R: BufRead>(
    r: &mut R,
    header: &Header,
    vertex_at: usize,
) -> Result<(), PlyError> {
    let ascii = header.format == Format::Ascii;
    let (mut left, mut in_line) = (0u64, false);
    loop {
        let buf = r.fill_buf()?;
        if buf.is_empty() {
            break;
        }
        if ascii {
            for &b in buf {
                if b == b'\n' {
                    in_line = false;
                } else if !in_line && !b.is_ascii_whitespace() {
                    in_line = true;
                    left += 1;
                }
            }
        } else {
            left += buf.len() as u64;
        }
        let n = buf.len();
        r.consume(n);
    }
    if left == 0 {
        return Ok(());
    }
    let unit = if ascii { "non-empty lines" } else { "bytes" };
    Err(trailing(header, vertex_at, left, unit))
}

/// Calls `f` on each of `count` records of `size` bytes, decoding straight from the reader's
/// buffer; a record split across buffer refills is reassembled in a small carry buffer.
fn for_each_record<R: BufRead>(
    r: &mut R,
    element: &Element,
    size: usize,
    mut f: impl FnMut(&[u8]) -> Result<(), PlyError>,
) -> Result<(), PlyError> {
    let truncated = |read| PlyError::Truncated {
        element: element.name.clone(),
        read,
        count: element.count,
    };
    if size == 0 {
        return Ok(());
    }
    let mut done = 0u64;
    let mut carry: Vec<u8> = Vec::with_capacity(size);
    while done < element.count {
        let buf = r.fill_buf()?;
        if buf.is_empty() {
            return Err(truncated(done));
        }
        if !carry.is_empty() {
            let take = (size - carry.len()).min(buf.len());
            carry.extend_from_slice(&buf[..take]);
            r.consume(take);
            if carry.len() == size {
                f(&carry)?;
                done += 1;
                carry.clear();
            }
            continue;
        }
        let left = usize::try_from(element.count - done).unwrap_or(usize::MAX);
        let whole = (buf.len() / size).min(left);
        if whole == 0 {
            let n = buf.len();
            carry.extend_from_slice(buf);
            r.consume(n);
            continue;
        }
        for record in buf[..whole * size].chunks_exact(size) {
            f(record)?;
        }
        r.consume(whole * size);
        done += whole as u64;
    }
    Ok(())
}

fn read_vertices_fixed<R: BufRead>(
    r: &mut R,
    vertex: &Element,
    layout: &VertexLayout,
    size: usize,
    format: Format,
    sink: &mut Sink,
) -> Result<(), PlyError> {
    let big = format == Format::BinaryBe;
    // Byte offset of each property in a record.
    let offsets: Vec<usize> = vertex
        .props
        .iter()
        .scan(0, |at, p| {
            let here = *at;
            if let PropKind::Scalar(s) = p.kind {
                *at += s.size();
            }
            Some(here)
        })
        .collect();
    let at = |(i, s): (usize, Scalar)| (offsets.get(i).copied().unwrap_or(0), s);
    let xyz = layout.xyz.map(at);
    let rgb = layout.rgb.map(|c| c.map(at));
    // Pi-Long's layout and most others: little-endian `float` positions, `uchar` colours.
    let plain_colours = rgb.is_none_or(|c| c.iter().all(|k| k.1 == Scalar::U8));
    if !big && plain_colours && xyz.iter().all(|k| k.1 == Scalar::F32) {
        let f = |rec: &[u8], o: usize| {
            let b = rec.get(o..o + 4).and_then(|b| <[u8; 4]>::try_from(b).ok());
            f32::from_le_bytes(b.unwrap_or([0; 4]))
        };
        let byte = |rec: &[u8], o: usize| rec.get(o).copied().unwrap_or(0);
        let [ox, oy, oz] = xyz.map(|k| k.0);
        return match rgb.map(|c| c.map(|k| k.0)) {
            Some([or, og, ob]) => for_each_record(r, vertex, size, |rec| {
                let c = [byte(rec, or), byte(rec, og), byte(rec, ob)];
                sink.push_f32([f(rec, ox), f(rec, oy), f(rec, oz)], Some(c))
            }),
            None => for_each_record(r, vertex, size, |rec| {
                sink.push_f32([f(rec, ox), f(rec, oy), f(rec, oz)], None)
            }),
        };
    }
    let get = |rec: &[u8], (off, s): (usize, Scalar)| s.decode(rec.get(off..).unwrap_or(&[]), big);
    for_each_record(r, vertex, size, |rec| {
        let p = xyz.map(|k| get(rec, k));
        let c = rgb.map(|c| c.map(|k| k.1.to_color(get(rec, k))));
        sink.push(p, c)
    })
}

#[cfg(test)]
mod tests;
