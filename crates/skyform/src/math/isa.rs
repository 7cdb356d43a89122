//! The instruction sets the lane code is compiled for, chosen at run time: the block code
//! of the batched kernel (`sim::batched`) exists once per instruction set. Every build
//! gives the same bits (lane-wise IEEE arithmetic, no fused multiply-add), so the choice
//! changes speed only.

/// An instruction set the lane code runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// AVX-512 F/DQ/VL: one block per register.
    Avx512,
    /// AVX2: two registers per block.
    Avx2,
    /// The build's baseline (SSE2 on x86-64).
    Portable,
}

impl Isa {
    /// The fastest this CPU has.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512dq")
                && std::is_x86_feature_detected!("avx512vl")
            {
                return Isa::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }

    /// Whether this CPU can run it.
    pub fn available(self) -> bool {
        match self {
            Isa::Portable => true,
            Isa::Avx2 => Isa::detect() != Isa::Portable,
            Isa::Avx512 => Isa::detect() == Isa::Avx512,
        }
    }

    /// "avx512", "avx2" or "portable".
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Portable => "portable",
        }
    }
}
