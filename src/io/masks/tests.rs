use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::Cursor;

fn random_mask(w: u32, h: u32, seed: u64) -> Mask {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Mask::new(w, h, (0..w * h).map(|_| rng.gen_bool(0.3)).collect()).unwrap()
}

/// A PNG of `w` × `h` from raw image data in the given layout.
fn encode(w: u32, h: u32, color: ColorType, depth: BitDepth, data: &[u8]) -> Vec<u8> {
    encode_with(w, h, color, depth, data, |_| {})
}

fn encode_with(
    w: u32,
    h: u32,
    color: ColorType,
    depth: BitDepth,
    data: &[u8],
    setup: impl FnOnce(&mut png::Encoder<&mut Vec<u8>>),
) -> Vec<u8> {
    let mut out = Vec::new();
    let mut e = png::Encoder::new(&mut out, w, h);
    e.set_color(color);
    e.set_depth(depth);
    setup(&mut e);
    let mut writer = e.write_header().unwrap();
    writer.write_image_data(data).unwrap();
    writer.finish().unwrap();
    out
}

#[test]
fn round_trip_odd_sizes_deterministic() {
    for (w, h, seed) in [(1, 1, 1), (13, 7, 2), (8, 3, 3), (641, 9, 4)] {
        let m = random_mask(w, h, seed);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        write_mask(&mut a, &m).unwrap();
        write_mask(&mut b, &m).unwrap();
        assert_eq!(a, b);
        assert_eq!(read_mask(Cursor::new(&a[..])).unwrap(), m, "{w}x{h}");
    }
    assert!(matches!(
        write_mask(Vec::new(), &Mask::empty(0, 5)),
        Err(MaskError::EmptyMask { .. })
    ));
}

/// The pixels of a 1-bit grey PNG as the decoder expands them (each a byte, 0 or 255).
fn expanded_by_the_decoder(png: &[u8]) -> Vec<bool> {
    let mut d = png::Decoder::new(Cursor::new(png));
    d.set_transformations(Transformations::EXPAND);
    let mut r = d.read_info().unwrap();
    let mut buf = vec![0u8; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    let (w, h) = (info.width as usize, info.height as usize);
    let pixel = info.line_size / w;
    buf.chunks_exact(info.line_size)
        .take(h)
        .flat_map(|row| row.chunks_exact(pixel).take(w).map(|p| p[0] != 0))
        .collect()
}

#[test]
fn packed_one_bit_rows_match_the_decoders_expansion() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for w in (1..=26).chain([63, 64, 65, 1921]) {
        let h = 1 + w % 5;
        let stride = (w as usize).div_ceil(8);
        // Random bytes, padding bits included (a reader must ignore them).
        let data: Vec<u8> = (0..stride * h as usize).map(|_| rng.gen()).collect();
        // With a transparent grey value too: alpha never decides (the module docs).
        for trns in [false, true] {
            let png = encode_with(w, h, ColorType::Grayscale, BitDepth::One, &data, |e| {
                if trns {
                    e.set_trns(vec![0, 1]);
                }
            });
            let got = read_mask(Cursor::new(&png[..])).unwrap();
            assert_eq!(
                got.bits(),
                expanded_by_the_decoder(&png),
                "{w}x{h}, tRNS {trns}"
            );
        }
    }
}

#[test]
fn every_layout_reads_as_non_zero_colour() {
    fn nonzero(c: Cursor<&[u8]>) -> Result<Mask, MaskError> {
        read_mask_with(c, MaskThreshold::NonZero)
    }
    // Pixels: 0 = background, then three island pixels in various guises.
    let want = vec![false, true, true, true];
    let gray16 = encode(
        4,
        1,
        ColorType::Grayscale,
        BitDepth::Sixteen,
        &[0, 0, 0, 1, 1, 0, 255, 255],
    );
    assert_eq!(nonzero(Cursor::new(&gray16[..])).unwrap().bits(), want);
    // 1, 2 and 4 bit grey: 4 pixels packed in one byte or fewer.
    let g1 = encode(4, 1, ColorType::Grayscale, BitDepth::One, &[0b0111_0000]);
    let g2 = encode(4, 1, ColorType::Grayscale, BitDepth::Two, &[0b0001_1011]);
    let g4 = encode(4, 1, ColorType::Grayscale, BitDepth::Four, &[0x01, 0xf3]);
    for png in [g1, g2, g4] {
        assert_eq!(nonzero(Cursor::new(&png[..])).unwrap().bits(), want);
    }
    // Grey + alpha: alpha alone does not make island.
    let ga = encode(
        4,
        1,
        ColorType::GrayscaleAlpha,
        BitDepth::Eight,
        &[0, 255, 1, 0, 9, 9, 255, 255],
    );
    assert_eq!(nonzero(Cursor::new(&ga[..])).unwrap().bits(), want);
    // RGB with only blue set; RGBA16 with only the low byte of green set.
    let rgb = encode(
        4,
        1,
        ColorType::Rgb,
        BitDepth::Eight,
        &[0, 0, 0, 0, 0, 1, 5, 0, 0, 1, 1, 1],
    );
    assert_eq!(nonzero(Cursor::new(&rgb[..])).unwrap().bits(), want);
    let mut rgba16 = vec![0u8; 32];
    rgba16[6] = 255; // pixel 0: alpha only
    rgba16[8 + 3] = 1; // pixel 1: green low byte
    rgba16[16] = 128; // pixel 2: red high byte
    rgba16[24 + 5] = 7; // pixel 3: blue low byte
    let png = encode(4, 1, ColorType::Rgba, BitDepth::Sixteen, &rgba16);
    assert_eq!(nonzero(Cursor::new(&png[..])).unwrap().bits(), want);
    // Palette: entry 0 black, 1 white, 2 dark blue; 2-bit indices; a tRNS chunk too.
    let palette = encode_with(
        4,
        1,
        ColorType::Indexed,
        BitDepth::Two,
        &[0b0001_1001],
        |e| {
            e.set_palette(vec![0, 0, 0, 255, 255, 255, 0, 0, 40]);
            e.set_trns(vec![0, 255, 255]);
        },
    );
    assert_eq!(nonzero(Cursor::new(&palette[..])).unwrap().bits(), want);
}

#[test]
fn the_default_threshold_reads_soft_and_label_masks() {
    // Soft 8-bit: 0.1, 0.49, 0.51, 1.0 of the range; half the range is island.
    let soft = encode(
        4,
        1,
        ColorType::Grayscale,
        BitDepth::Eight,
        &[26, 125, 131, 255],
    );
    let want = [false, false, true, true];
    assert_eq!(read_mask(Cursor::new(&soft[..])).unwrap().bits(), want);
    // 0/1 and instance ids (1, 2, 3) stay island wherever non-zero.
    let ids = encode(4, 1, ColorType::Grayscale, BitDepth::Eight, &[0, 1, 2, 3]);
    let want = [false, true, true, true];
    assert_eq!(read_mask(Cursor::new(&ids[..])).unwrap().bits(), want);
    // 16-bit probabilities: the same half.
    let p16 = encode(
        2,
        1,
        ColorType::Grayscale,
        BitDepth::Sixteen,
        &[0x7f, 0x00, 0x81, 0x00],
    );
    assert_eq!(
        read_mask(Cursor::new(&p16[..])).unwrap().bits(),
        [false, true]
    );
    // A threshold of a fifth takes the 0.49 pixel too.
    let fifth = read_mask_with(Cursor::new(&soft[..]), MaskThreshold::Fraction(0.2)).unwrap();
    assert_eq!(fifth.bits(), [false, true, true, true]);
}

#[test]
fn jpeg_masks_are_read_at_half_the_range() {
    // A JPEG written by the image crate: a bright square on black, with JPEG's ringing.
    let (w, h) = (64u32, 48u32);
    let img = image::GrayImage::from_fn(w, h, |x, y| {
        image::Luma([if (16..48).contains(&x) && (12..36).contains(&y) {
            250
        } else {
            5
        }])
    });
    let mut jpg = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpg, 80)
        .encode_image(&img)
        .unwrap();
    let m = read_mask(Cursor::new(&jpg[..])).unwrap();
    assert_eq!((m.width(), m.height()), (w, h));
    let island = m.bits().iter().filter(|b| **b).count();
    assert!((island as i64 - 32 * 24).abs() <= 40, "{island}");
    assert!(m.get(32, 24) && !m.get(2, 2));
    // A damaged JPEG is an error, not a panic.
    assert!(read_mask(Cursor::new(&jpg[..jpg.len() / 3])).is_err());
}

#[test]
fn corrupt_and_truncated_pngs_are_errors() {
    let m = random_mask(200, 100, 8);
    let mut good = Vec::new();
    write_mask(&mut good, &m).unwrap();
    let mut flipped = good.clone();
    let n = flipped.len();
    flipped[n / 2] ^= 0x55;
    assert!(read_mask(Cursor::new(&flipped[..])).is_err());
    assert!(read_mask(Cursor::new(&good[..n - 20])).is_err());
    assert!(read_mask(Cursor::new(&good[..30])).is_err());
    assert!(read_mask(Cursor::new(&b"GIF89a not a png"[..])).is_err());
    assert!(read_mask(Cursor::new(&[][..])).is_err());
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..500 {
        let mut bytes = good.clone();
        for _ in 0..rng.gen_range(1..5) {
            let i = rng.gen_range(0..bytes.len());
            bytes[i] = rng.gen();
        }
        bytes.truncate(rng.gen_range(8..=bytes.len()));
        let _ = read_mask(Cursor::new(&bytes[..]));
    }
}

#[test]
fn lying_header_fails_without_allocating_it() {
    // A valid 1×1 PNG whose IHDR is rewritten to claim 10000×10000 (with a fixed CRC).
    let mut png = encode(1, 1, ColorType::Grayscale, BitDepth::Eight, &[255]);
    png[16..20].copy_from_slice(&10_000u32.to_be_bytes());
    png[20..24].copy_from_slice(&10_000u32.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    assert!(read_mask(Cursor::new(&png[..])).is_err());
    png[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    png[20..24].copy_from_slice(&100_000u32.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    assert!(matches!(
        read_mask(Cursor::new(&png[..])),
        Err(MaskError::TooLarge { .. })
    ));
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn natural_order() {
    let mut names = vec![
        "f10.png",
        "f2.png",
        "f1.png",
        "a.png",
        "f02.png",
        "f_1_b.png",
        "f_1_a.png",
    ];
    names.sort_by(|a, b| natural_cmp(a, b));
    assert_eq!(
        names,
        [
            "a.png",
            "f1.png",
            "f02.png",
            "f2.png",
            "f10.png",
            "f_1_a.png",
            "f_1_b.png"
        ]
    );
    // Zero-padded names sort as plain strings do.
    let mut padded: Vec<String> = (0..200)
        .rev()
        .map(|i| format!("frame_{i:04}.png"))
        .collect();
    let mut plain = padded.clone();
    plain.sort();
    padded.sort_by(|a, b| natural_cmp(a, b));
    assert_eq!(padded, plain);
    assert_eq!(
        natural_cmp("x99999999999999999999999", "x100000000000000000000000"),
        Ordering::Less
    );
}

#[test]
fn folder_listing_and_files() {
    let dir = tempfile::tempdir().unwrap();
    let e = list_masks(dir.path()).unwrap_err();
    assert!(matches!(e.kind, InputErrorKind::NoMasks), "{e}");
    assert!(matches!(
        list_masks(&dir.path().join("nope")).unwrap_err().kind,
        InputErrorKind::NotAFolder
    ));
    let masks: Vec<Mask> = (0..12).map(|i| random_mask(64, 36, i)).collect();
    for (i, m) in masks.iter().enumerate() {
        let path = dir.path().join(format!("frame_{}.png", i + 1));
        write_mask(File::create(path).unwrap(), m).unwrap();
    }
    std::fs::create_dir(dir.path().join("sub.png")).unwrap();
    std::fs::write(dir.path().join("frame.json"), "{}").unwrap();
    let paths = list_masks(dir.path()).unwrap();
    assert_eq!(paths.len(), 12);
    for (path, m) in paths.iter().zip(&masks) {
        assert_eq!(&read_mask_file(path).unwrap(), m);
        assert_eq!(read_mask_size_file(path).unwrap(), (64, 36));
    }
    std::fs::write(dir.path().join("bad.png"), b"\x89PNG\r\n\x1a\n garbage").unwrap();
    let e = read_mask_file(&dir.path().join("bad.png")).unwrap_err();
    assert!(
        e.to_string()
            .contains("bad.png: invalid mask PNG: not a readable PNG"),
        "{e}"
    );
    assert!(read_mask_size_file(&dir.path().join("bad.png")).is_err());
}

#[test]
fn a_mask_of_another_size_than_the_first_is_an_error_naming_it() {
    use crate::method::measure::MaskSource;
    let dir = tempfile::tempdir().unwrap();
    for (name, (w, h)) in [("f1.png", (8, 4)), ("f2.png", (8, 4)), ("f3.png", (4, 8))] {
        let file = File::create(dir.path().join(name)).unwrap();
        write_mask(file, &random_mask(w, h, 1)).unwrap();
    }
    let masks = MaskFiles::from_dir(dir.path()).unwrap();
    assert_eq!(masks.mask(1).unwrap().width(), 8);
    let e = masks.mask(2).unwrap_err().to_string();
    assert!(
        e.contains("f3.png: invalid mask PNG: image size 4×8 differs"),
        "{e}"
    );
    assert!(e.contains("8×4 of the first mask (f1.png)"), "{e}");
    assert!(masks.mask(0).is_ok());
}

/// Read and write times of 150 full-HD masks. Prints only; run with
/// `cargo test --release --lib mask_throughput -- --ignored --nocapture`.
#[test]
#[ignore]
fn mask_throughput() {
    let dir = tempfile::tempdir().unwrap();
    // A blobby island: a disc with a noisy rim.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (w, h) = (1920u32, 1080u32);
    let bits = (0..w * h)
        .map(|i| {
            let (u, v) = (f64::from(i % w) - 960.0, f64::from(i / w) - 540.0);
            u.hypot(v) < 400.0 + rng.gen_range(-3.0..3.0)
        })
        .collect();
    let mask = Mask::new(w, h, bits).unwrap();
    let t = std::time::Instant::now();
    let mut size = 0;
    for i in 0..150 {
        let path = dir.path().join(format!("frame_{i:04}.png"));
        write_mask(std::io::BufWriter::new(File::create(&path).unwrap()), &mask).unwrap();
        size += std::fs::metadata(&path).unwrap().len();
    }
    let write_s = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    for path in list_masks(dir.path()).unwrap() {
        assert_eq!(read_mask_file(&path).unwrap().width(), w);
    }
    let read_s = t.elapsed().as_secs_f64();
    println!(
        "150 masks 1920x1080, {} KB each: write {:.1} ms/mask, read {:.1} ms/mask",
        size / 150 / 1024,
        write_s * 1e3 / 150.0,
        read_s * 1e3 / 150.0
    );
}
