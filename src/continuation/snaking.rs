//! Folds that accumulate: a branch that snakes through ever closer folds around one
//! parameter value (each fold one more coil of the rod) never reaches the end of a
//! sweep, and each coil needs a finer grid. Arclength continuation recognises the
//! pattern from the located folds and stops with an event instead of running for
//! minutes.

use super::branch::{Event, EventKind};

/// Consecutive fold spacings, each smaller than the one before, that make the pattern.
pub const SHRINKING_SPACINGS: usize = 10;
/// The folds of the pattern lie within this fraction of the sweep's range.
pub const SPREAD: f64 = 0.01;

/// Where the folds accumulate, if the pattern goes on: 11 folds suggest it, they do not
/// prove it (a run of damped folds that then leaves would stop a sweep too; the flag
/// `--through-accumulating-folds` follows such a branch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accumulation {
    /// The last two folds: the limit lies between them when the folds close in on it
    /// from both sides, as they alternate.
    pub between: (f64, f64),
    /// The last spacing over the one before it.
    pub ratio: f64,
    /// The spread of the folds of the pattern.
    pub spread: f64,
}

/// The pattern in `events` (a branch's events in order), for a sweep over `range`
/// (|to − from|): the last `SHRINKING_SPACINGS` + 1 located folds, with no unlocated
/// one among them, each spacing smaller than the one before and all within
/// `SPREAD`·range.
pub fn accumulating_folds(events: &[Event], range: f64) -> Option<Accumulation> {
    let run = SHRINKING_SPACINGS + 1;
    let mut folds: Vec<f64> = Vec::with_capacity(run);
    for e in events.iter().rev() {
        match e.kind {
            EventKind::Fold => folds.push(e.value),
            EventKind::FoldNotLocated => return None,
            _ => {}
        }
        if folds.len() == run {
            break;
        }
    }
    if folds.len() < run {
        return None;
    }
    folds.reverse();
    let spacings: Vec<f64> = folds.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let shrinking = spacings.windows(2).all(|w| w[1] < w[0]);
    let lo = folds.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = folds.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let spread = hi - lo;
    // (a NaN spread or range is not within)
    let within = spread < SPREAD * range;
    if !shrinking || !within {
        return None;
    }
    let [.., a, b] = folds.as_slice() else {
        return None;
    };
    let [.., s0, s1] = spacings.as_slice() else {
        return None;
    };
    Some(Accumulation {
        between: (*a, *b),
        ratio: s1 / s0,
        spread,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folds(values: &[f64]) -> Vec<Event> {
        values
            .iter()
            .enumerate()
            .map(|(index, &value)| Event {
                kind: EventKind::Fold,
                value,
                kappa0: 0.0,
                tip_y: 0.0,
                index,
                note: String::new(),
                left: None,
            })
            .collect()
    }

    /// f_k = L + (−1)^k c / k: folds closing in on L from both sides, algebraically,
    /// as the snaking branch's do (spacing ratios 0.85 … 0.97).
    fn algebraic(limit: f64, c: f64, from: usize, to: usize) -> Vec<f64> {
        (from..to)
            .map(|k| limit + if k % 2 == 0 { c } else { -c } / k as f64)
            .collect()
    }

    #[test]
    fn folds_closing_in_on_a_value_accumulate_between_the_last_two() {
        let f = algebraic(-2.6954, 0.05, 5, 60);
        let acc = accumulating_folds(&folds(&f), 3.5).expect("accumulating");
        let (a, b) = acc.between;
        assert!(a.min(b) < -2.6954 && -2.6954 < a.max(b), "{acc:?}");
        assert!(acc.ratio > 0.9 && acc.ratio < 1.0, "{acc:?}");
        assert!(acc.spread < 0.035);
        // only the last 11 count: an irregular start (a spacing that grows) does not
        // hide the pattern after it
        let mut g = vec![-3.3, -2.5, -3.1];
        g.extend(algebraic(-2.6954, 0.05, 5, 60));
        assert_eq!(accumulating_folds(&folds(&g), 3.5), Some(acc));
    }

    #[test]
    fn too_few_too_wide_or_not_shrinking_folds_do_not() {
        // ten folds only
        let f = algebraic(-2.6954, 0.001, 50, 60);
        assert_eq!(accumulating_folds(&folds(&f), 3.5), None);
        // shrinking, but spread over more than 1 % of the range
        let f = algebraic(-2.6954, 0.5, 5, 20);
        assert_eq!(accumulating_folds(&folds(&f), 3.5), None);
        // snaking between two fixed values (equal spacings), as homoclinic snaking does
        let f: Vec<f64> = (0..30)
            .map(|k| if k % 2 == 0 { -2.69 } else { -2.70 })
            .collect();
        assert_eq!(accumulating_folds(&folds(&f), 3.5), None);
        // one spacing that grows breaks the pattern
        let mut f = algebraic(-2.6954, 0.05, 5, 60);
        let last = f.len() - 1;
        f[last] = f[last - 1] + 2.0 * (f[last - 1] - f[last - 2]);
        assert_eq!(accumulating_folds(&folds(&f), 3.5), None);
        // an unlocated fold among them
        let mut events = folds(&algebraic(-2.6954, 0.05, 5, 60));
        let k = events.len() - 4;
        events[k].kind = EventKind::FoldNotLocated;
        assert_eq!(accumulating_folds(&events, 3.5), None);
    }
}
