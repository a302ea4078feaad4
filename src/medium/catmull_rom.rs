//! Catmull-Rom spline interpolation on a non-uniform grid, its weights, and the inversion of a
//! monotone interpolant: the lookups of the tabulated diffusion profile
//! ([`super::profile_table`]). The method is pbrt-v4's (`CatmullRomWeights`, `InvertCatmullRom`
//! in `util/math`, after Pharr, Jakob and Humphreys, *Physically Based Rendering*, 4th ed.,
//! section 11.4.3); the code is this project's.
//!
//! On the interval `[x_i, x_{i+1}]` with `t = (x - x_i) / (x_{i+1} - x_i)` the interpolant is the
//! cubic Hermite `f = h00 f_i + h01 f_{i+1} + h10 d_i + h11 d_{i+1}`, with `h00 = 2t^3 - 3t^2 + 1`,
//! `h01 = -2t^3 + 3t^2`, `h10 = t^3 - 2t^2 + t`, `h11 = t^3 - t^2`, and the end-point slopes,
//! scaled to the interval, from centred differences `d_i = (f_{i+1} - f_{i-1}) (x_{i+1} - x_i) /
//! (x_{i+1} - x_{i-1})`, or the one-sided `f_{i+1} - f_i` at the ends of the grid. Everything is
//! linear in the `f`, so it is four weights on `f_{i-1} .. f_{i+2}`.

/// The weights of `f[offset .. offset + 4]` whose sum is the interpolant at `x` over the
/// increasing `nodes`; `None` outside `[nodes[0], nodes[last]]`. Weights of nodes outside the
/// grid are zero (and `offset` may be `-1`).
pub fn weights(nodes: &[f64], x: f64) -> Option<(isize, [f64; 4])> {
    let n = nodes.len();
    if n < 2 || !(x >= nodes[0] && x <= nodes[n - 1]) {
        return None;
    }
    // The interval: the last i with nodes[i] <= x, at most n - 2.
    let i = nodes.partition_point(|&v| v <= x).clamp(1, n - 1) - 1;
    let (x0, x1) = (nodes[i], nodes[i + 1]);
    let t = (x - x0) / (x1 - x0);
    let (t2, t3) = (t * t, t * t * t);
    let mut w = [0.0; 4];
    w[1] = 2.0 * t3 - 3.0 * t2 + 1.0;
    w[2] = -2.0 * t3 + 3.0 * t2;
    // Slope at x0, times h10.
    let h10 = t3 - 2.0 * t2 + t;
    if i > 0 {
        let s = h10 * (x1 - x0) / (x1 - nodes[i - 1]);
        w[0] -= s;
        w[2] += s;
    } else {
        w[1] -= h10;
        w[2] += h10;
    }
    // Slope at x1, times h11.
    let h11 = t3 - t2;
    if i + 2 < n {
        let s = h11 * (x1 - x0) / (nodes[i + 2] - x0);
        w[1] -= s;
        w[3] += s;
    } else {
        w[1] -= h11;
        w[2] += h11;
    }
    Some((i as isize - 1, w))
}

/// The interpolant of `values` over `nodes` at `x` (clamped to the grid).
pub fn eval(nodes: &[f64], values: &[f64], x: f64) -> f64 {
    let x = x.clamp(nodes[0], nodes[nodes.len() - 1]);
    let Some((offset, w)) = weights(nodes, x) else {
        return values[0];
    };
    let mut sum = 0.0;
    for (k, wk) in w.iter().enumerate() {
        let j = offset + k as isize;
        if *wk != 0.0 && j >= 0 && (j as usize) < values.len() {
            sum += wk * values[j as usize];
        }
    }
    sum
}

/// The `x` in `[nodes[0], nodes[last]]` where the interpolant of the non-decreasing `values`
/// reaches `y` (clamped to the range of `values`), by bisection on the interpolant itself
/// (pbrt-v4's `InvertCatmullRom` bisects with Newton steps; 60 halvings are as exact here).
pub fn invert(nodes: &[f64], values: &[f64], y: f64) -> f64 {
    let n = nodes.len();
    if y <= values[0] {
        return nodes[0];
    }
    if y >= values[n - 1] {
        return nodes[n - 1];
    }
    // The bracketing interval of the data first, then bisection of the spline inside it.
    let i = values.partition_point(|&v| v < y).clamp(1, n - 1);
    let (mut lo, mut hi) = (nodes[i - 1], nodes[i]);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if eval(nodes, values, mid) < y {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Vec<f64> {
        (0..12).map(|i| (i as f64 * 0.37).powf(1.6)).collect()
    }

    #[test]
    fn reproduces_the_nodes_and_sums_weights_to_one() {
        let nodes = grid();
        let values: Vec<f64> = nodes.iter().map(|x| x.sin() + 0.1 * x).collect();
        for (x, v) in nodes.iter().zip(&values) {
            assert!((eval(&nodes, &values, *x) - v).abs() < 1e-12);
        }
        for k in 0..200 {
            let x = nodes[nodes.len() - 1] * k as f64 / 199.0;
            let (_, w) = weights(&nodes, x).unwrap();
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{x}");
        }
        assert!(weights(&nodes, -0.1).is_none() && weights(&nodes, 1e3).is_none());
    }

    #[test]
    fn interpolates_a_smooth_function_to_third_order() {
        // Halving the spacing divides the error by about 8 or more (cubic Hermite with
        // second-order slopes).
        let err = |n: usize| {
            let nodes: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
            let values: Vec<f64> = nodes.iter().map(|x| (3.0 * x).exp()).collect();
            (0..1000)
                .map(|k| {
                    let x = 0.1 + 0.8 * k as f64 / 999.0;
                    (eval(&nodes, &values, x) - (3.0 * x).exp()).abs()
                })
                .fold(0.0, f64::max)
        };
        let (a, b) = (err(21), err(41));
        assert!(a / b > 6.0, "{a} {b}");
    }

    #[test]
    fn inversion_round_trips() {
        let nodes = grid();
        let values: Vec<f64> = nodes.iter().map(|x| 1.0 - (-x).exp()).collect();
        for k in 1..50 {
            let x = nodes[nodes.len() - 1] * k as f64 / 50.0;
            let y = eval(&nodes, &values, x);
            let back = invert(&nodes, &values, y);
            assert!((back - x).abs() < 1e-9, "{x} -> {y} -> {back}");
        }
        assert_eq!(invert(&nodes, &values, -1.0), nodes[0]);
    }
}
