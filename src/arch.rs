//! The one SIMD dispatch of the crate: the instruction-set token [`Isa`], which can only be made
//! after the CPU was checked, and the `multiversioned!` macro that compiles a function for each
//! level and calls the version the token allows. The bulk loop of the engine and the block
//! generator of [`crate::rng`] both go through it.
//!
//! A value of [`Isa`] is a proof: its level was detected on this CPU (or the caller of the one
//! `unsafe` constructor promised it). The `unsafe` calls into `#[target_feature]` code in
//! `multiversioned!` rely on that and on nothing else. `FORCELATTICE_ISA` (`portable`, `avx2`,
//! `avx512`) may lower the level [`Isa::detect`] picks, never raise it. Rust never contracts
//! `a * b + c` into a fused multiply-add, so every level does the same IEEE operations in the same
//! order and gives the same bits; integer code gives the same bits anyway.

pub mod simd;

/// An instruction-set level, by name. Naming a level proves nothing: run code at a level only
/// through an [`Isa`] token.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    /// Baseline code for the target (SSE2 on x86-64).
    Portable,
    /// x86-64 with AVX2, AVX and FMA.
    Avx2,
    /// x86-64 with AVX-512 (F, DQ, VL) besides AVX2, AVX and FMA.
    Avx512,
}

/// A verified instruction-set level: every CPU feature `multiversioned!` enables at this level
/// was detected on the running CPU. Only [`Isa::detect`], [`Isa::best`], [`Isa::available`] and
/// [`Isa::portable`] make one (or [`Isa::new_unchecked`], whose caller vouches for the CPU).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Isa {
    level: Level,
}

impl Isa {
    /// The widest level this CPU supports, lowered by `FORCELATTICE_ISA` (`portable`, `avx2`,
    /// `avx512`; for benchmarks: results do not depend on it) when that names a narrower one.
    /// Decided once per process; later calls are a load.
    pub fn detect() -> Isa {
        static DETECTED: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *DETECTED.get_or_init(|| {
            let best = Isa::best();
            let wanted = match std::env::var("FORCELATTICE_ISA").as_deref() {
                Ok("portable") => Level::Portable,
                Ok("avx2") => Level::Avx2,
                _ => best.level,
            };
            Isa {
                level: wanted.min(best.level),
            }
        })
    }

    /// The widest level this CPU supports (ignores `FORCELATTICE_ISA`).
    pub fn best() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            let avx2 = is_x86_feature_detected!("avx2")
                && is_x86_feature_detected!("avx")
                && is_x86_feature_detected!("fma");
            if avx2
                && is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx512dq")
                && is_x86_feature_detected!("avx512vl")
            {
                return Isa {
                    level: Level::Avx512,
                };
            }
            if avx2 {
                return Isa { level: Level::Avx2 };
            }
        }
        Isa::portable()
    }

    /// Every level this CPU can run, narrowest first (for tests and benchmarks).
    pub fn available() -> Vec<Isa> {
        let best = Isa::best().level;
        [Level::Portable, Level::Avx2, Level::Avx512]
            .into_iter()
            .filter(|&l| l <= best)
            .map(|level| Isa { level })
            .collect()
    }

    /// The baseline level, which every CPU of the target runs.
    pub fn portable() -> Isa {
        Isa {
            level: Level::Portable,
        }
    }

    /// A token for `level` without checking the CPU.
    ///
    /// # Safety
    /// The running CPU must support every feature `multiversioned!` enables at `level`:
    /// `avx2`, `avx` and `fma` for [`Level::Avx2`]; those and `avx512f`, `avx512dq`, `avx512vl`
    /// for [`Level::Avx512`]. Code run through a token that breaks this is undefined behaviour.
    pub unsafe fn new_unchecked(level: Level) -> Isa {
        Isa { level }
    }

    /// The level this token allows.
    pub fn level(self) -> Level {
        self.level
    }
}

/// Defines `VIS fn NAME<GENERICS>(isa: Isa, ARGS) -> RET`, which runs `BODY(ARGS)` compiled for
/// the level of the token `isa`: portable, AVX2 or AVX-512 (`BODY` should be `#[inline(always)]`
/// so that each version gets its own copy of the code).
///
/// ```ignore
/// multiversioned! {
///     /// Docs of the dispatching function.
///     pub(crate) fn gather<K: Kernel>(k: &K, out: &mut [f64]) -> () = gather_body
/// }
/// ```
macro_rules! multiversioned {
    // the body also receives the token (first argument), for `with_simd!` inside it
    ($(#[$m:meta])* $vis:vis fn $name:ident $(<$($g:ident: $bound:path),*>)?
        ($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty = $body:path, with isa) => {
        $(#[$m])*
        $vis fn $name $(<$($g: $bound),*>)? (isa: $crate::arch::Isa, $($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,avx,fma")]
            unsafe fn avx512 $(<$($g: $bound),*>)? (isa: $crate::arch::Isa, $($arg: $ty),*) -> $ret {
                $body(isa, $($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,avx,fma")]
            unsafe fn avx2 $(<$($g: $bound),*>)? (isa: $crate::arch::Isa, $($arg: $ty),*) -> $ret {
                $body(isa, $($arg),*)
            }
            match isa.level() {
                // SAFETY: an `Isa` at level Avx512 exists only after `Isa::best` detected
                // avx512f, avx512dq, avx512vl, avx2, avx and fma on this CPU (or its maker
                // vouched for them through `Isa::new_unchecked`): the features `avx512` enables.
                #[cfg(target_arch = "x86_64")]
                $crate::arch::Level::Avx512 => unsafe { avx512(isa, $($arg),*) },
                // SAFETY: likewise, level Avx2 proves avx2, avx and fma, which `avx2` enables.
                #[cfg(target_arch = "x86_64")]
                $crate::arch::Level::Avx2 => unsafe { avx2(isa, $($arg),*) },
                _ => $body(isa, $($arg),*),
            }
        }
    };
    ($(#[$m:meta])* $vis:vis fn $name:ident $(<$($g:ident: $bound:path),*>)?
        ($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty = $body:path) => {
        $(#[$m])*
        $vis fn $name $(<$($g: $bound),*>)? (isa: $crate::arch::Isa, $($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,avx,fma")]
            unsafe fn avx512 $(<$($g: $bound),*>)? ($($arg: $ty),*) -> $ret {
                $body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,avx,fma")]
            unsafe fn avx2 $(<$($g: $bound),*>)? ($($arg: $ty),*) -> $ret {
                $body($($arg),*)
            }
            match isa.level() {
                // SAFETY: an `Isa` at level Avx512 exists only after `Isa::best` detected
                // avx512f, avx512dq, avx512vl, avx2, avx and fma on this CPU (or its maker
                // vouched for them through the `unsafe` `Isa::new_unchecked`): the features
                // `avx512` enables.
                #[cfg(target_arch = "x86_64")]
                $crate::arch::Level::Avx512 => unsafe { avx512($($arg),*) },
                // SAFETY: likewise, level Avx2 proves avx2, avx and fma, which `avx2` enables.
                #[cfg(target_arch = "x86_64")]
                $crate::arch::Level::Avx2 => unsafe { avx2($($arg),*) },
                _ => $body($($arg),*),
            }
        }
    };
}

pub(crate) use multiversioned;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detected_level_is_available_and_not_above_the_best() {
        let d = Isa::detect();
        assert!(Isa::available().contains(&d));
        assert!(d.level() <= Isa::best().level());
        assert_eq!(Isa::available()[0], Isa::portable());
        assert_eq!(Isa::available().last(), Some(&Isa::best()));
    }
}
