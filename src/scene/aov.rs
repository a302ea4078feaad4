//! Which optional outputs (AOVs) a render writes beside the beauty: the names a user asks
//! for (`[render] aovs = [...]` or `render --aov ...`) and their validation. Only the set of
//! names lives here; the per-sample values are [`crate::integrator::aovs`] and the EXR
//! channel names [`crate::render`].
//!
//! The names are those a compositor expects (OpenEXR's and Nuke's conventions): `Z` (depth),
//! `P` (world position), `N` (shading normal, world space), `albedo` (what a denoiser such as
//! OIDN takes beside the beauty), `id` (object ids), `cryptomatte` (Cryptomatte's object and
//! material mattes) and `lights` (one RGB layer per light, the light groups, plus the unlit
//! `background`). Alpha (`A`) is always written.

/// An AOV name that is not one of [`AovSet::NAMES`] (nor `all`); the message lists them.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("no AOV {name:?}; the AOVs are {} (or all)", AovSet::NAMES.join(", "))]
pub struct UnknownAov {
    /// The name asked for.
    pub name: String,
}

/// The optional outputs of a render.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AovSet {
    /// `Z`: camera-space depth along the view axis.
    pub depth: bool,
    /// `P.X P.Y P.Z`: world position of the first hit.
    pub position: bool,
    /// `N.X N.Y N.Z`: world-space shading normal of the first hit.
    pub normal: bool,
    /// `albedo.R/G/B`: the denoiser's albedo at the first hit.
    pub albedo: bool,
    /// `id`: the object hit first (object index + 1; 0 where nothing is hit).
    pub id: bool,
    /// `light_<name>.R/G/B` per light and `background.R/G/B`: the light groups.
    pub lights: bool,
    /// `CryptoObject00.R/G/B/A`, ... and `CryptoMaterial00.R/G/B/A`, ...: Cryptomatte's
    /// ranked ids and coverages, and the preview `CryptoObject.R/G/B`, `CryptoMaterial.R/G/B`
    /// ([`crate::image::cryptomatte`]).
    pub cryptomatte: bool,
}

impl AovSet {
    /// The names a user may ask for, in the order they are written.
    pub const NAMES: [&'static str; 7] = ["Z", "P", "N", "albedo", "id", "lights", "cryptomatte"];

    /// Every optional output.
    pub const ALL: AovSet = AovSet {
        depth: true,
        position: true,
        normal: true,
        albedo: true,
        id: true,
        lights: true,
        cryptomatte: true,
    };

    /// The number of optional f32 channels this set adds for `lights` lights (what the film's
    /// peak-memory estimate counts beside the beauty and alpha).
    pub fn channel_count(self, lights: usize) -> u32 {
        let lights = if self.lights { 3 * (lights as u32 + 1) } else { 0 };
        // Cryptomatte: two types (objects, materials) of RANKS (id, coverage) pairs and the
        // three preview channels.
        let crypto = 2 * (2 * crate::image::cryptomatte::RANKS as u32 + 3) * self.cryptomatte as u32;
        self.depth as u32
            + 3 * self.position as u32
            + 3 * self.normal as u32
            + 3 * self.albedo as u32
            + self.id as u32
            + lights
            + crypto
    }

    /// The set of `names`; an unknown name is an error that lists the known ones. `all`
    /// stands for every name.
    pub fn parse<S: AsRef<str>>(names: &[S]) -> Result<AovSet, UnknownAov> {
        let mut set = AovSet::default();
        for n in names {
            match n.as_ref().trim() {
                "Z" => set.depth = true,
                "P" => set.position = true,
                "N" => set.normal = true,
                "albedo" => set.albedo = true,
                "id" => set.id = true,
                "lights" => set.lights = true,
                "cryptomatte" => set.cryptomatte = true,
                "all" => set = AovSet::ALL,
                other => {
                    return Err(UnknownAov {
                        name: other.to_string(),
                    })
                }
            }
        }
        Ok(set)
    }

    /// The union of two sets.
    pub fn union(self, o: AovSet) -> AovSet {
        AovSet {
            depth: self.depth || o.depth,
            position: self.position || o.position,
            normal: self.normal || o.normal,
            albedo: self.albedo || o.albedo,
            id: self.id || o.id,
            lights: self.lights || o.lights,
            cryptomatte: self.cryptomatte || o.cryptomatte,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_unknown_ones_are_refused_with_the_list() {
        let s = AovSet::parse(&["Z", "N", "lights"]).unwrap();
        assert!(s.depth && s.normal && s.lights && !s.position && !s.albedo && !s.id && !s.cryptomatte);
        assert!(AovSet::parse(&["cryptomatte"]).unwrap().cryptomatte);
        assert_eq!(AovSet::parse(&["all"]).unwrap(), AovSet::ALL);
        assert_eq!(AovSet::parse::<&str>(&[]).unwrap(), AovSet::default());
        let e = AovSet::parse(&["Z", "depth"]).unwrap_err().to_string();
        assert!(
            e.contains("\"depth\"") && e.contains("Z, P, N, albedo, id, lights, cryptomatte"),
            "{e}"
        );
    }
}
