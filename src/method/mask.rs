//! Binary island masks, one per frame.

pub mod instance;

/// A binary mask: `true` where the frame shows island.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mask {
    width: u32,
    height: u32,
    bits: Vec<bool>,
}

impl Mask {
    /// A mask from row-major pixel flags. Returns `None` when `bits` has not `width × height`
    /// entries.
    ///
    /// ```
    /// use atoll::method::mask::Mask;
    /// let m = Mask::new(2, 1, vec![false, true]).unwrap();
    /// assert!(m.get(1, 0) && !m.get(0, 0));
    /// ```
    pub fn new(width: u32, height: u32, bits: Vec<bool>) -> Option<Mask> {
        (bits.len() == width as usize * height as usize).then_some(Mask {
            width,
            height,
            bits,
        })
    }

    /// An all-false mask.
    pub fn empty(width: u32, height: u32) -> Mask {
        Mask {
            width,
            height,
            bits: vec![false; width as usize * height as usize],
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The flag at column `u`, row `v` (both must be inside the image).
    #[inline]
    pub fn get(&self, u: u32, v: u32) -> bool {
        self.bits[v as usize * self.width as usize + u as usize]
    }

    /// Sets the flag at column `u`, row `v`.
    #[inline]
    pub fn set(&mut self, u: u32, v: u32, value: bool) {
        self.bits[v as usize * self.width as usize + u as usize] = value;
    }

    /// Row-major flags.
    pub fn bits(&self) -> &[bool] {
        &self.bits
    }

    /// Fraction of pixels set.
    pub fn coverage(&self) -> f64 {
        if self.bits.is_empty() {
            return 0.0;
        }
        self.bits.iter().filter(|b| **b).count() as f64 / self.bits.len() as f64
    }
}
