//! The number type a law is written for: [`Real`], implemented by `f64` (one agent; the
//! transcendentals are glibc's) and by [`F`] (`W` agents in lanes; the transcendentals
//! are [`vmath`]'s). Each control law, estimator, planner term and plant derivative is
//! written once against this trait, so the scalar kernel and the batched kernel run the
//! same source: a law at `f64` is the scalar kernel, the same law at `F<W>` is a block of
//! the batched kernel.
//!
//! Only operations whose result is the IEEE-754 operation of each lane on its own are
//! offered (no fused multiply-add, no horizontal sums), so at `F<W>` every lane gives the
//! bits it would give at `F<1>`, whatever the instruction set. Subtraction and division
//! with a plain `f64` on the left are written `R::splat(a) - x`; addition and
//! multiplication commute exactly in IEEE arithmetic, so `x * a` is `a * x`.

use crate::math::lanes::{F, M};
use crate::math::vmath;
use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A lane condition: `bool` for one agent, [`M`] for lanes.
pub trait Mask: Copy + Debug {
    /// True in some lane.
    fn any(self) -> bool;
    /// Lane-wise or.
    fn or(self, o: Self) -> Self;
    /// Lane-wise and.
    fn and(self, o: Self) -> Self;
    /// Lane-wise not.
    fn invert(self) -> Self;
    /// Lane `k`.
    fn lane(self, k: usize) -> bool;
}

/// A real number, or `W` of them in lanes.
pub trait Real:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// Its conditions.
    type Mask: Mask;
    /// Number of lanes.
    const LANES: usize;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Every lane 0.
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
    /// Lane `k`.
    fn lane(self, k: usize) -> f64;
    /// Sets lane `k`.
    fn set_lane(&mut self, k: usize, v: f64);
    /// `f` applied to every lane (for rare per-lane fall-backs computed with glibc).
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// √x (correctly rounded).
    fn sqrt(self) -> Self;
    /// ⌊x⌋.
    fn floor(self) -> Self;
    /// `f64::max` per lane (a NaN operand yields the other).
    fn max(self, o: Self) -> Self;
    /// `f64::min` per lane.
    fn min(self, o: Self) -> Self;
    /// `sign(x)` with sign(0) = 0 ([`super::sign`]).
    fn sign(self) -> Self;
    /// `sat(x/δ)` ([`super::sat`]).
    fn sat(self, delta: f64) -> Self;
    /// x^y for x ≥ 0.
    fn powf(self, y: f64) -> Self;
    /// e^x.
    fn exp(self) -> Self;
    /// (sin x, cos x).
    fn sin_cos(self) -> (Self, Self);
    /// Lanes where `self < o`.
    fn lt(self, o: Self) -> Self::Mask;
    /// Lanes where `self > o`.
    fn gt(self, o: Self) -> Self::Mask;
    /// Lanes where `self == o`.
    fn eq(self, o: Self) -> Self::Mask;
    /// Lanes that are NaN.
    fn is_nan(self) -> Self::Mask;
    /// Lanes that are finite.
    fn is_finite(self) -> Self::Mask;
    /// `a` where `m`, `b` elsewhere.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// The condition `f(k)` in lane `k`.
    fn mask_from_fn(f: impl Fn(usize) -> bool) -> Self::Mask;
}

impl Mask for bool {
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn or(self, o: Self) -> Self {
        self | o
    }
    #[inline(always)]
    fn and(self, o: Self) -> Self {
        self & o
    }
    #[inline(always)]
    fn invert(self) -> Self {
        !self
    }
    #[inline(always)]
    fn lane(self, _: usize) -> bool {
        self
    }
}

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, v: f64) {
        *self = v;
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        f(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f64::floor(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn sign(self) -> Self {
        super::sign(self)
    }
    #[inline(always)]
    fn sat(self, delta: f64) -> Self {
        super::sat(self, delta)
    }
    #[inline(always)]
    fn powf(self, y: f64) -> Self {
        f64::powf(self, y)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn mask_from_fn(f: impl Fn(usize) -> bool) -> bool {
        f(0)
    }
}

impl<const W: usize> Mask for M<W> {
    #[inline(always)]
    fn any(self) -> bool {
        M::any(self)
    }
    #[inline(always)]
    fn or(self, o: Self) -> Self {
        M::or(self, o)
    }
    #[inline(always)]
    fn and(self, o: Self) -> Self {
        M::and(self, o)
    }
    #[inline(always)]
    fn invert(self) -> Self {
        M::invert(self)
    }
    #[inline(always)]
    fn lane(self, k: usize) -> bool {
        M::lane(self, k)
    }
}

impl<const W: usize> Real for F<W> {
    type Mask = M<W>;
    const LANES: usize = W;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F([x; W])
    }
    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        self.0[k]
    }
    #[inline(always)]
    fn set_lane(&mut self, k: usize, v: f64) {
        self.0[k] = v;
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        F(self.0.map(f))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F::sqrt(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        F::floor(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        F::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        F::min(self, o)
    }
    #[inline(always)]
    fn sign(self) -> Self {
        F::sign(self)
    }
    #[inline(always)]
    fn sat(self, delta: f64) -> Self {
        F::sat(self, delta)
    }
    #[inline(always)]
    fn powf(self, y: f64) -> Self {
        vmath::powf(self, y)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        vmath::exp(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        vmath::sin_cos(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M<W> {
        F::lt(self, o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M<W> {
        F::gt(self, o)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M<W> {
        F::eq(self, o)
    }
    #[inline(always)]
    fn is_nan(self) -> M<W> {
        F::is_nan(self)
    }
    #[inline(always)]
    fn is_finite(self) -> M<W> {
        M::from_fn(|i| self.0[i].is_finite())
    }
    #[inline(always)]
    fn select(m: M<W>, a: Self, b: Self) -> Self {
        m.select(a, b)
    }
    #[inline(always)]
    fn mask_from_fn(f: impl Fn(usize) -> bool) -> M<W> {
        M::from_fn(f)
    }
}
