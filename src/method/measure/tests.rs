use super::island_extent;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn island_extent_agrees_with_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..200 {
        let len = rng.gen_range(0..20_000);
        let p_set = [0.0, 1.0, 1e-4, 0.5, 1.0 - 1e-4][case % 5];
        let bits: Vec<bool> = (0..len).map(|_| rng.gen_bool(p_set)).collect();
        let expected = (
            bits.iter().any(|&b| b),
            !bits.is_empty() && bits.iter().all(|&b| b),
        );
        assert_eq!(island_extent(&bits), expected, "case {case}, {len} flags");
    }
}
