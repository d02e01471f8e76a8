//! Fixed-width integers for high-rate telemetry.
//!
//! postcard writes integers as varints, so an `i16` takes 1 to 3 bytes. High-rate messages (the wrist's
//! 500 Hz displacement, wrench and setpoints) use [`Le16`] instead: always 2 bytes, little-endian, so
//! that their worst case is 2 frames on classic CAN rather than 3 (see `busload`).

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// An `i16` that postcard writes as exactly 2 little-endian bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Le16(pub i16);

/// On binary formats (postcard) two little-endian bytes; on human-readable ones (JSON) the plain number.
impl Serialize for Le16 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if s.is_human_readable() {
            self.0.serialize(s)
        } else {
            self.0.to_le_bytes().serialize(s)
        }
    }
}

impl<'de> Deserialize<'de> for Le16 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        if d.is_human_readable() {
            i16::deserialize(d).map(Le16)
        } else {
            <[u8; 2]>::deserialize(d).map(|b| Le16(i16::from_le_bytes(b)))
        }
    }
}

impl MaxSize for Le16 {
    const POSTCARD_MAX_SIZE: usize = 2;
}

impl Le16 {
    /// `value / scale`, rounded and saturated to the i16 range (NaN gives 0).
    pub fn from_scaled(value: f32, scale: f32) -> Le16 {
        let v = value / scale;
        if v.is_nan() {
            return Le16(0);
        }
        // `as` saturates; add 0.5 away from zero to round.
        let rounded = if v >= 0.0 { v + 0.5 } else { v - 0.5 };
        Le16(rounded as i16)
    }

    /// `raw * scale`.
    pub fn scaled(self, scale: f32) -> f32 {
        f32::from(self.0) * scale
    }

    /// Three values at once.
    pub fn vec3_from_scaled(v: [f32; 3], scale: f32) -> [Le16; 3] {
        [
            Le16::from_scaled(v[0], scale),
            Le16::from_scaled(v[1], scale),
            Le16::from_scaled(v[2], scale),
        ]
    }

    /// Three values at once.
    pub fn vec3_scaled(v: [Le16; 3], scale: f32) -> [f32; 3] {
        [v[0].scaled(scale), v[1].scaled(scale), v[2].scaled(scale)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn always_two_bytes() {
        let mut buf = [0u8; 4];
        for v in [0i16, 1, -1, i16::MAX, i16::MIN] {
            let out = postcard::to_slice(&Le16(v), &mut buf).unwrap();
            assert_eq!(out, &v.to_le_bytes());
            assert_eq!(postcard::from_bytes::<Le16>(out).unwrap(), Le16(v));
        }
    }

    #[test]
    fn scaling_rounds_and_saturates() {
        assert_eq!(Le16::from_scaled(0.12345, 1e-4), Le16(1235));
        assert_eq!(Le16::from_scaled(-0.12345, 1e-4), Le16(-1235));
        assert_eq!(Le16::from_scaled(100.0, 1e-4), Le16(i16::MAX));
        assert_eq!(Le16::from_scaled(f32::NAN, 1e-4), Le16(0));
        assert_eq!(Le16::from_scaled(f32::NEG_INFINITY, 1e-4), Le16(i16::MIN));
    }
}
