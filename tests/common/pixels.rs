//! Pixel classification shared by the renderer and window tests.

/// A colour on the curvature map (view::diverging) at least a fifth of the way from its
/// grey middle (230, 230, 230) to the blue (33, 102, 172) or red (178, 24, 43) end.
pub fn on_colour_map([r, g, b, _]: [u8; 4]) -> bool {
    let (r, g, b) = (r as f64, g as f64, b as f64);
    let near = |u: f64, p: [f64; 3]| {
        (0.2..=1.05).contains(&u)
            && (r - p[0]).abs() < 12.0
            && (g - p[1]).abs() < 12.0
            && (b - p[2]).abs() < 12.0
    };
    let blue = (230.0 - r) / 197.0;
    let red = (230.0 - g) / 206.0;
    near(
        blue,
        [
            230.0 - 197.0 * blue,
            230.0 - 128.0 * blue,
            230.0 - 58.0 * blue,
        ],
    ) || near(
        red,
        [230.0 - 52.0 * red, 230.0 - 206.0 * red, 230.0 - 187.0 * red],
    )
}
