//! Storage types of grid voxels: scalar or RGB, f32 or f16, and the four-channel f32 voxel of
//! light caches. Sampling always returns f32.

use bytemuck::Pod;
use glam::{Vec3, Vec4};
use half::f16;

/// Values that can be interpolated.
pub trait Lerp: Copy {
    /// `a + (b - a) t`.
    fn lerp(a: Self, b: Self, t: f32) -> Self;
}

impl Lerp for f32 {
    #[inline]
    fn lerp(a: f32, b: f32, t: f32) -> f32 {
        a + (b - a) * t
    }
}

impl Lerp for Vec3 {
    #[inline]
    fn lerp(a: Vec3, b: Vec3, t: f32) -> Vec3 {
        a + (b - a) * t
    }
}

impl Lerp for Vec4 {
    #[inline]
    fn lerp(a: Vec4, b: Vec4, t: f32) -> Vec4 {
        a + (b - a) * t
    }
}

/// A stored voxel.
pub trait Voxel: Pod + PartialEq + Send + Sync + std::fmt::Debug {
    /// The sampled value type (f32, RGB or four channels).
    type Value: Lerp + Send + Sync + std::fmt::Debug;
    /// Channels per value (1, 3 or 4).
    const CHANNELS: usize;
    /// Bytes per channel (4 or 2).
    const CHANNEL_BYTES: usize;
    /// Name in cache file headers.
    const NAME: &'static str;
    /// Decodes.
    fn load(self) -> Self::Value;
    /// Encodes (rounding to f16 where the storage is half).
    fn store(v: Self::Value) -> Self;
    /// The channels of a value (the first `CHANNELS` are used).
    fn channels(v: Self::Value) -> [f32; 4];
}

impl Voxel for f32 {
    type Value = f32;
    const CHANNELS: usize = 1;
    const CHANNEL_BYTES: usize = 4;
    const NAME: &'static str = "f32";
    #[inline]
    fn load(self) -> f32 {
        self
    }
    #[inline]
    fn store(v: f32) -> f32 {
        v
    }
    fn channels(v: f32) -> [f32; 4] {
        [v, 0.0, 0.0, 0.0]
    }
}

impl Voxel for f16 {
    type Value = f32;
    const CHANNELS: usize = 1;
    const CHANNEL_BYTES: usize = 2;
    const NAME: &'static str = "f16";
    #[inline]
    fn load(self) -> f32 {
        self.to_f32()
    }
    #[inline]
    fn store(v: f32) -> f16 {
        f16::from_f32(v)
    }
    fn channels(v: f32) -> [f32; 4] {
        [v, 0.0, 0.0, 0.0]
    }
}

impl Voxel for [f32; 3] {
    type Value = Vec3;
    const CHANNELS: usize = 3;
    const CHANNEL_BYTES: usize = 4;
    const NAME: &'static str = "rgb_f32";
    #[inline]
    fn load(self) -> Vec3 {
        Vec3::from_array(self)
    }
    #[inline]
    fn store(v: Vec3) -> [f32; 3] {
        v.to_array()
    }
    fn channels(v: Vec3) -> [f32; 4] {
        v.extend(0.0).to_array()
    }
}

impl Voxel for [f16; 3] {
    type Value = Vec3;
    const CHANNELS: usize = 3;
    const CHANNEL_BYTES: usize = 2;
    const NAME: &'static str = "rgb_f16";
    #[inline]
    fn load(self) -> Vec3 {
        Vec3::new(self[0].to_f32(), self[1].to_f32(), self[2].to_f32())
    }
    #[inline]
    fn store(v: Vec3) -> [f16; 3] {
        [f16::from_f32(v.x), f16::from_f32(v.y), f16::from_f32(v.z)]
    }
    fn channels(v: Vec3) -> [f32; 4] {
        v.extend(0.0).to_array()
    }
}

/// The voxel of a light cache: four f32 channels (see `integrator::light_cache`).
impl Voxel for [f32; 4] {
    type Value = Vec4;
    const CHANNELS: usize = 4;
    const CHANNEL_BYTES: usize = 4;
    const NAME: &'static str = "rgba_f32";
    #[inline]
    fn load(self) -> Vec4 {
        Vec4::from_array(self)
    }
    #[inline]
    fn store(v: Vec4) -> [f32; 4] {
        v.to_array()
    }
    fn channels(v: Vec4) -> [f32; 4] {
        v.to_array()
    }
}
