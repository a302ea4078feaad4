//! Materials: the closed set a shape's boundary can carry, with their coefficients in world
//! units, as the scene file names them (one per `[materials.NAME]`, shared by the objects that
//! use it).
//!
//! Coefficients are in inverse scene units. A translucent material's coefficients are those of
//! density 1; the fields that vary them in space belong to each object's [`super::Medium`].

use crate::spectrum::Rgb;

/// The coefficients, phase function and boundary of a participating medium behind a
/// smooth-or-rough dielectric boundary. Built by [`Translucent::new`], which derives
/// `sigma_t`; the scene builder has checked every value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Translucent {
    sigma_a: Rgb,
    sigma_s: Rgb,
    sigma_t: Rgb,
    g: f32,
    eta: f32,
    roughness: f32,
    multiple: MultipleScattering,
}

impl Translucent {
    /// A material with absorption `sigma_a` and scattering `sigma_s` (inverse scene units, at
    /// density 1, each >= 0), Henyey-Greenstein asymmetry `g` in (-1, 1), index of refraction
    /// `eta` > 0 (inside over outside), GGX `roughness` in [0, 1] and multiple-scattering model
    /// `multiple`. The ranges are the scene format's; the scene builder checks them.
    pub fn new(sigma_a: Rgb, sigma_s: Rgb, g: f32, eta: f32, roughness: f32, multiple: MultipleScattering) -> Self {
        debug_assert!(g.abs() < 1.0 && eta > 0.0 && (0.0..=1.0).contains(&roughness));
        Translucent {
            sigma_a,
            sigma_s,
            sigma_t: sigma_a + sigma_s,
            g,
            eta,
            roughness,
            multiple,
        }
    }

    /// The same material with index of refraction `eta` (a volume's invisible boundary).
    pub fn with_eta(self, eta: f32) -> Self {
        Translucent { eta, ..self }
    }

    /// Absorption coefficient at density 1, inverse scene units.
    #[inline]
    pub fn sigma_a(&self) -> Rgb {
        self.sigma_a
    }

    /// Scattering coefficient at density 1, inverse scene units.
    #[inline]
    pub fn sigma_s(&self) -> Rgb {
        self.sigma_s
    }

    /// Extinction coefficient at density 1, `sigma_a + sigma_s`.
    #[inline]
    pub fn sigma_t(&self) -> Rgb {
        self.sigma_t
    }

    /// Henyey-Greenstein asymmetry, |g| < 1, pbrt sign convention.
    #[inline]
    pub fn g(&self) -> f32 {
        self.g
    }

    /// Inside over outside index of refraction.
    #[inline]
    pub fn eta(&self) -> f32 {
        self.eta
    }

    /// GGX roughness of the boundary's highlight, [0, 1].
    #[inline]
    pub fn roughness(&self) -> f32 {
        self.roughness
    }

    /// The multiple-scattering term added at the boundary.
    #[inline]
    pub fn multiple(&self) -> MultipleScattering {
        self.multiple
    }
}

/// Which multiple-scattering model a translucent material adds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MultipleScattering {
    /// Single scattering only.
    #[default]
    None,
    /// Jensen et al. 2001's dipole, integrated hierarchically (Jensen and Buhler 2002).
    Dipole,
    /// The profile tabulated from the project's Monte Carlo ([`super::profile_table`], issue
    /// 29), in the dipole's place in the same hierarchical integration.
    Tabulated,
    /// Burley's normalized diffusion (Christensen and Burley 2015, [`super::burley`]) with the
    /// table's albedo, in the same hierarchical integration.
    Burley,
    /// The in-scattered radiance of light scattered two or more times, baked per object into
    /// a spherical-harmonics grid by path tracing ([`crate::integrator::ms_cache`], issue 28)
    /// and added at every step of the view march: full transport in heterogeneous media,
    /// where the diffusion profiles' homogeneous half-space does not hold.
    Cache,
}

impl MultipleScattering {
    /// Whether the term is a diffusion profile summed over irradiance points (the dipole, the
    /// tabulated profile or Burley's), which needs a surface to place them on.
    pub fn uses_points(self) -> bool {
        matches!(
            self,
            MultipleScattering::Dipole | MultipleScattering::Tabulated | MultipleScattering::Burley
        )
    }

    /// Whether the term needs the profile table at the material's `eta` (the tabulated profile,
    /// and Burley's, whose albedo is the table's).
    pub fn uses_table(self) -> bool {
        matches!(self, MultipleScattering::Tabulated | MultipleScattering::Burley)
    }

    /// The scene file's name of the term.
    pub fn key(self) -> &'static str {
        match self {
            MultipleScattering::None => "none",
            MultipleScattering::Dipole => "dipole",
            MultipleScattering::Tabulated => "tabulated",
            MultipleScattering::Burley => "burley",
            MultipleScattering::Cache => "cache",
        }
    }
}

/// A material.
#[derive(Clone, Debug, PartialEq)]
pub enum Material {
    /// Participating medium; its shape must be closed.
    Translucent(Translucent),
    /// Opaque Lambertian reflector.
    Diffuse {
        /// Reflectance, [0, 1].
        albedo: Rgb,
    },
}

impl Material {
    /// The medium's coefficients, when translucent.
    pub fn translucent(&self) -> Option<&Translucent> {
        match self {
            Material::Translucent(t) => Some(t),
            Material::Diffuse { .. } => None,
        }
    }
}
