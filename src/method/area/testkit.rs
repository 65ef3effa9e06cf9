//! Test islands of known area and Poisson point samples on them (tests only).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};
use std::f64::consts::PI;

/// A planar shape with its exact area and a bounding box.
pub struct Island {
    pub name: &'static str,
    pub area_m2: f64,
    /// `[min x, min y, max x, max y]`, metres.
    pub bbox: [f64; 4],
    inside: Box<dyn Fn(f64, f64) -> bool + Sync>,
}

impl Island {
    pub fn contains(&self, x: f64, y: f64) -> bool {
        (self.inside)(x, y)
    }
}

/// A disc of the given area centred at (1000, -500).
pub fn disc(area_m2: f64) -> Island {
    let r = (area_m2 / PI).sqrt();
    let (cx, cy) = (1000.0, -500.0);
    Island {
        name: "disc",
        area_m2,
        bbox: [cx - r, cy - r, cx + r, cy + r],
        inside: Box::new(move |x, y| (x - cx).powi(2) + (y - cy).powi(2) <= r * r),
    }
}

/// A 240 m square minus one 120 m quadrant (an L) with a 25 m-radius round lagoon in the solid
/// corner: 43,200 − 625 π m².
pub fn l_with_hole() -> Island {
    let (side, notch, hole_r, hole) = (240.0, 120.0, 25.0, [60.0, 60.0]);
    Island {
        name: "L with hole",
        area_m2: side * side - notch * notch - PI * hole_r * hole_r,
        bbox: [0.0, 0.0, side, side],
        inside: Box::new(move |x, y| {
            let in_square = (0.0..=side).contains(&x) && (0.0..=side).contains(&y);
            let in_notch = x > side - notch && y > side - notch;
            let in_hole = (x - hole[0]).powi(2) + (y - hole[1]).powi(2) < hole_r * hole_r;
            in_square && !in_notch && !in_hole
        }),
    }
}

/// A disc of radius 130 m with a 15 m wide pier from its centre to 300 m east.
pub fn disc_with_pier() -> Island {
    let (r, half_w, length): (f64, f64, f64) = (130.0, 7.5, 300.0);
    // Pier area outside the disc: the strip minus the disc's chord segment over |y| <= half_w.
    let chord = half_w * (r * r - half_w * half_w).sqrt() + r * r * (half_w / r).asin();
    Island {
        name: "disc with pier",
        area_m2: PI * r * r + 2.0 * half_w * length - chord,
        bbox: [-r, -r, length, r],
        inside: Box::new(move |x, y| {
            x * x + y * y <= r * r || ((0.0..=length).contains(&x) && y.abs() <= half_w)
        }),
    }
}

/// How the point density varies over an island, relative to its peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Density {
    Uniform,
    /// Linear from 1/4 of the peak at the west edge of the bounding box to the peak at the east
    /// (a 4 × gradient, like an oblique view).
    EastRamp,
    /// Peak at the bounding-box centre, falling smoothly to 1/3 at its corners.
    Radial,
}

impl Density {
    /// Relative density in (0, 1] at (x, y).
    fn relative(self, bbox: &[f64; 4], x: f64, y: f64) -> f64 {
        match self {
            Density::Uniform => 1.0,
            Density::EastRamp => 0.25 + 0.75 * (x - bbox[0]) / (bbox[2] - bbox[0]),
            Density::Radial => {
                let (cx, cy) = (0.5 * (bbox[0] + bbox[2]), 0.5 * (bbox[1] + bbox[3]));
                let r2 = ((x - cx).powi(2) + (y - cy).powi(2))
                    / ((bbox[2] - cx).powi(2) + (bbox[3] - cy).powi(2));
                1.0 / (1.0 + 2.0 * r2)
            }
        }
    }
}

/// A Poisson sample of `island` with peak density `peak_per_m2`, horizontal ENU metres.
pub fn sample(island: &Island, density: Density, peak_per_m2: f64, seed: u64) -> Vec<[f64; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let b = island.bbox;
    let mean = peak_per_m2 * (b[2] - b[0]) * (b[3] - b[1]);
    let n = Poisson::new(mean)
        .map(|d| d.sample(&mut rng) as usize)
        .unwrap_or(0);
    let mut pts = Vec::with_capacity(n);
    for _ in 0..n {
        let x = rng.gen_range(b[0]..b[2]);
        let y = rng.gen_range(b[1]..b[3]);
        if island.contains(x, y) && rng.gen::<f64>() < density.relative(&b, x, y) {
            pts.push([x, y]);
        }
    }
    pts
}

/// Keeps each point with probability `fraction` (Pi-Long's random sampling).
pub fn thin(points: &[[f64; 2]], fraction: f64, seed: u64) -> Vec<[f64; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    points
        .iter()
        .copied()
        .filter(|_| rng.gen::<f64>() < fraction)
        .collect()
}
