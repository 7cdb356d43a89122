//! `W` f64 lanes (W = 1, 2, 4 or [`L`] = 8), one agent each, with lane-wise arithmetic
//! only.
//!
//! Every operation is the IEEE-754 operation of each lane on its own (add, sub, mul, div,
//! sqrt are correctly rounded; no fused multiply-add, no horizontal sum), so a result does
//! not depend on how many lanes the hardware processes at once nor on how many agents a
//! block holds: the AVX-512, AVX2 and portable builds of the same code, and blocks of any
//! width, give the same bits.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes of a full block.
pub const L: usize = 8;

/// `W` f64 lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct F<const W: usize = L>(pub [f64; W]);

/// `W` u64 lanes (bit patterns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C)]
pub struct U<const W: usize = L>(pub [u64; W]);

/// `W` lane conditions, each all ones (true) or all zeros (false), so that selecting
/// is bitwise arithmetic and compiles to vector blends rather than branches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C)]
pub struct M<const W: usize = L>(pub [u64; W]);

/// The mask of a condition.
#[inline(always)]
fn mask(b: bool) -> u64 {
    (b as u64).wrapping_neg()
}

macro_rules! lanes {
    ($t:ident, |$i:ident| $e:expr) => {{
        let mut o = [Default::default(); W];
        for $i in 0..W {
            o[$i] = $e;
        }
        $t(o)
    }};
}

impl<const W: usize> F<W> {
    /// All lanes `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        F([x; W])
    }
    /// All lanes 0.
    #[inline(always)]
    pub fn zero() -> Self {
        F([0.0; W])
    }
    /// |x|.
    #[inline(always)]
    pub fn abs(self) -> Self {
        lanes!(F, |i| self.0[i].abs())
    }
    /// √x (correctly rounded).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        lanes!(F, |i| self.0[i].sqrt())
    }
    /// ⌊x⌋ per lane.
    #[inline(always)]
    pub fn floor(self) -> Self {
        lanes!(F, |i| self.0[i].floor())
    }
    /// `f64::max` per lane.
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        lanes!(F, |i| self.0[i].max(o.0[i]))
    }
    /// `f64::min` per lane.
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        lanes!(F, |i| self.0[i].min(o.0[i]))
    }
    /// The bit patterns.
    #[inline(always)]
    pub fn bits(self) -> U<W> {
        lanes!(U, |i| self.0[i].to_bits())
    }
    /// Lanes where `self < o`.
    #[inline(always)]
    pub fn lt(self, o: Self) -> M<W> {
        lanes!(M, |i| mask(self.0[i] < o.0[i]))
    }
    /// Lanes where `self > o`.
    #[inline(always)]
    pub fn gt(self, o: Self) -> M<W> {
        lanes!(M, |i| mask(self.0[i] > o.0[i]))
    }
    /// Lanes where `self == o`.
    #[inline(always)]
    pub fn eq(self, o: Self) -> M<W> {
        lanes!(M, |i| mask(self.0[i] == o.0[i]))
    }
    /// Lanes that are NaN.
    #[inline(always)]
    pub fn is_nan(self) -> M<W> {
        lanes!(M, |i| mask(self.0[i].is_nan()))
    }
    /// `sign(x)` with sign(0) = 0 (`math::sign`).
    #[inline(always)]
    pub fn sign(self) -> Self {
        lanes!(F, |i| crate::math::sign(self.0[i]))
    }
    /// `sat(x/δ)` (`math::sat`).
    #[inline(always)]
    pub fn sat(self, delta: f64) -> Self {
        lanes!(F, |i| crate::math::sat(self.0[i], delta))
    }
}

impl<const W: usize> U<W> {
    /// All lanes `x`.
    #[inline(always)]
    pub fn splat(x: u64) -> Self {
        U([x; W])
    }
    /// Reinterprets as f64.
    #[inline(always)]
    pub fn float(self) -> F<W> {
        lanes!(F, |i| f64::from_bits(self.0[i]))
    }
    /// Wrapping add.
    #[inline(always)]
    pub fn wadd(self, o: Self) -> Self {
        lanes!(U, |i| self.0[i].wrapping_add(o.0[i]))
    }
    /// Wrapping sub.
    #[inline(always)]
    pub fn wsub(self, o: Self) -> Self {
        lanes!(U, |i| self.0[i].wrapping_sub(o.0[i]))
    }
    /// Bitwise and.
    #[inline(always)]
    pub fn and(self, o: Self) -> Self {
        lanes!(U, |i| self.0[i] & o.0[i])
    }
    /// Bitwise or.
    #[inline(always)]
    pub fn or(self, o: Self) -> Self {
        lanes!(U, |i| self.0[i] | o.0[i])
    }
    /// Logical shift left.
    #[inline(always)]
    pub fn lshift(self, n: u32) -> Self {
        lanes!(U, |i| self.0[i] << n)
    }
    /// Logical shift right.
    #[inline(always)]
    pub fn rshift(self, n: u32) -> Self {
        lanes!(U, |i| self.0[i] >> n)
    }
    /// Arithmetic shift right (as i64).
    #[inline(always)]
    pub fn ashift(self, n: u32) -> Self {
        lanes!(U, |i| ((self.0[i] as i64) >> n) as u64)
    }
    /// Lanes where `self > o` (unsigned).
    #[inline(always)]
    pub fn gt(self, o: Self) -> M<W> {
        lanes!(M, |i| mask(self.0[i] > o.0[i]))
    }
}

impl<const W: usize> M<W> {
    /// `a` where true, `b` elsewhere.
    #[inline(always)]
    pub fn select(self, a: F<W>, b: F<W>) -> F<W> {
        lanes!(F, |i| f64::from_bits(
            (a.0[i].to_bits() & self.0[i]) | (b.0[i].to_bits() & !self.0[i])
        ))
    }
    /// `a` where true, `b` elsewhere (bit patterns).
    #[inline(always)]
    pub fn select_u(self, a: U<W>, b: U<W>) -> U<W> {
        lanes!(U, |i| (a.0[i] & self.0[i]) | (b.0[i] & !self.0[i]))
    }
    /// The condition per lane.
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> bool) -> Self {
        lanes!(M, |i| mask(f(i)))
    }
    /// Whether lane `i` is true.
    #[inline(always)]
    pub fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }
    /// Lane-wise or.
    #[inline(always)]
    pub fn or(self, o: Self) -> Self {
        lanes!(M, |i| self.0[i] | o.0[i])
    }
    /// Lane-wise and.
    #[inline(always)]
    pub fn and(self, o: Self) -> Self {
        lanes!(M, |i| self.0[i] & o.0[i])
    }
    /// Lane-wise not.
    #[inline(always)]
    pub fn invert(self) -> Self {
        lanes!(M, |i| !self.0[i])
    }
    /// True in any lane.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const W: usize> $tr for F<W> {
            type Output = F<W>;
            #[inline(always)]
            fn $f(self, o: F<W>) -> F<W> {
                lanes!(F, |i| self.0[i] $op o.0[i])
            }
        }
        impl<const W: usize> $tr<f64> for F<W> {
            type Output = F<W>;
            #[inline(always)]
            fn $f(self, o: f64) -> F<W> {
                lanes!(F, |i| self.0[i] $op o)
            }
        }
        impl<const W: usize> $tr<F<W>> for f64 {
            type Output = F<W>;
            #[inline(always)]
            fn $f(self, o: F<W>) -> F<W> {
                lanes!(F, |i| self $op o.0[i])
            }
        }
    };
}

binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl<const W: usize> Neg for F<W> {
    type Output = F<W>;
    #[inline(always)]
    fn neg(self) -> F<W> {
        lanes!(F, |i| -self.0[i])
    }
}

/// A [`crate::math::Vec3`] per lane.
pub type V3<const W: usize = L> = super::v3::V3<F<W>>;
