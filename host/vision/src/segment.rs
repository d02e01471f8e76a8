//! Colour segmentation in HSV space (paper, section III: HSV is chosen for its robustness to lighting).
//!
//! The belt is scarlet (about RGB 255, 36, 0; hue 8.5 deg). Its hue sits next to the 0/360 deg wrap, so a
//! hue range may wrap: `hue_min_deg > hue_max_deg` means [hue_min, 360) U [0, hue_max].

/// A colour in HSV: hue in degrees [0, 360), saturation and value in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hsv {
    /// Hue, degrees in [0, 360).
    pub hue_deg: f64,
    /// Saturation (max - min) / max, in [0, 1].
    pub saturation: f64,
    /// Value max / 255, in [0, 1].
    pub value: f64,
}

/// The hexcone RGB -> HSV map (Smith 1978): V = max, S = (max - min) / max, and H = 60 deg times the
/// position of the dominant channel's sector, (G - B) / (max - min) mod 6 for red, (B - R) / (max - min) + 2
/// for green, (R - G) / (max - min) + 4 for blue. Grey (max = min) has hue 0 and saturation 0.
pub fn rgb_to_hsv(rgb: [u8; 3]) -> Hsv {
    let [r, g, b] = rgb.map(|c| f64::from(c) / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let delta = max - min;
    let hue_sector = if delta <= 0.0 {
        0.0
    } else if max == r {
        ((g - b) / delta).rem_euclid(6.0)
    } else if max == g {
        (b - r) / delta + 2.0
    } else {
        (r - g) / delta + 4.0
    };
    Hsv {
        hue_deg: (60.0 * hue_sector).rem_euclid(360.0),
        saturation: if max > 0.0 { delta / max } else { 0.0 },
        value: max,
    }
}

/// Errors in a colour range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SegmentError {
    /// A bound is outside its domain or not finite.
    #[error("HSV range: {name} = {value} is outside {domain}")]
    BadBound {
        /// Which bound.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Its domain.
        domain: &'static str,
    },
}

/// An HSV box: a hue interval (wrapping through 0 deg when `hue_min_deg > hue_max_deg`) and lower bounds on
/// saturation and value (the floor is grey, low saturation; shadows are dark, low value).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HsvRange {
    /// Lower hue bound, degrees in [0, 360].
    pub hue_min_deg: f64,
    /// Upper hue bound, degrees in [0, 360].
    pub hue_max_deg: f64,
    /// Minimum saturation in [0, 1].
    pub saturation_min: f64,
    /// Minimum value in [0, 1].
    pub value_min: f64,
}

impl HsvRange {
    /// The scarlet belt under indoor lighting: hue 340..25 deg (wrapping), saturation >= 0.45, value >= 0.12.
    /// Measured on the synthetic scenes' lighting set (gain 0.35..1.5, warm and cool white) and checked in
    /// the tests below; orange (hue 30 deg and up) and the grey floor fall outside.
    pub fn scarlet() -> Self {
        Self {
            hue_min_deg: 340.0,
            hue_max_deg: 25.0,
            saturation_min: 0.45,
            value_min: 0.12,
        }
    }

    /// Checks that every bound is finite and in its domain.
    pub fn validate(&self) -> Result<(), SegmentError> {
        let checks = [
            ("hue_min_deg", self.hue_min_deg, 0.0, 360.0, "[0, 360] deg"),
            ("hue_max_deg", self.hue_max_deg, 0.0, 360.0, "[0, 360] deg"),
            ("saturation_min", self.saturation_min, 0.0, 1.0, "[0, 1]"),
            ("value_min", self.value_min, 0.0, 1.0, "[0, 1]"),
        ];
        for (name, value, lo, hi, domain) in checks {
            if !(value.is_finite() && (lo..=hi).contains(&value)) {
                return Err(SegmentError::BadBound {
                    name,
                    value,
                    domain,
                });
            }
        }
        Ok(())
    }

    /// Whether a hue (degrees) is in the hue interval, wrapping through 0 deg when min > max.
    pub fn contains_hue(&self, hue_deg: f64) -> bool {
        if self.hue_min_deg <= self.hue_max_deg {
            (self.hue_min_deg..=self.hue_max_deg).contains(&hue_deg)
        } else {
            hue_deg >= self.hue_min_deg || hue_deg <= self.hue_max_deg
        }
    }

    /// Whether a colour is in the box. Value and saturation are tested first in integers (V = max / 255,
    /// S >= s_min <=> max - min >= s_min max), so grey and dark pixels skip the hue computation.
    pub fn contains(&self, rgb: [u8; 3]) -> bool {
        let max = f64::from(rgb[0].max(rgb[1]).max(rgb[2]));
        let min = f64::from(rgb[0].min(rgb[1]).min(rgb[2]));
        if max < self.value_min * 255.0 || max - min < self.saturation_min * max {
            return false;
        }
        let hsv = rgb_to_hsv(rgb);
        hsv.saturation >= self.saturation_min
            && hsv.value >= self.value_min
            && self.contains_hue(hsv.hue_deg)
    }
}

/// An [`HsvRange`] prepared for classifying many pixels: its value and saturation bounds as integer
/// thresholds on the channels (V >= v_min <=> max >= ceil(255 v_min); S >= s_min <=> max - min >=
/// the smallest integer d with d >= s_min max, tabulated for each max), so that the grey and dark pixels,
/// most of a frame, are rejected with two integer comparisons; the rest go through
/// [`HsvRange::contains`]. It decides exactly as [`HsvRange::contains`] (checked for every 8-bit colour in
/// the tests).
#[derive(Debug, Clone, PartialEq)]
pub struct HsvClassifier {
    range: HsvRange,
    max_min: u16,
    delta_min: [u16; 256],
}

impl HsvClassifier {
    /// Prepares a (validated) range.
    pub fn new(range: HsvRange) -> Result<Self, SegmentError> {
        range.validate()?;
        // The same floating-point expressions as in `HsvRange::contains`, solved for the integer bound.
        let max_min = (0..=255u16)
            .find(|&m| f64::from(m) >= range.value_min * 255.0)
            .unwrap_or(256);
        let delta_min = std::array::from_fn(|max| {
            (0..=255u16)
                .find(|&d| f64::from(d) >= range.saturation_min * max as f64)
                .unwrap_or(256)
        });
        Ok(Self {
            range,
            max_min,
            delta_min,
        })
    }

    /// The range.
    pub fn range(&self) -> &HsvRange {
        &self.range
    }

    /// Whether a colour is in the box (exactly [`HsvRange::contains`]).
    pub fn contains(&self, rgb: [u8; 3]) -> bool {
        let max = rgb[0].max(rgb[1]).max(rgb[2]);
        let min = rgb[0].min(rgb[1]).min(rgb[2]);
        u16::from(max) >= self.max_min
            && u16::from(max - min) >= self.delta_min[usize::from(max)]
            && self.range.contains(rgb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn primaries_and_wrap() {
        assert_relative_eq!(rgb_to_hsv([255, 0, 0]).hue_deg, 0.0);
        assert_relative_eq!(rgb_to_hsv([0, 255, 0]).hue_deg, 120.0);
        assert_relative_eq!(rgb_to_hsv([0, 0, 255]).hue_deg, 240.0);
        assert_relative_eq!(rgb_to_hsv([255, 0, 51]).hue_deg, 348.0);
        let scarlet = rgb_to_hsv([255, 36, 0]);
        assert_relative_eq!(scarlet.hue_deg, 60.0 * 36.0 / 255.0, epsilon = 1e-12);
        assert_relative_eq!(scarlet.saturation, 1.0);
        let grey = rgb_to_hsv([128, 128, 128]);
        assert_eq!((grey.hue_deg, grey.saturation), (0.0, 0.0));
    }

    #[test]
    fn wrapping_range_takes_both_sides_of_zero() {
        let r = HsvRange::scarlet();
        assert!(r.contains_hue(350.0) && r.contains_hue(0.0) && r.contains_hue(10.0));
        assert!(!r.contains_hue(180.0) && !r.contains_hue(30.0) && !r.contains_hue(330.0));
        let plain = HsvRange {
            hue_min_deg: 100.0,
            hue_max_deg: 140.0,
            ..r
        };
        assert!(plain.contains_hue(120.0) && !plain.contains_hue(10.0));
    }

    #[test]
    fn scarlet_under_lighting_changes_and_not_the_rest() {
        let r = HsvRange::scarlet();
        // Scarlet through dim, bright (clipped), warm and cool light, and a magenta-leaning red across 0 deg.
        for rgb in [
            [255, 36, 0],
            [90, 14, 2],
            [40, 6, 3],
            [255, 80, 30],
            [200, 30, 40],
            [230, 20, 60],
        ] {
            assert!(r.contains(rgb), "{rgb:?} {:?}", rgb_to_hsv(rgb));
        }
        // Grey floor, orange, steel, skin-like, dark shadow.
        for rgb in [
            [140, 140, 140],
            [255, 140, 0],
            [90, 95, 105],
            [225, 180, 150],
            [20, 3, 1],
        ] {
            assert!(!r.contains(rgb), "{rgb:?} {:?}", rgb_to_hsv(rgb));
        }
    }

    #[test]
    fn bad_bounds_are_named() {
        let r = HsvRange {
            saturation_min: 1.5,
            ..HsvRange::scarlet()
        };
        assert!(r
            .validate()
            .unwrap_err()
            .to_string()
            .contains("saturation_min"));
        let r = HsvRange {
            hue_min_deg: f64::NAN,
            ..HsvRange::scarlet()
        };
        assert!(r.validate().is_err());
    }

    #[test]
    fn classifier_decides_as_the_range_for_every_colour() {
        let ranges = [
            HsvRange::scarlet(),
            HsvRange {
                hue_min_deg: 90.0,
                hue_max_deg: 150.0,
                saturation_min: 0.3333,
                value_min: 0.5,
            },
        ];
        for range in ranges {
            let fast = HsvClassifier::new(range).unwrap();
            let mut inside = 0usize;
            for c in 0..1u32 << 24 {
                let rgb = [(c >> 16) as u8, (c >> 8) as u8, c as u8];
                let want = range.contains(rgb);
                assert_eq!(fast.contains(rgb), want, "{rgb:?} in {range:?}");
                inside += usize::from(want);
            }
            assert!(inside > 10_000, "{range:?} holds only {inside} colours");
        }
        assert!(HsvClassifier::new(HsvRange {
            value_min: 2.0,
            ..HsvRange::scarlet()
        })
        .is_err());
    }

    proptest! {
        /// Scaling every channel by the same gain (a brighter or dimmer light) keeps hue and saturation,
        /// up to the 8-bit rounding.
        #[test]
        fn hue_invariant_to_light_gain(r in 150u8..=255, g in 0u8..=255, b in 0u8..=255, gain in 0.3..1.0f64) {
            let a = rgb_to_hsv([r, g, b]);
            let scaled = [r, g, b].map(|c| (f64::from(c) * gain).round() as u8);
            let s = rgb_to_hsv(scaled);
            prop_assume!(a.saturation > 0.5);
            let dh = (a.hue_deg - s.hue_deg + 180.0).rem_euclid(360.0) - 180.0;
            prop_assert!(dh.abs() < 6.0, "hue {} -> {}", a.hue_deg, s.hue_deg);
            prop_assert!((a.value * gain - s.value).abs() < 0.01);
        }
    }
}
