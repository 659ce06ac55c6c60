//! The reference study's published numbers that weldcheck judges by and compares with, stated
//! once. The study is the 3D explicit finite-element model of a full wheelset passing rail welds
//! on Chinese high-speed slab track that the solver is checked against (README, "Physics").

use crate::powerlaw::Law;

/// Limit on the vertical wheel–rail contact force, kN: China's high-speed running-safety limit,
/// the one the study derives its critical speeds and ABA limit against.
pub const FORCE_LIMIT_KN: f64 = 170.0;

/// The study's critical-speed law for convex welds of λ 0.1 m on both rails at the
/// [`FORCE_LIMIT_KN`]: v = v0·A·(δ/δ0)^−B with A = 2.06 and B = 2.07 (dimensionless),
/// δ0 = 0.2 mm and v0 = 200 km/h. weldcheck fits its own law with the same δ0 and v0, so that
/// the two A and B compare directly.
pub const REFERENCE_LAW: Law = Law { a: 2.06, b: 2.07, delta0_mm: 0.2, v0_kmh: 200.0 };

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_published_values() {
        assert_eq!(FORCE_LIMIT_KN, 170.0);
        assert_eq!((REFERENCE_LAW.a, REFERENCE_LAW.b), (2.06, 2.07));
        assert_eq!((REFERENCE_LAW.delta0_mm, REFERENCE_LAW.v0_kmh), (0.2, 200.0));
        // At δ0 the law gives A·v0.
        assert!((REFERENCE_LAW.speed_kmh(0.2) - 412.0).abs() < 1e-9);
    }
}
