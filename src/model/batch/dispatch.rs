//! The kernel compiled per joint count (1, 2, 3), per option (load,
//! point) and per instruction set, and the choice among them at run time.
//! Each `#[target_feature]` function inlines the same generic kernel, so
//! the three instruction sets run the same arithmetic (with fused
//! multiply-adds where the set has them).

use super::Isa;
use super::kernel::{Coeffs, Columns, ColumnsMut, run as kernel_run};

macro_rules! variants {
    ($name:ident, $fma:literal $(, $feat:literal)?) => {
        $(#[target_feature(enable = $feat)])?
        #[allow(clippy::too_many_arguments)]
        fn $name(nj: usize, load: bool, point: bool, k: &Coeffs, x: &Columns, o: &mut ColumnsMut, len: usize) -> bool {
            match (nj, load, point) {
                (1, false, false) => kernel_run::<1, $fma, false, false>(k, x, o, len),
                (1, true, false) => kernel_run::<1, $fma, true, false>(k, x, o, len),
                (1, false, true) => kernel_run::<1, $fma, false, true>(k, x, o, len),
                (1, true, true) => kernel_run::<1, $fma, true, true>(k, x, o, len),
                (2, false, false) => kernel_run::<2, $fma, false, false>(k, x, o, len),
                (2, true, false) => kernel_run::<2, $fma, true, false>(k, x, o, len),
                (2, false, true) => kernel_run::<2, $fma, false, true>(k, x, o, len),
                (2, true, true) => kernel_run::<2, $fma, true, true>(k, x, o, len),
                (3, false, false) => kernel_run::<3, $fma, false, false>(k, x, o, len),
                (3, true, false) => kernel_run::<3, $fma, true, false>(k, x, o, len),
                (3, false, true) => kernel_run::<3, $fma, false, true>(k, x, o, len),
                (3, true, true) => kernel_run::<3, $fma, true, true>(k, x, o, len),
                _ => unreachable!("the batch handles 1 to 3 joints"),
            }
        }
    };
}

variants!(baseline, false);
#[cfg(target_arch = "x86_64")]
variants!(avx2, true, "avx2,fma");
#[cfg(target_arch = "x86_64")]
variants!(avx512, true, "avx512f,avx512dq,avx512vl,avx2,fma");

#[allow(clippy::too_many_arguments)]
pub(super) fn run(
    isa: Isa,
    nj: usize,
    load: bool,
    point: bool,
    k: &Coeffs,
    x: &Columns,
    o: &mut ColumnsMut,
    len: usize,
) -> bool {
    match isa {
        Isa::Baseline => baseline(nj, load, point, k, x, o, len),
        // SAFETY: `isa` ≤ `Isa::detect()` (checked by the caller), so the
        // processor has these features.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { avx2(nj, load, point, k, x, o, len) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { avx512(nj, load, point, k, x, o, len) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => baseline(nj, load, point, k, x, o, len),
    }
}
