//! Island masks, one per frame, as segmenters write them: PNG or JPEG, binary, 0/1, instance ids
//! or soft (probabilities). A pixel's level is the largest of its colour channels (alpha is
//! ignored), and [`MaskThreshold`] makes it island: by default half the range (128 of 255),
//! unless no pixel reaches it, when every non-zero pixel is island (0/1 and instance masks).
//!
//! Any PNG colour type and bit depth is read (grey, grey + alpha, RGB, RGBA and palette at 1, 2,
//! 4, 8 or 16 bits; palettes and low depths are expanded by the decoder), and baseline or
//! progressive JPEG (through the `image` crate). Masks are written as 1-bit greyscale PNGs
//! (0 = background, 1 = island, shown white), which every PNG reader takes.

pub mod coco;
mod levels;

pub use levels::{island_flags, MaskThreshold};

use std::cmp::Ordering;
use std::fs::File;
use std::io::{BufRead, BufReader, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use png::{BitDepth, ColorType, Transformations};

use crate::io::{InputError, InputErrorKind};
use crate::method::mask::Mask;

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
    /// Instance ids cannot survive JPEG's lossy compression.
    #[error("a JPEG cannot hold instance ids (its compression blurs them); write PNG")]
    InstanceJpeg,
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
/// use atoll::method::mask::Mask;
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
/// write_mask(std::fs::File::create(&path).unwrap(), &atoll::method::mask::Mask::empty(1920, 1080))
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
/// use atoll::method::mask::Mask;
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
/// [`MaskSource`](crate::method::measure::MaskSource) for a folder of PNGs. Every mask must have the
/// size of the first one; a mask of another size is an error naming it.
///
/// ```no_run
/// use atoll::io::masks::MaskFiles;
/// use atoll::method::measure::MaskSource;
/// let masks = MaskFiles::from_dir(std::path::Path::new("scene/masks")).unwrap();
/// let first = masks.mask(0).unwrap(); // decoded only now
/// # let _ = first;
/// ```
#[derive(Debug, Clone)]
pub struct MaskFiles {
    paths: Vec<PathBuf>,
    threshold: MaskThreshold,
    /// How the files hold the masks.
    layout: Layout,
    /// The prompt each frame's instance was last picked at (`MaskSource::mask_at`), so that
    /// a later `MaskSource::mask` (the shore's views, the frame check) picks the same one.
    prompts: std::sync::Arc<std::sync::Mutex<std::collections::HashMap<usize, [f64; 2]>>>,
    /// The first mask's size, from its header, read once (`None` when it has none).
    first_size: OnceLock<Option<(u32, u32)>>,
}

/// How a folder's files hold the frames' masks.
#[derive(Debug, Clone)]
enum Layout {
    /// One image per frame, island where the threshold says.
    Images,
    /// One instance-id image per frame: the island is the instance at the prompt.
    InstanceIds,
    /// One COCO run-length JSON per frame: the island is the instance at the prompt.
    CocoPerFrame,
    /// One COCO JSON for every frame: each frame's RLE objects.
    CocoAll(std::sync::Arc<Vec<Vec<serde_json::Value>>>),
}

/// What a mask folder holds, as [`MaskFiles::kind`] names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MaskKind {
    /// One image per frame (PNG or JPEG; binary, 0/1 or soft).
    Images,
    /// One instance-id image per frame.
    InstanceIds,
    /// COCO run-length JSON, one file per frame.
    CocoPerFrame,
    /// COCO run-length JSON, one file for all frames.
    CocoAll,
}

impl MaskFiles {
    /// The masks at `paths`, frame `i` at `paths[i]`.
    pub fn new(paths: Vec<PathBuf>) -> MaskFiles {
        MaskFiles {
            paths,
            threshold: MaskThreshold::default(),
            layout: Layout::Images,
            prompts: Default::default(),
            first_size: OnceLock::new(),
        }
    }

    /// The same image files read as instance-id images (each distinct non-zero value one
    /// instance; the island is the instance at the orbit's point of interest). COCO files are
    /// instance masks already.
    pub fn as_instances(self) -> MaskFiles {
        let layout = match self.layout {
            Layout::Images => Layout::InstanceIds,
            other => other,
        };
        MaskFiles { layout, ..self }
    }

    /// What the files hold.
    pub fn kind(&self) -> MaskKind {
        match self.layout {
            Layout::Images => MaskKind::Images,
            Layout::InstanceIds => MaskKind::InstanceIds,
            Layout::CocoPerFrame => MaskKind::CocoPerFrame,
            Layout::CocoAll(_) => MaskKind::CocoAll,
        }
    }

    /// The size of the first frame's mask, pixels (from an image's header, or a COCO file's
    /// first RLE); `None` when it cannot be read (reading the mask then names the problem).
    pub fn first_size(&self) -> Option<(u32, u32)> {
        match &self.layout {
            Layout::Images | Layout::InstanceIds => {
                self.paths.first().and_then(|p| read_mask_size_file(p).ok())
            }
            Layout::CocoPerFrame => {
                let file = File::open(self.paths.first()?).ok()?;
                let first = coco::read_coco_frame(BufReader::new(file)).ok()?;
                first.first().map(|m| (m.width(), m.height()))
            }
            Layout::CocoAll(frames) => {
                let rle = frames.iter().flatten().next()?;
                coco::rle_mask(rle, 0).ok().map(|m| (m.width(), m.height()))
            }
        }
    }

    /// The instances of frame `index` (COCO or instance-id layouts).
    fn instances(&self, index: usize) -> Result<Vec<Mask>, InputError> {
        let path = self
            .paths
            .get(index.min(self.paths.len().saturating_sub(1)));
        let path = path.map_or_else(PathBuf::new, PathBuf::clone);
        let err = |e: coco::CocoError| InputError::new(&path, e);
        match &self.layout {
            Layout::CocoAll(frames) => {
                let rles = frames.get(index).map_or(&[][..], Vec::as_slice);
                coco::decode_frame(rles).map_err(|e| {
                    InputError::new(&path, coco::CocoError::Shape(format!("frame {index}: {e}")))
                })
            }
            Layout::CocoPerFrame => {
                let file = File::open(&path).map_err(|e| InputError::new(&path, e))?;
                coco::read_coco_frame(BufReader::new(file)).map_err(err)
            }
            _ => {
                let (w, h, ids) = read_levels_file(&path)?;
                Ok(crate::method::mask::instance::split_ids(&ids, w, h))
            }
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

    /// The masks of a folder: its images in natural name order ([`list_masks`]); in a folder
    /// with no image, its COCO run-length JSON files (one for all frames, or one per frame).
    pub fn from_dir(dir: &Path) -> Result<MaskFiles, InputError> {
        let images = match list_masks(dir) {
            Ok(paths) => return Ok(MaskFiles::new(paths)),
            Err(e) if matches!(e.kind, InputErrorKind::NoMasks) => e,
            Err(e) => return Err(e),
        };
        let jsons = list_files(dir, &["json"])?;
        let jsons: Vec<PathBuf> = jsons
            .into_iter()
            .filter(|p| p.file_name().is_some_and(|n| n != "inference.json"))
            .collect();
        if jsons.is_empty() {
            return Err(images);
        }
        let mut files = MaskFiles::new(jsons);
        if let [only] = files.paths.as_slice() {
            let file = File::open(only).map_err(|e| InputError::new(only, e))?;
            let frames = coco::read_coco_frames(BufReader::new(file))
                .map_err(|e| InputError::new(only, e))?;
            if let Some(frames) = frames {
                files.layout = Layout::CocoAll(std::sync::Arc::new(frames));
                return Ok(files);
            }
        }
        files.layout = Layout::CocoPerFrame;
        Ok(files)
    }

    /// The files, in frame order.
    pub fn paths(&self) -> &[PathBuf] {
        &self.paths
    }
}

impl crate::method::measure::MaskSource for MaskFiles {
    fn len(&self) -> usize {
        match &self.layout {
            Layout::CocoAll(frames) => frames.len(),
            _ => self.paths.len(),
        }
    }

    fn mask(&self, index: usize) -> Result<Mask, Box<dyn std::error::Error + Send + Sync>> {
        let remembered = self
            .prompts
            .lock()
            .ok()
            .and_then(|p| p.get(&index).copied());
        self.mask_at(index, remembered)
    }

    fn mask_at(
        &self,
        index: usize,
        prompt: Option<[f64; 2]>,
    ) -> Result<Mask, Box<dyn std::error::Error + Send + Sync>> {
        if index >= self.len() {
            return Err(format!("no mask for frame {index}").into());
        }
        if let Layout::Images = self.layout {
            return Ok(self.read_checked(&self.paths[index])?);
        }
        if let (Some(p), Ok(mut prompts)) = (prompt, self.prompts.lock()) {
            prompts.insert(index, p);
        }
        let instances = self.instances(index)?;
        let size = self.first_size();
        match crate::method::mask::instance::island_instance(&instances, prompt) {
            Some(i) => Ok(instances
                .into_iter()
                .nth(i)
                .unwrap_or_else(|| Mask::empty(0, 0))),
            // No instance where the orbit looks: a frame where the segmenter found no island.
            None => {
                let (w, h) = instances
                    .first()
                    .map(|m| (m.width(), m.height()))
                    .or(size)
                    .unwrap_or((1, 1));
                Ok(Mask::empty(w, h))
            }
        }
    }
}

/// The levels of every pixel of an image mask (16-bit scale; instance ids keep their distinct
/// values), with its width and height.
fn read_levels_file(path: &Path) -> Result<(u32, u32, Vec<u16>), InputError> {
    let err = |e: MaskError| InputError::new(path, e);
    let file = File::open(path).map_err(|e| InputError::new(path, e))?;
    let mut r = BufReader::with_capacity(1 << 16, file);
    if levels::is_jpeg(&mut r).map_err(|e| err(e.into()))? {
        return Err(err(MaskError::InstanceJpeg));
    }
    let mut decoder = png::Decoder::new(r);
    decoder.set_transformations(Transformations::EXPAND);
    decoder.set_ignore_text_chunk(true);
    let (width, height) = {
        let info = decoder.read_header_info().map_err(|e| err(e.into()))?;
        (info.width, info.height)
    };
    if u64::from(width) * u64::from(height) > MAX_MASK_PIXELS {
        return Err(err(MaskError::TooLarge { width, height }));
    }
    let mut reader = decoder.read_info().map_err(|e| err(e.into()))?;
    let mut ids =
        Vec::with_capacity((width as usize * height as usize).min(INITIAL_RESERVE_PIXELS));
    push_expanded_rows(&mut reader, width, height, &mut ids).map_err(err)?;
    if ids.len() != width as usize * height as usize {
        let rows = ids.len() / (width as usize).max(1);
        return Err(err(MaskError::Truncated { rows, height }));
    }
    Ok((width, height, ids))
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
    let found = list_files(dir, &["png", "jpg", "jpeg"])?;
    if found.is_empty() {
        return Err(InputError::new(dir, InputErrorKind::NoMasks));
    }
    Ok(found)
}

/// The files of `dir` with one of `extensions` (any case), in natural name order.
fn list_files(dir: &Path, extensions: &[&str]) -> Result<Vec<PathBuf>, InputError> {
    if !dir.is_dir() {
        return Err(InputError::new(dir, InputErrorKind::NotAFolder));
    }
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| InputError::new(dir, e))? {
        let path = entry.map_err(|e| InputError::new(dir, e))?.path();
        let wanted = path
            .extension()
            .is_some_and(|e| extensions.iter().any(|k| e.eq_ignore_ascii_case(k)));
        if wanted && path.is_file() {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            found.push((name.unwrap_or_default(), path));
        }
    }
    found.sort_by(|a, b| natural_cmp(&a.0, &b.0));
    Ok(found.into_iter().map(|(_, p)| p).collect())
}

#[cfg(test)]
mod tests;
