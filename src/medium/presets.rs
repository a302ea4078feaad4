//! Measured scattering coefficients: the rows of Jensen et al. 2001 ("A Practical Model for
//! Subsurface Light Transport", table 1), with the digits pbrt ships.
//!
//! The values are the ones in pbrt-v3 `src/core/medium.cpp`, `SubsurfaceParameterTable`
//! (mmp/pbrt-v3), which lists the reduced scattering coefficient `sigma_s'` and the absorption
//! coefficient `sigma_a` in **mm^-1** for the red, green and blue channels (Chicken1's red
//! `sigma_a` is 0.015 there). The relative index is the paper's 1.3 for every row except marble
//! (1.5).
//!
//! The table is in inverse millimetres, so a scene must say how long its unit is:
//! `preset_scale` is millimetres per scene unit (1000 for a scene in metres, 10 for
//! centimetres, 1 for millimetres), and coefficients in inverse scene units are the table's
//! times `preset_scale`. A material's `sigma_s` is `sigma_s' / (1 - g)` for its HG `g`, so the
//! reduced coefficient, which is what the table measured, is kept for any `g`.

use crate::spectrum::Rgb;

/// One measured material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preset {
    /// Lower-case name used by `preset = "..."`.
    pub name: &'static str,
    /// Reduced scattering coefficient `sigma_s'`, mm^-1, RGB.
    pub sigma_s_prime: [f32; 3],
    /// Absorption coefficient `sigma_a`, mm^-1, RGB.
    pub sigma_a: [f32; 3],
    /// Relative index of refraction.
    pub eta: f32,
}

const fn row(name: &'static str, sigma_s_prime: [f32; 3], sigma_a: [f32; 3], eta: f32) -> Preset {
    Preset {
        name,
        sigma_s_prime,
        sigma_a,
        eta,
    }
}

/// Jensen et al. 2001 table 1, as shipped by pbrt-v3.
pub const PRESETS: [Preset; 12] = [
    row("apple", [2.29, 2.39, 1.97], [0.0030, 0.0034, 0.046], 1.3),
    row("chicken1", [0.15, 0.21, 0.38], [0.015, 0.077, 0.19], 1.3),
    row("chicken2", [0.19, 0.25, 0.32], [0.018, 0.088, 0.20], 1.3),
    row("cream", [7.38, 5.47, 3.15], [0.0002, 0.0028, 0.0163], 1.3),
    row("ketchup", [0.18, 0.07, 0.03], [0.061, 0.97, 1.45], 1.3),
    row("marble", [2.19, 2.62, 3.00], [0.0021, 0.0041, 0.0071], 1.5),
    row("potato", [0.68, 0.70, 0.55], [0.0024, 0.0090, 0.12], 1.3),
    row("skimmilk", [0.70, 1.22, 1.90], [0.0014, 0.0025, 0.0142], 1.3),
    row("skin1", [0.74, 0.88, 1.01], [0.032, 0.17, 0.48], 1.3),
    row("skin2", [1.09, 1.59, 1.79], [0.013, 0.070, 0.145], 1.3),
    row("spectralon", [11.6, 20.4, 14.9], [0.00, 0.00, 0.00], 1.3),
    row("wholemilk", [2.55, 3.21, 3.77], [0.0011, 0.0024, 0.014], 1.3),
];

/// The preset called `name` (case-insensitive).
pub fn find(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name.eq_ignore_ascii_case(name))
}

/// The names of all presets, comma separated, for error messages.
pub fn names() -> String {
    PRESETS.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
}

impl Preset {
    /// `(sigma_a, sigma_s)` in inverse scene units for `mm_per_unit` millimetres per scene unit
    /// and HG asymmetry `g` (|g| < 1).
    pub fn coefficients(&self, mm_per_unit: f32, g: f32) -> (Rgb, Rgb) {
        let sigma_a = Rgb::from_array(self.sigma_a) * mm_per_unit;
        let sigma_s = Rgb::from_array(self.sigma_s_prime) * mm_per_unit / (1.0 - g);
        (sigma_a, sigma_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_reproduces_the_published_digits() {
        // Each row as printed in pbrt-v3's SubsurfaceParameterTable: "sigma_s'; sigma_a".
        let published = [
            ("apple", "2.29 2.39 1.97; 0.0030 0.0034 0.046"),
            ("chicken1", "0.15 0.21 0.38; 0.015 0.077 0.19"),
            ("chicken2", "0.19 0.25 0.32; 0.018 0.088 0.20"),
            ("cream", "7.38 5.47 3.15; 0.0002 0.0028 0.0163"),
            ("ketchup", "0.18 0.07 0.03; 0.061 0.97 1.45"),
            ("marble", "2.19 2.62 3.00; 0.0021 0.0041 0.0071"),
            ("potato", "0.68 0.70 0.55; 0.0024 0.0090 0.12"),
            ("skimmilk", "0.70 1.22 1.90; 0.0014 0.0025 0.0142"),
            ("skin1", "0.74 0.88 1.01; 0.032 0.17 0.48"),
            ("skin2", "1.09 1.59 1.79; 0.013 0.070 0.145"),
            ("spectralon", "11.6 20.4 14.9; 0.00 0.00 0.00"),
            ("wholemilk", "2.55 3.21 3.77; 0.0011 0.0024 0.014"),
        ];
        assert_eq!(published.len(), PRESETS.len());
        for ((name, text), p) in published.iter().zip(PRESETS.iter()) {
            let (s, a) = text.split_once("; ").unwrap();
            let parse = |t: &str| -> Vec<f32> { t.split(' ').map(|x| x.parse().unwrap()).collect() };
            assert_eq!(p.name, *name);
            assert_eq!(p.sigma_s_prime.to_vec(), parse(s), "{name}");
            assert_eq!(p.sigma_a.to_vec(), parse(a), "{name}");
            let eta = if *name == "marble" { 1.5 } else { 1.3 };
            assert_eq!(p.eta, eta, "{name}");
        }
        assert_eq!(find("Chicken1").unwrap().sigma_a[0], 0.015);
        assert!(find("jade").is_none());
    }

    #[test]
    fn preset_scale_converts_inverse_millimetres_to_scene_units() {
        let p = find("skin1").unwrap();
        // A scene in metres: 1 m = 1000 mm, so 0.032 / mm = 32 / m.
        let (a_m, s_m) = p.coefficients(1000.0, 0.0);
        assert!((a_m.x - 32.0).abs() < 1e-3 && (s_m.z - 1010.0).abs() < 1e-2);
        // The optical depth of one physical length is the same in any unit.
        let (a_cm, _) = p.coefficients(10.0, 0.0);
        let (a_mm, _) = p.coefficients(1.0, 0.0);
        let tau_m = a_m * 0.02; // 2 cm in metres
        let tau_cm = a_cm * 2.0;
        let tau_mm = a_mm * 20.0;
        assert!((tau_m - tau_cm).abs().max_element() < 1e-5 && (tau_cm - tau_mm).abs().max_element() < 1e-5);
        // The reduced scattering coefficient is kept for any g.
        let (_, s_g) = p.coefficients(1.0, 0.8);
        assert!((s_g * 0.2 - Rgb::from_array(p.sigma_s_prime)).abs().max_element() < 1e-6);
    }
}
