//! Colours: a blue–white–red diverging map for signed quantities and the plot palette.

use egui::Color32;

/// Blue (−1) → light grey (0) → red (+1); `t` is clamped to [−1, 1].
pub fn diverging(t: f64) -> Color32 {
    let t = t.clamp(-1.0, 1.0) as f32;
    let (lo, mid, hi) = (
        [33.0, 102.0, 172.0],
        [230.0, 230.0, 230.0],
        [178.0, 24.0, 43.0],
    );
    let (a, b, u) = if t < 0.0 { (mid, lo, -t) } else { (mid, hi, t) };
    let c = |i: usize| (a[i] + (b[i] - a[i]) * u).round() as u8;
    Color32::from_rgb(c(0), c(1), c(2))
}

/// Colours of the plots, chosen for light and dark themes alike.
#[derive(Debug, Clone, Copy)]
pub struct Palette {
    pub branch: Color32,
    pub unstable: Color32,
    pub jump: Color32,
    pub fold: Color32,
    pub marker: Color32,
    pub reference: Color32,
    pub sensing: Color32,
    pub actuation: Color32,
    /// Contact points and forces.
    pub contact: Color32,
}

fn rgb([r, g, b]: [u8; 3]) -> Color32 {
    Color32::from_rgb(r, g, b)
}

impl Default for Palette {
    fn default() -> Self {
        Self {
            branch: rgb(crate::figures::BRANCH_RGB),
            unstable: rgb(crate::figures::UNSTABLE_RGB),
            jump: rgb(crate::figures::JUMP_RGB),
            fold: rgb(crate::figures::FOLD_RGB),
            marker: Color32::from_rgb(44, 160, 44),
            reference: Color32::from_rgb(90, 90, 90),
            sensing: Color32::from_rgba_unmultiplied(44, 160, 44, 90),
            actuation: Color32::from_rgba_unmultiplied(255, 127, 14, 90),
            contact: Color32::from_rgb(20, 130, 140),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diverging_ends_and_middle() {
        assert_eq!(diverging(-1.0), Color32::from_rgb(33, 102, 172));
        assert_eq!(diverging(0.0), Color32::from_rgb(230, 230, 230));
        assert_eq!(diverging(5.0), Color32::from_rgb(178, 24, 43));
    }
}
