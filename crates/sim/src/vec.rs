//! Small f32 vector helpers.

/// A point or vector (x, y, z).
pub type V3 = [f32; 3];

/// a - b.
#[inline]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// a + b.
#[inline]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// a * s.
#[inline]
pub fn scale(a: V3, s: f32) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// The dot product.
#[inline]
pub fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// The cross product a × b.
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// The Euclidean length.
#[inline]
pub fn norm(a: V3) -> f32 {
    dot(a, a).sqrt()
}
/// a scaled to unit length (zero stays zero).
#[inline]
pub fn normalize(a: V3) -> V3 {
    let l = norm(a);
    if l > 0.0 {
        scale(a, 1.0 / l)
    } else {
        [0.0; 3]
    }
}

/// arccos to float precision without the libm call (Abramowitz and Stegun 4.4.46:
/// |error| <= 2e-8 rad on [0, 1], mirrored for negative arguments).
#[inline]
pub fn acos(x: f32) -> f32 {
    let x = x.clamp(-1.0, 1.0);
    let a = x.abs();
    let p = std::f32::consts::FRAC_PI_2
        + a * (-0.214_598_8
            + a * (0.088_978_99
                + a * (-0.050_174_3
                    + a * (0.030_891_88
                        + a * (-0.017_088_1 + a * (0.006_670_09 + a * (-0.001_262_491)))))));
    let r = (1.0 - a).sqrt() * p;
    if x >= 0.0 {
        r
    } else {
        std::f32::consts::PI - r
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn fast_acos_matches_libm() {
        let mut worst = 0.0f32;
        for i in 0..=20_000 {
            let x = -1.0 + i as f32 / 10_000.0;
            worst = worst.max((super::acos(x) - x.acos()).abs());
        }
        assert!(worst < 1e-6, "{worst}");
    }
}
