//! The record-at-a-time path of the PLY reader: ASCII data, list properties, and elements
//! before the vertices that must be skipped. Binary vertices without lists take the faster
//! whole-record path in the parent module.

use std::io::BufRead;

use super::{Element, Format, PlyError, PropKind, Scalar, Sink, VertexLayout};

/// Longest ASCII token accepted, bytes.
const MAX_TOKEN_BYTES: usize = 256;

/// Reads ASCII tokens or binary scalars one at a time (any format, list properties allowed).
struct ValueReader<'a, R: BufRead> {
    r: &'a mut R,
    format: Format,
    token: Vec<u8>,
}

impl<R: BufRead> ValueReader<'_, R> {
    /// The next value of type `s`; `Ok(None)` at the end of the data.
    fn next(&mut self, s: Scalar) -> Result<Option<Result<f64, String>>, PlyError> {
        match self.format {
            Format::Ascii => {
                if !next_token(self.r, &mut self.token)? {
                    return Ok(None);
                }
                let text = String::from_utf8_lossy(&self.token);
                Ok(Some(text.parse::<f64>().map_err(|_| text.into_owned())))
            }
            Format::BinaryLe | Format::BinaryBe => {
                let mut b = [0u8; 8];
                let b = &mut b[..s.size()];
                match self.r.read_exact(b) {
                    Ok(()) => Ok(Some(Ok(s.decode(b, self.format == Format::BinaryBe)))),
                    Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => Ok(None),
                    Err(e) => Err(e.into()),
                }
            }
        }
    }

    /// Skips `n` values of type `s`; false at the end of the data.
    fn skip(&mut self, s: Scalar, n: u64) -> Result<bool, PlyError> {
        match self.format {
            Format::Ascii => {
                for _ in 0..n {
                    if !next_token(self.r, &mut self.token)? {
                        return Ok(false);
                    }
                }
                Ok(true)
            }
            Format::BinaryLe | Format::BinaryBe => {
                let want = n.saturating_mul(s.size() as u64);
                Ok(skip_bytes(self.r, want)? == want)
            }
        }
    }

    /// Reads one record; scalar values land in `values` at their property index.
    fn record(&mut self, e: &Element, record: u64, values: &mut [f64]) -> Result<bool, PlyError> {
        for (p, slot) in e.props.iter().zip(values.iter_mut()) {
            let (s, list_item) = match p.kind {
                PropKind::Scalar(s) => (s, None),
                PropKind::List { count, item } => (count, Some(item)),
            };
            let Some(v) = self.next(s)? else {
                return Ok(false);
            };
            let v = v.map_err(|token| PlyError::BadNumber {
                element: e.name.clone(),
                record,
                property: p.name.clone(),
                token,
            })?;
            match list_item {
                None => *slot = v,
                Some(item) => {
                    if !(v >= 0.0 && v.fract() == 0.0 && v <= u32::MAX as f64) {
                        return Err(PlyError::BadListCount {
                            element: e.name.clone(),
                            record,
                            property: p.name.clone(),
                            value: v,
                        });
                    }
                    if !self.skip(item, v as u64)? {
                        return Ok(false);
                    }
                }
            }
        }
        Ok(true)
    }
}

/// The next whitespace-separated token into `token`; false at the end of the data.
fn next_token<R: BufRead>(r: &mut R, token: &mut Vec<u8>) -> Result<bool, PlyError> {
    token.clear();
    loop {
        let buf = r.fill_buf()?;
        if buf.is_empty() {
            return Ok(!token.is_empty());
        }
        let mut i = 0;
        if token.is_empty() {
            i = buf
                .iter()
                .position(|b| !b.is_ascii_whitespace())
                .unwrap_or(buf.len());
            if i == buf.len() {
                r.consume(i);
                continue;
            }
        }
        // From `i` on, the token starts or goes on until the next whitespace.
        let rest = buf.get(i..).unwrap_or(&[]);
        let len = rest
            .iter()
            .position(|b| b.is_ascii_whitespace())
            .unwrap_or(rest.len());
        let room = MAX_TOKEN_BYTES.saturating_sub(token.len());
        token.extend_from_slice(rest.get(..len.min(room)).unwrap_or(&[]));
        let ended = len < rest.len();
        r.consume(i + len);
        if ended {
            return Ok(true);
        }
    }
}

/// Skips up to `n` bytes; returns how many were skipped.
fn skip_bytes<R: BufRead>(r: &mut R, n: u64) -> Result<u64, PlyError> {
    let mut left = n;
    while left > 0 {
        let buf = r.fill_buf()?;
        if buf.is_empty() {
            break;
        }
        let take = usize::try_from(left).unwrap_or(usize::MAX).min(buf.len());
        r.consume(take);
        left -= take as u64;
    }
    Ok(n - left)
}

pub(super) fn skip_element<R: BufRead>(
    r: &mut R,
    e: &Element,
    format: Format,
) -> Result<(), PlyError> {
    // Records without properties hold no data, whatever their claimed count (in ASCII, reading
    // 10^18 of them one by one would never end).
    if e.props.is_empty() {
        return Ok(());
    }
    if format != Format::Ascii {
        if let Some(size) = e.fixed_size() {
            let want = e.count.saturating_mul(size as u64);
            let got = skip_bytes(r, want)?;
            if got < want {
                let read = got / size as u64;
                return Err(PlyError::Truncated {
                    element: e.name.clone(),
                    read,
                    count: e.count,
                });
            }
            return Ok(());
        }
    }
    let mut values = vec![0.0; e.props.len()];
    let mut reader = ValueReader {
        r,
        format,
        token: Vec::new(),
    };
    for record in 0..e.count {
        if !reader.record(e, record, &mut values)? {
            return Err(PlyError::Truncated {
                element: e.name.clone(),
                read: record,
                count: e.count,
            });
        }
    }
    Ok(())
}

pub(super) fn read_vertices_general<R: BufRead>(
    r: &mut R,
    vertex: &Element,
    layout: &VertexLayout,
    format: Format,
    sink: &mut Sink,
) -> Result<(), PlyError> {
    let mut values = vec![0.0; vertex.props.len()];
    let mut reader = ValueReader {
        r,
        format,
        token: Vec::new(),
    };
    for record in 0..vertex.count {
        if !reader.record(vertex, record, &mut values)? {
            return Err(PlyError::Truncated {
                element: vertex.name.clone(),
                read: record,
                count: vertex.count,
            });
        }
        let value = |(i, _): (usize, Scalar)| values.get(i).copied().unwrap_or(0.0);
        let p = layout.xyz.map(value);
        let c = layout.rgb.map(|c| c.map(|k| k.1.to_color(value(k))));
        sink.push(p, c)?;
    }
    Ok(())
}
