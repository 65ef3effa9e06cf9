//! Island masks, one per frame, as segmenters write them: PNG or JPEG, binary, 0/1, instance ids
//! or soft (probabilities). A pixel's level is the largest of its colour channels (alpha is
//! ignored), and [`MaskThreshold`] makes it island: by default half the range (128 of 255),
//! unless no pixel reaches it, when every non-zero pixel is island (0/1 and instance masks).
//!
//! Any PNG colour type and bit depth is read (grey, grey + alpha, RGB, RGBA and palette at 1, 2,
//! 4, 8 or 16 bits; palettes and low depths are expanded by the decoder), and baseline or
//! progressive JPEG (through the `image` crate). Masks are written as 1-bit greyscale PNGs
//! (0 = background, 1 = island, shown white), which every PNG reader takes.

mod levels;

pub use levels::{island_flags, MaskThreshold};

use std::cmp::Ordering;
use std::fs::File;
use std::io::{BufRead, BufReader, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use png::{BitDepth, ColorType, Transformations};

use crate::io::{InputError, InputErrorKind};
use crate::mask::Mask;

/// Largest mask accepted, pixels (16384 × 8192); Google Earth Studio renders at most
/// 4096 × 2304.
pub const MAX_MASK_PIXELS: u64 = 1 << 27;
/// Pixels reserved before any row has been decoded, so a lying header allocates little.
const INITIAL_RESERVE_PIXELS: usize = 1 << 22;

/// Why a mask PNG could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum MaskError {
    /// The bytes are not a readable PNG.
    #[error("not a readable PNG: {0}")]
    Decode(#[from] png::DecodingError),
    /// The bytes start as a JPEG but are not a readable one.
    #[error("not a readable JPEG: {0}")]
    Jpeg(image::ImageError),
    /// The stream could not be read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// The image is too large to be a frame mask.
    #[error("image size {width}×{height} exceeds the {MAX_MASK_PIXELS}-pixel limit for masks")]
    TooLarge {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
    },
    /// The decoder produced a layout this reader does not handle (should not happen with
    /// expansion on).
    #[error("unsupported PNG layout {color:?} at {depth:?} after expansion")]
    Unsupported {
        /// Colour type.
        color: ColorType,
        /// Bit depth.
        depth: BitDepth,
    },
    /// The image data ends early.
    #[error("image data ends after {rows} of {height} rows; the file is truncated")]
    Truncated {
        /// Complete rows decoded.
        rows: usize,
        /// Rows the header claims.
        height: u32,
    },
    /// A mask of zero width or height cannot be a PNG.
    #[error("cannot write a {width}×{height} mask: PNG needs a positive width and height")]
    EmptyMask {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
    },
    /// A mask's size differs from the first mask's.
    #[error(
        "image size {width}×{height} differs from {first_width}×{first_height} of the first mask \
         ({first}); every mask must be one frame of the same render"
    )]
    SizeMismatch {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
        /// The first mask's width, pixels.
        first_width: u32,
        /// The first mask's height, pixels.
        first_height: u32,
        /// The first mask's file name.
        first: String,
    },
    /// The encoder failed (usually the writer's I/O error).
    #[error("cannot write PNG: {0}")]
    Encode(#[from] png::EncodingError),
}

/// Appends the `width` pixels of a packed 1-bit row (most significant bit first) to `bits`.
fn push_packed_row(row: &[u8], width: usize, bits: &mut Vec<bool>) {
    /// Each byte's eight pixels, the most significant bit first.
    const UNPACKED: [[bool; 8]; 256] = {
        let mut table = [[false; 8]; 256];
        let mut b = 0;
        while b < 256 {
            let mut k = 0;
            while k < 8 {
                table[b][k] = b & (0x80 >> k) != 0;
                k += 1;
            }
            b += 1;
        }
        table
    };
    let whole = width / 8;
    for &b in row.iter().take(whole) {
        bits.extend_from_slice(&UNPACKED[usize::from(b)]);
    }
    if let Some(&b) = row.get(whole) {
        bits.extend_from_slice(&UNPACKED[usize::from(b)][..width % 8]);
    }
}

/// Reads a mask PNG or JPEG (any colour type and bit depth; see the module docs) with the
/// default [`MaskThreshold`]. Pixel (u, v) is column u, row v from the top-left.
///
/// ```
/// use atoll::io::masks::{read_mask, write_mask};
/// use atoll::mask::Mask;
/// let mask = Mask::new(3, 2, vec![true, false, false, false, false, true]).unwrap();
/// let mut png = Vec::new();
/// write_mask(&mut png, &mask).unwrap();
/// assert_eq!(read_mask(std::io::Cursor::new(&png)).unwrap(), mask);
/// ```
pub fn read_mask<R: BufRead + Seek>(r: R) -> Result<Mask, MaskError> {
    read_mask_with(r, MaskThreshold::default())
}

/// [`read_mask`] with the threshold `t`.
///
/// ```
/// use atoll::io::masks::{read_mask_with, MaskThreshold};
/// // An 8-bit soft mask, 2 × 1: 0.3 and 0.8 of the range, written by any PNG encoder.
/// let mut png = Vec::new();
/// let mut e = png::Encoder::new(&mut png, 2, 1);
/// e.set_color(png::ColorType::Grayscale);
/// e.write_header().unwrap().write_image_data(&[77, 204]).unwrap();
/// let m = read_mask_with(std::io::Cursor::new(&png), MaskThreshold::Auto).unwrap();
/// assert_eq!(m.bits(), [false, true]);
/// let m = read_mask_with(std::io::Cursor::new(&png), MaskThreshold::Fraction(0.25)).unwrap();
/// assert_eq!(m.bits(), [true, true]);
/// ```
pub fn read_mask_with<R: BufRead + Seek>(mut r: R, t: MaskThreshold) -> Result<Mask, MaskError> {
    if levels::is_jpeg(&mut r)? {
        return levels::read_jpeg(r, t);
    }
    let mut decoder = png::Decoder::new(r);
    decoder.set_transformations(Transformations::EXPAND);
    decoder.set_ignore_text_chunk(true);
    // The size is checked from the IHDR chunk alone, before the decoder reads further.
    let (width, height, packed) = {
        let info = decoder.read_header_info()?;
        let packed = info.color_type == ColorType::Grayscale
            && info.bit_depth == BitDepth::One
            && !info.interlaced;
        (info.width, info.height, packed)
    };
    if u64::from(width) * u64::from(height) > MAX_MASK_PIXELS {
        return Err(MaskError::TooLarge { width, height });
    }
    // The masks' own format (1-bit grey, as written by `write_mask`) is read packed and
    // unpacked here, 8 pixels a byte, instead of the decoder expanding each pixel to a byte
    // first (a grey bit is set exactly where its expanded value is not 0).
    if packed {
        decoder.set_transformations(Transformations::IDENTITY);
    }
    let mut reader = decoder.read_info()?;
    let (w, h) = (width as usize, height as usize);
    let mut bits = Vec::with_capacity((w * h).min(INITIAL_RESERVE_PIXELS));
    if packed {
        while let Some(row) = reader.next_row()? {
            push_packed_row(row.data(), w, &mut bits);
        }
    } else {
        let mut levels = Vec::with_capacity((w * h).min(INITIAL_RESERVE_PIXELS));
        push_expanded_rows(&mut reader, width, height, &mut levels)?;
        bits = island_flags(&levels, t);
    }
    // A short stream is reported by the decoder; this guards the invariant all the same.
    let rows = bits.len() / w.max(1);
    Mask::new(width, height, bits).ok_or(MaskError::Truncated { rows, height })
}

/// Appends the levels of every row `reader` decodes, expanded by the decoder, to `levels`.
fn push_expanded_rows<R: BufRead + Seek>(
    reader: &mut png::Reader<R>,
    width: u32,
    height: u32,
    levels: &mut Vec<u16>,
) -> Result<(), MaskError> {
    let interlaced = reader.info().interlaced;
    let (color, depth) = reader.output_color_type();
    let (samples, colours) = match color {
        ColorType::Grayscale => (1, 1),
        ColorType::GrayscaleAlpha => (2, 1),
        ColorType::Rgb => (3, 3),
        ColorType::Rgba => (4, 3),
        ColorType::Indexed => return Err(MaskError::Unsupported { color, depth }),
    };
    let bytes = match depth {
        BitDepth::Eight => 1,
        BitDepth::Sixteen => 2,
        _ => return Err(MaskError::Unsupported { color, depth }),
    };
    let layout = (samples, colours, bytes);
    let (w, h) = (width as usize, height as usize);
    if interlaced {
        // Adam7 rows arrive pass by pass: decode the whole frame (bounded by the pixel limit).
        let size = reader
            .output_buffer_size()
            .ok_or(MaskError::TooLarge { width, height })?;
        let mut buf = vec![0u8; size];
        let info = reader.next_frame(&mut buf)?;
        for row in buf.chunks_exact(info.line_size.max(1)).take(h) {
            levels::push_levels(row, w, layout, levels);
        }
    } else {
        // Row by row: memory grows only with rows that really decode.
        while let Some(row) = reader.next_row()? {
            levels::push_levels(row.data(), w, layout, levels);
        }
    }
    Ok(())
}

/// Reads the mask PNG at `path`; errors name the path.
///
/// ```
/// use atoll::io::masks::read_mask_file;
/// let e = read_mask_file(std::path::Path::new("no/such/mask.png")).unwrap_err();
/// assert!(e.to_string().starts_with("no/such/mask.png: cannot read"));
/// ```
pub fn read_mask_file(path: &Path) -> Result<Mask, InputError> {
    read_mask_file_with(path, MaskThreshold::default())
}

/// [`read_mask_file`] with the threshold `t`.
pub fn read_mask_file_with(path: &Path, t: MaskThreshold) -> Result<Mask, InputError> {
    let file = File::open(path).map_err(|e| InputError::new(path, e))?;
    read_mask_with(BufReader::with_capacity(1 << 16, file), t).map_err(|e| InputError::new(path, e))
}

/// The width and height in pixels of the PNG or JPEG at `path`, from its header only (cheap).
///
/// ```
/// use atoll::io::masks::{read_mask_size_file, write_mask};
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("frame_0001.png");
/// write_mask(std::fs::File::create(&path).unwrap(), &atoll::mask::Mask::empty(1920, 1080))
///     .unwrap();
/// assert_eq!(read_mask_size_file(&path).unwrap(), (1920, 1080)); // pixels
/// ```
pub fn read_mask_size_file(path: &Path) -> Result<(u32, u32), InputError> {
    let file = File::open(path).map_err(|e| InputError::new(path, e))?;
    let mut r = BufReader::with_capacity(4096, file);
    if levels::is_jpeg(&mut r).map_err(|e| InputError::new(path, e))? {
        return levels::jpeg_size(r).map_err(|e| InputError::new(path, e));
    }
    let mut decoder = png::Decoder::new(r);
    let info = decoder
        .read_header_info()
        .map_err(|e| InputError::new(path, MaskError::from(e)))?;
    Ok((info.width, info.height))
}

/// Writes `mask` as a 1-bit greyscale PNG (island = 1, white). The same mask always gives the
/// same bytes.
///
/// ```
/// use atoll::io::masks::write_mask;
/// use atoll::mask::Mask;
/// let mut png = Vec::new();
/// write_mask(&mut png, &Mask::empty(640, 360)).unwrap();
/// assert!(png.starts_with(b"\x89PNG") && png.len() < 1000); // bytes
/// ```
pub fn write_mask<W: Write>(w: W, mask: &Mask) -> Result<(), MaskError> {
    let (width, height) = (mask.width(), mask.height());
    if width == 0 || height == 0 {
        return Err(MaskError::EmptyMask { width, height });
    }
    let mut encoder = png::Encoder::new(w, width, height);
    encoder.set_color(ColorType::Grayscale);
    encoder.set_depth(BitDepth::One);
    encoder.set_compression(png::Compression::Balanced);
    encoder.set_filter(png::Filter::NoFilter);
    let mut writer = encoder.write_header()?;
    let row_bytes = (width as usize).div_ceil(8);
    let mut data = vec![0u8; row_bytes * height as usize];
    for (row, out) in mask
        .bits()
        .chunks_exact(width as usize)
        .zip(data.chunks_exact_mut(row_bytes))
    {
        for (bits, byte) in row.chunks(8).zip(out.iter_mut()) {
            *byte = bits
                .iter()
                .enumerate()
                .fold(0u8, |b, (i, &on)| b | (u8::from(on) << (7 - i)));
        }
    }
    writer.write_image_data(&data)?;
    writer.finish()?;
    Ok(())
}

/// Natural order of two file names: digit runs compare by value (`frame_2` < `frame_10`),
/// the rest byte by byte; names equal by value fall back to plain order. Frames
/// ([`super::frames`]) and masks are listed in this one order, so that they pair up.
pub(crate) fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut x, mut y) = (a.as_bytes(), b.as_bytes());
    loop {
        match (x.first(), y.first()) {
            (None, None) => return a.cmp(b),
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(c), Some(d)) if c.is_ascii_digit() && d.is_ascii_digit() => {
                let run = |s: &[u8]| s.iter().take_while(|c| c.is_ascii_digit()).count();
                let (rx, ry) = (run(x), run(y));
                let (dx, dy) = (x.split_at(rx), y.split_at(ry));
                let strip = |s: &[u8]| {
                    let zeros = s.iter().take_while(|&&c| c == b'0').count();
                    s.split_at(zeros).1.to_vec()
                };
                let (nx, ny) = (strip(dx.0), strip(dy.0));
                let by_value = nx.len().cmp(&ny.len()).then_with(|| nx.cmp(&ny));
                if by_value != Ordering::Equal {
                    return by_value;
                }
                (x, y) = (dx.1, dy.1);
            }
            (Some(c), Some(d)) => {
                if c != d {
                    return c.cmp(d);
                }
                (x, y) = (&x[1..], &y[1..]);
            }
        }
    }
}

/// Mask files read one at a time, on demand, in the given order: the measurement's
/// [`MaskSource`](crate::measure::MaskSource) for a folder of PNGs. Every mask must have the
/// size of the first one; a mask of another size is an error naming it.
///
/// ```no_run
/// use atoll::io::masks::MaskFiles;
/// use atoll::measure::MaskSource;
/// let masks = MaskFiles::from_dir(std::path::Path::new("scene/masks")).unwrap();
/// let first = masks.mask(0).unwrap(); // decoded only now
/// # let _ = first;
/// ```
#[derive(Debug, Clone)]
pub struct MaskFiles {
    paths: Vec<PathBuf>,
    threshold: MaskThreshold,
    /// The first mask's size, from its header, read once (`None` when it has none).
    first_size: OnceLock<Option<(u32, u32)>>,
}

impl MaskFiles {
    /// The masks at `paths`, frame `i` at `paths[i]`.
    pub fn new(paths: Vec<PathBuf>) -> MaskFiles {
        MaskFiles {
            paths,
            threshold: MaskThreshold::default(),
            first_size: OnceLock::new(),
        }
    }

    /// The same files read with the threshold `t`.
    pub fn with_threshold(self, t: MaskThreshold) -> MaskFiles {
        MaskFiles {
            threshold: t,
            ..self
        }
    }

    /// Reads mask `index`, checking its size against the first mask's.
    fn read_checked(&self, path: &Path) -> Result<Mask, InputError> {
        let mask = read_mask_file_with(path, self.threshold)?;
        let first = self.paths.first().map(PathBuf::as_path);
        let first_size = *self
            .first_size
            .get_or_init(|| first.and_then(|p| read_mask_size_file(p).ok()));
        match (first, first_size) {
            (Some(first), Some((w, h))) if (mask.width(), mask.height()) != (w, h) => {
                Err(InputError::new(
                    path,
                    MaskError::SizeMismatch {
                        width: mask.width(),
                        height: mask.height(),
                        first_width: w,
                        first_height: h,
                        first: first
                            .file_name()
                            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
                    },
                ))
            }
            _ => Ok(mask),
        }
    }

    /// The mask PNGs of a folder in natural name order ([`list_masks`]).
    pub fn from_dir(dir: &Path) -> Result<MaskFiles, InputError> {
        Ok(MaskFiles::new(list_masks(dir)?))
    }

    /// The files, in frame order.
    pub fn paths(&self) -> &[PathBuf] {
        &self.paths
    }
}

impl crate::measure::MaskSource for MaskFiles {
    fn len(&self) -> usize {
        self.paths.len()
    }

    fn mask(&self, index: usize) -> Result<Mask, Box<dyn std::error::Error + Send + Sync>> {
        let path = self
            .paths
            .get(index)
            .ok_or_else(|| format!("no mask for frame {index}"))?;
        Ok(self.read_checked(path)?)
    }
}

/// The `*.png`, `*.jpg` and `*.jpeg` files (extension in any case) of `dir`, in natural name
/// order, so that `frame_2.png` comes before `frame_10.png` (zero-padded names keep their
/// order). Fails when the folder cannot be read or holds no mask image.
///
/// ```
/// use atoll::io::masks::{list_masks, write_mask};
/// let dir = tempfile::tempdir().unwrap();
/// for name in ["f10.png", "f2.PNG", "notes.txt"] {
///     std::fs::write(dir.path().join(name), b"").unwrap();
/// }
/// let names: Vec<_> = list_masks(dir.path()).unwrap().iter()
///     .map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
/// assert_eq!(names, ["f2.PNG", "f10.png"]);
/// ```
pub fn list_masks(dir: &Path) -> Result<Vec<PathBuf>, InputError> {
    if !dir.is_dir() {
        return Err(InputError::new(dir, InputErrorKind::NotAFolder));
    }
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| InputError::new(dir, e))? {
        let path = entry.map_err(|e| InputError::new(dir, e))?.path();
        let is_png = path.extension().is_some_and(|e| {
            ["png", "jpg", "jpeg"]
                .iter()
                .any(|k| e.eq_ignore_ascii_case(k))
        });
        if is_png && path.is_file() {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            found.push((name.unwrap_or_default(), path));
        }
    }
    if found.is_empty() {
        return Err(InputError::new(dir, InputErrorKind::NoMasks));
    }
    found.sort_by(|a, b| natural_cmp(&a.0, &b.0));
    Ok(found.into_iter().map(|(_, p)| p).collect())
}

#[cfg(test)]
mod tests;
