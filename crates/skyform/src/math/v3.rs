//! [`V3`]: a 3-vector of any [`Real`] — a [`Vec3`] for one agent, one per lane for a
//! block. Every operation is the one nalgebra performs on a `Vector3<f64>`, in the same
//! order, so a law written with `V3<f64>` gives the bits it gives with `Vec3`.

use super::real::{Mask, Real};
use super::Vec3;

/// A 3-vector of `R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V3<R> {
    /// x components.
    pub x: R,
    /// y components.
    pub y: R,
    /// z components.
    pub z: R,
}

impl From<Vec3> for V3<f64> {
    #[inline(always)]
    fn from(v: Vec3) -> Self {
        V3::new(v.x, v.y, v.z)
    }
}

impl From<V3<f64>> for Vec3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        Vec3::new(v.x, v.y, v.z)
    }
}

impl<R: Real> V3<R> {
    /// From components.
    #[inline(always)]
    pub fn new(x: R, y: R, z: R) -> Self {
        Self { x, y, z }
    }
    /// Every lane the vector `v`.
    #[inline(always)]
    pub fn splat(v: &Vec3) -> Self {
        Self::new(R::splat(v.x), R::splat(v.y), R::splat(v.z))
    }
    /// Zero.
    #[inline(always)]
    pub fn zero() -> Self {
        Self::new(R::zero(), R::zero(), R::zero())
    }
    /// Reads `x[i..i+3]` of a structure-of-arrays state.
    #[inline(always)]
    pub fn at(x: &[R], i: usize) -> Self {
        Self::new(x[i], x[i + 1], x[i + 2])
    }
    /// Writes into `x[i..i+3]`.
    #[inline(always)]
    pub fn put(&self, x: &mut [R], i: usize) {
        x[i] = self.x;
        x[i + 1] = self.y;
        x[i + 2] = self.z;
    }
    /// Lane `k` as a `Vec3`.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Vec3 {
        Vec3::new(self.x.lane(k), self.y.lane(k), self.z.lane(k))
    }
    /// Sets lane `k` to `v`.
    #[inline(always)]
    pub fn set_lane(&mut self, k: usize, v: &Vec3) {
        self.x.set_lane(k, v.x);
        self.y.set_lane(k, v.y);
        self.z.set_lane(k, v.z);
    }
    /// Component-wise sum, as nalgebra's `a + b`.
    #[inline(always)]
    pub fn plus(&self, o: &Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
    /// Component-wise difference.
    #[inline(always)]
    pub fn minus(&self, o: &Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
    /// Times a per-lane scalar.
    #[inline(always)]
    pub fn scale(&self, s: R) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
    /// Times a scalar.
    #[inline(always)]
    pub fn scale1(&self, s: f64) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
    /// Component-wise product.
    #[inline(always)]
    pub fn cmul(&self, o: &Self) -> Self {
        Self::new(self.x * o.x, self.y * o.y, self.z * o.z)
    }
    /// Component-wise quotient.
    #[inline(always)]
    pub fn cdiv(&self, o: &Self) -> Self {
        Self::new(self.x / o.x, self.y / o.y, self.z / o.z)
    }
    /// Cross product, as nalgebra's `a.cross(&b)`.
    #[inline(always)]
    pub fn cross(&self, o: &Self) -> Self {
        Self::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    /// Negation.
    #[inline(always)]
    pub fn negate(&self) -> Self {
        Self::new(-self.x, -self.y, -self.z)
    }
    /// Dot product, summed as nalgebra does for 3-vectors: (x·x′ + y·y′) + z·z′.
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> R {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Each component through `f` ([`Real::sign`], [`Real::sat`], …).
    #[inline(always)]
    pub fn map(&self, f: impl Fn(R) -> R) -> Self {
        Self::new(f(self.x), f(self.y), f(self.z))
    }
    /// `a` where `m`, `b` elsewhere.
    #[inline(always)]
    pub fn select(m: R::Mask, a: &Self, b: &Self) -> Self {
        Self::new(
            R::select(m, a.x, b.x),
            R::select(m, a.y, b.y),
            R::select(m, a.z, b.z),
        )
    }
    /// [`super::norm`]: the Euclidean norm scaled by the largest |component| (never
    /// underflows), with the same operations in the same order.
    #[inline(always)]
    pub fn norm(&self) -> R {
        let m = self.x.abs().max(self.y.abs()).max(self.z.abs());
        let (x, y, z) = (self.x / m, self.y / m, self.z / m);
        let n = (x * x + y * y + z * z).sqrt() * m;
        // m == 0 or non-finite: math::norm returns m itself
        let plain = m.eq(R::zero()).or(m.is_finite().invert());
        R::select(plain, m, n)
    }
}
