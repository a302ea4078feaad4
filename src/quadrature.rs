//! Numerical quadrature: composite Gauss-Legendre rules, for the exact integrals that tests and
//! tables hold estimators to (the exact single-scattering images, the dipole cloud's surface
//! integral). Double precision throughout; nothing on a render's path uses it.

/// Gauss-Legendre nodes on [-1, 1] and weights, 8 points.
pub const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_65, 0.362_683_783_378_362),
    (0.183_434_642_495_65, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// `integral_a^b f` by composite 8-point Gauss-Legendre over `panels` equal panels.
pub fn gauss_legendre(a: f64, b: f64, panels: u32, mut f: impl FnMut(f64) -> f64) -> f64 {
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * h;
        for (x, w) in GL8 {
            sum += w * f(mid + 0.5 * h * x);
        }
    }
    0.5 * h * sum
}
