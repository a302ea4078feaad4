//! `[render] reference_lights`: how the Monte Carlo reference
//! ([`crate::integrator::reference`]) reaches lights from a scattering point inside a medium.
//!
//! - `"connect"` (the default): next-event estimation through the renderer's light connection
//!   ([`crate::integrator::light_connection`]), the model the fast path uses, so the reference
//!   checks the march and the dipole against the same light model.
//! - `"hit"`: no light connection from inside any medium. The path goes on by phase sampling,
//!   reflects or refracts at the boundary, and adds a light only where, outside, it hits an
//!   area light or leaves to the environment light (Mitsuba 3's `volpath` behind a smooth
//!   dielectric). Unbiased by construction whatever the boundary does to the light, so it
//!   checks the connection itself; delta lights (point, directional) cannot be hit and light
//!   no medium in this mode.
//!
//! Only the reference reads it; `translucent render` refuses `"hit"` with the fast integrator.

/// How the reference integrator lights scattering points inside media (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceLights {
    /// Next-event estimation through the shared light connection.
    #[default]
    Connect,
    /// No connection from media: lights count where the path hits them.
    Hit,
}

impl ReferenceLights {
    /// The value as the scene file, the command line and the EXR header write it.
    pub fn name(self) -> &'static str {
        match self {
            ReferenceLights::Connect => "connect",
            ReferenceLights::Hit => "hit",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_serde_names() {
        for v in [ReferenceLights::Connect, ReferenceLights::Hit] {
            let text = serde_json::to_string(&v).unwrap();
            assert_eq!(text, format!("\"{}\"", v.name()));
        }
    }
}
