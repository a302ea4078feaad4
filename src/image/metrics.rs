//! Error metrics between a test image and a reference, shared by `translucent compare` and
//! the equivalence tests. All metrics are over every channel of every pixel, linear values.
//!
//! - `rmse = sqrt(mean((a - b)^2))`
//! - `relative_rmse = sqrt(sum((a - b)^2) / sum(b^2))` (RMSE relative to the reference's RMS)
//! - `rel_mse = mean((a - b)^2 / (b^2 + 0.01))` (Rousselle et al. 2011's relMSE, epsilon 0.01)
//! - `max_abs = max |a - b|`; `max_rel = max |a - b| / max(|b|, 0.01 * peak)`
//! - `psnr = 10 log10(peak^2 / mse)`, peak = the reference's largest value
//! - `trimmed_relative_rmse`: `relative_rmse` over the pixels left after the [`TRIM`] fraction
//!   with the largest squared error is set aside. Monte Carlo images converge slowly where
//!   rare, bright paths land (fireflies): one such pixel, in the test image or the
//!   reference, can dominate the plain RMSE and hide how the rest of the image converges.
//!   Trimming is the usual remedy in rendering comparisons; the plain figure is kept beside it.

use crate::spectrum::Rgb;

/// Errors of an image against a reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageError {
    /// Root mean squared error.
    pub rmse: f64,
    /// RMSE over the reference's RMS value.
    pub relative_rmse: f64,
    /// Mean relative squared error.
    pub rel_mse: f64,
    /// Largest absolute difference.
    pub max_abs: f64,
    /// Largest difference relative to the reference value (floored at 1 % of the peak).
    pub max_rel: f64,
    /// Peak signal-to-noise ratio, dB (infinite for identical images).
    pub psnr: f64,
    /// `relative_rmse` without the [`TRIM`] fraction of pixels with the largest errors.
    pub trimmed_relative_rmse: f64,
}

/// Fraction of pixels (those with the largest squared error) left out of the trimmed RMSE.
pub const TRIM: f64 = 0.01;

/// `sqrt(sum se / sum ref2)` over pixels `(se, ref2)`, leaving out the `TRIM` fraction with
/// the largest `se` (rounded down, so images of under 100 pixels keep all of them).
fn trimmed(mut px: Vec<(f64, f64)>) -> f64 {
    px.sort_by(|x, y| x.0.total_cmp(&y.0));
    let keep = px.len() - (px.len() as f64 * TRIM) as usize;
    let (se, r2) = px[..keep].iter().fold((0.0, 0.0), |(s, r), p| (s + p.0, r + p.1));
    ratio(se, r2)
}

/// `sqrt(se / ref2)`, 0 for identical zero images and infinite for a zero reference.
fn ratio(se: f64, ref2: f64) -> f64 {
    if ref2 > 0.0 {
        (se / ref2).sqrt()
    } else if se == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// Compares `a` with reference `b` (same length).
pub fn compare(a: &[Rgb], b: &[Rgb]) -> ImageError {
    assert_eq!(a.len(), b.len(), "images must have the same size");
    let peak = b.iter().map(|p| p.max_element() as f64).fold(0.0, f64::max);
    let floor = (0.01 * peak).max(1e-12);
    let (mut se, mut ref2, mut rel, mut max_abs, mut max_rel) = (0.0, 0.0, 0.0, 0.0f64, 0.0f64);
    let n = (a.len() * 3) as f64;
    let mut per_pixel = Vec::with_capacity(a.len());
    for (pa, pb) in a.iter().zip(b) {
        let (se0, ref0) = (se, ref2);
        for c in 0..3 {
            let (x, y) = (pa[c] as f64, pb[c] as f64);
            let d = x - y;
            se += d * d;
            ref2 += y * y;
            rel += d * d / (y * y + 0.01);
            max_abs = max_abs.max(d.abs());
            max_rel = max_rel.max(d.abs() / y.abs().max(floor));
        }
        per_pixel.push((se - se0, ref2 - ref0));
    }
    let mse = se / n;
    ImageError {
        rmse: mse.sqrt(),
        relative_rmse: ratio(se, ref2),
        trimmed_relative_rmse: trimmed(per_pixel),
        rel_mse: rel / n,
        max_abs,
        max_rel,
        psnr: if mse == 0.0 {
            f64::INFINITY
        } else {
            10.0 * (peak * peak / mse).log10()
        },
    }
}

/// A false-colour picture of `|a - b|` (luminance of the difference, scaled to its maximum):
/// black, blue, magenta, orange, yellow, white ("inferno"-like).
pub fn heatmap(a: &[Rgb], b: &[Rgb]) -> (Vec<Rgb>, f32) {
    let diff: Vec<f32> = a
        .iter()
        .zip(b)
        .map(|(x, y)| crate::spectrum::luminance((*x - *y).abs()))
        .collect();
    let max = diff.iter().copied().fold(0.0f32, f32::max);
    const STOPS: [[f32; 3]; 6] = [
        [0.0, 0.0, 0.0],
        [0.13, 0.04, 0.42],
        [0.55, 0.1, 0.5],
        [0.9, 0.35, 0.15],
        [0.99, 0.8, 0.2],
        [1.0, 1.0, 1.0],
    ];
    let map = |v: f32| {
        let t = if max > 0.0 { (v / max).clamp(0.0, 1.0) } else { 0.0 } * (STOPS.len() - 1) as f32;
        let i = (t.floor() as usize).min(STOPS.len() - 2);
        let f = t - i as f32;
        Rgb::from_array(STOPS[i]).lerp(Rgb::from_array(STOPS[i + 1]), f)
    };
    (diff.into_iter().map(map).collect(), max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_have_zero_error_and_infinite_psnr() {
        let a = vec![Rgb::new(0.1, 0.5, 2.0); 10];
        let e = compare(&a, &a);
        assert_eq!((e.rmse, e.relative_rmse, e.max_abs), (0.0, 0.0, 0.0));
        assert!(e.psnr.is_infinite());
    }

    #[test]
    fn known_offsets_give_known_errors() {
        let b = vec![Rgb::splat(1.0); 4];
        let a = vec![Rgb::splat(1.1); 4];
        let e = compare(&a, &b);
        assert!((e.rmse - 0.1).abs() < 1e-6);
        assert!((e.relative_rmse - 0.1).abs() < 1e-6);
        assert!((e.max_rel - 0.1).abs() < 1e-6);
        assert!((e.psnr - 20.0).abs() < 1e-4);
        assert!((e.trimmed_relative_rmse - 0.1).abs() < 1e-6);
    }

    #[test]
    fn trimming_sets_aside_the_worst_one_percent_of_pixels() {
        // 200 pixels 5 % off and two fireflies: the plain figure is the fireflies', the
        // trimmed one the rest's.
        let b = vec![Rgb::splat(1.0); 200];
        let mut a = vec![Rgb::splat(1.05); 200];
        a[17] = Rgb::splat(100.0);
        a[150] = Rgb::splat(40.0);
        let e = compare(&a, &b);
        assert!(e.relative_rmse > 5.0, "{}", e.relative_rmse);
        assert!(
            (e.trimmed_relative_rmse - 0.05).abs() < 1e-6,
            "{}",
            e.trimmed_relative_rmse
        );
        // A third firefly is more than 1 % and stays in.
        a[3] = Rgb::splat(10.0);
        assert!(compare(&a, &b).trimmed_relative_rmse > 0.5);
    }
}
