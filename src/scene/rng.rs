//! Small deterministic random numbers and smooth noise for the generators: no global state,
//! no platform-dependent seeding, the same seed always gives the same sequence.

use glam::Vec3;

/// SplitMix64 (Steele, Lea, Flood 2014): a 64-bit state, one add and a mix per number.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator with the given seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix64(self.0)
    }

    /// Uniform in `[0, 1)`, 24 bits.
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// Uniform in `[lo, hi]`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform integer in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: u32) -> u32 {
        (((self.next_u64() >> 32) * u64::from(n)) >> 32) as u32
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f32) -> bool {
        self.unit() < p
    }

    /// A uniformly chosen element; `None` for an empty slice.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> Option<&'a T> {
        items.get(self.below(items.len() as u32) as usize)
    }
}

/// The SplitMix64 finaliser: a bijective 64-bit mix.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A lattice value in `[-1, 1]` for integer point `(x, y, z)`.
fn lattice(seed: u32, x: i32, y: i32, z: i32) -> f32 {
    let key = u64::from(seed)
        ^ (x as u32 as u64).wrapping_mul(0x8da6_b343)
        ^ ((y as u32 as u64).wrapping_mul(0xd816_3841) << 21)
        ^ ((z as u32 as u64).wrapping_mul(0xcb1a_b31f) << 42);
    let h = mix64(key);
    (h >> 40) as f32 * (2.0 / (1u64 << 24) as f32) - 1.0
}

/// Quintic fade `6t^5 - 15t^4 + 10t^3` and its derivative.
fn fade(t: f32) -> (f32, f32) {
    let f = t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let d = 30.0 * t * t * (t - 1.0) * (t - 1.0);
    (f, d)
}

/// Value noise in `[-1, 1]`: random values on the integer lattice, blended with the quintic
/// fade (C2 continuous). Returns the value and its gradient.
pub fn value_noise3(p: Vec3, seed: u32) -> (f32, Vec3) {
    let c = p.floor();
    let (x, y, z) = (c.x as i32, c.y as i32, c.z as i32);
    let t = p - c;
    let (u, du) = fade(t.x);
    let (v, dv) = fade(t.y);
    let (w, dw) = fade(t.z);
    let a = lattice(seed, x, y, z);
    let b = lattice(seed, x + 1, y, z);
    let cc = lattice(seed, x, y + 1, z);
    let d = lattice(seed, x + 1, y + 1, z);
    let e = lattice(seed, x, y, z + 1);
    let f = lattice(seed, x + 1, y, z + 1);
    let g = lattice(seed, x, y + 1, z + 1);
    let h = lattice(seed, x + 1, y + 1, z + 1);
    let k1 = b - a;
    let k2 = cc - a;
    let k3 = e - a;
    let k4 = a - b - cc + d;
    let k5 = a - cc - e + g;
    let k6 = a - b - e + f;
    let k7 = -a + b + cc - d + e - f - g + h;
    let value =
        a + k1 * u + k2 * v + k3 * w + k4 * u * v + k5 * v * w + k6 * w * u + k7 * u * v * w;
    let grad = Vec3::new(
        du * (k1 + k4 * v + k6 * w + k7 * v * w),
        dv * (k2 + k5 * w + k4 * u + k7 * w * u),
        dw * (k3 + k6 * u + k5 * v + k7 * u * v),
    );
    (value, grad)
}

/// Fractal sum of `octaves` value-noise octaves: frequency doubles and amplitude halves each
/// octave, starting at 1 and 1. Returns the value (within `[-2, 2]`) and its gradient.
pub fn fbm3(p: Vec3, octaves: u32, seed: u32) -> (f32, Vec3) {
    let mut value = 0.0;
    let mut grad = Vec3::ZERO;
    let mut freq = 1.0;
    let mut amp = 1.0;
    for k in 0..octaves {
        let (n, g) = value_noise3(p * freq, seed.wrapping_add(k.wrapping_mul(0x9e37_79b9)));
        value += amp * n;
        grad += (amp * freq) * g;
        freq *= 2.0;
        amp *= 0.5;
    }
    (value, grad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rng_is_deterministic_and_in_range() {
        let mut a = Rng::new(42);
        let mut b = Rng::new(42);
        for _ in 0..1000 {
            assert_eq!(a.next_u64(), b.next_u64());
            let u = a.unit();
            assert!((0.0..1.0).contains(&u), "{u}");
            b.unit();
            assert!(a.below(7) < 7);
            b.below(7);
        }
        assert_ne!(Rng::new(1).next_u64(), Rng::new(2).next_u64());
        assert_eq!(Rng::new(3).below(0), 0);
    }

    #[test]
    fn noise_is_bounded_continuous_and_its_gradient_matches() {
        let mut rng = Rng::new(7);
        for _ in 0..500 {
            let p = Vec3::new(
                rng.range(-9.0, 9.0),
                rng.range(-9.0, 9.0),
                rng.range(-9.0, 9.0),
            );
            let (n, g) = value_noise3(p, 5);
            assert!((-1.0..=1.0).contains(&n), "{n}");
            let e = 1e-2;
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                let fd =
                    (value_noise3(p + e * axis, 5).0 - value_noise3(p - e * axis, 5).0) / (2.0 * e);
                assert!(
                    (fd - g.dot(axis)).abs() < 0.05,
                    "gradient {} vs finite difference {fd} at {p}",
                    g.dot(axis)
                );
            }
        }
        // Lattice points take their lattice values; the field is not constant.
        let (a, _) = value_noise3(Vec3::new(1.0, 2.0, 3.0), 5);
        let (b, _) = value_noise3(Vec3::new(4.0, 2.0, 3.0), 5);
        assert_ne!(a, b);
    }
}
