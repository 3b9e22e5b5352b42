//! Stability along a branch without an eigen-decomposition at every point. A full
//! decomposition sets a reference; while a Bauer–Fike bound proves that no other
//! eigenvalue can have crossed the axis, only the rightmost one (or pair) and up to two
//! more near the axis are followed, and the count and the leading real part come from
//! them. Three routes find the followed subspace, the first that meets its tolerances
//! and passes the checks below being taken (the argument holds for any orthonormal
//! subspace, whichever route found it): Rayleigh–Ritz on the sum of the last few
//! points' subspaces (no factorisation: along a smooth branch their extrapolation lies
//! in that sum), where that falls short with one Davidson step added, its residuals
//! preconditioned by the last factorisation kept (`corrected`);
//! shift-and-invert subspace iteration from the last point's subspace with Rayleigh–Ritz
//! in closed form when at most two are followed; a block Krylov space of the same
//! operator and Rayleigh–Ritz on it.
//!
//! The argument, for S = S_ref + E with S_ref = U B U⁻¹ (B block diagonal with normal
//! 1×1 and 2×2 blocks): S is similar to B + U⁻¹EU, so by Bauer–Fike every eigenvalue of
//! S lies within r = ‖U⁻¹EU‖₂ of one of S_ref, and each connected union of such discs
//! keeps its count along S_ref + tE. The followed ("watched") eigenvalues are more than
//! 2r from the others, and every other one is more than r from the axis, so S has
//! exactly as many eigenvalues near the watched ones as were watched, the others keep
//! their side of the axis, and the watched ones are the Ritz values of an invariant
//! subspace whose residual is folded into r.
//!
//! Where one radius for all would be too large, the blocks of Y = U⁻¹EU serve instead,
//! split into the watched coordinates I and the others J (`separated`): an eigenvalue λ
//! of B + Y more than ‖Y_JJ‖ from the others' σ(B_J) is one of the Schur complement
//! B_I + Y_II + Y_IJ (λ − B_J − Y_JJ)⁻¹ Y_JI, so it lies within
//! ‖Y_II‖ + ‖Y_IJ‖‖Y_JI‖ / (d_J(λ) − ‖Y_JJ‖) of σ(B_I) (d_J the distance to σ(B_J); B_I
//! and B_J are normal). Where the two discs' radii r* < r** of that inequality exist
//! (r the distance to σ(B_I), g − r a lower bound of the distance to σ(B_J), g the
//! least distance between the two groups), no eigenvalue lies
//! between them, so exactly as many as were watched lie within r* of the watched ones,
//! and every other one lies within ‖Y_JJ‖ + ‖Y_IJ‖‖Y_JI‖ / (r** − ‖Y_II‖) of σ(B_J); both
//! hold along tY for t ∈ [0, 1], whose bounds are smaller. Along the bench path Y_IJ
//! carries most of ‖Y‖₂ and Y_JI little, so the watched discs are about a third of the
//! plain radius, and a reference lasts about 600 points instead of 370.
//!
//! The radius at most points is κ₂(U)·‖E‖₂, with ‖E‖₂ bounded from above by the smaller
//! of ‖E‖_F and √(‖E‖₁‖E‖∞) (from the two points' affine forms where S has one,
//! `affine`, else from the matrices) and κ₂(U) from U's singular values with 1 % to
//! spare. Where neither argument holds, the point becomes an anchor S_a:
//! ‖U⁻¹(S_a − S_ref)U‖₂ and its blocks are bounded through an approximate inverse of U
//! with every rounding error counted (`eigenbasis`), and later points use those bounds
//! plus κ₂(U)·‖S − S_a‖₂ in each. Along the bench path the whole is 2.2 times tighter
//! than κ₂(U)·‖E‖₂, so a reference lasts about twice as long for a few products per
//! anchor. Each argument is used only where it still holds with every bound taken
//! 1 / `MARGIN` larger; an anchor is set only where its own bounds (with the defect)
//! leave at least 1 − `ANCHOR_ROOM` of a fresh reference's room for the points after
//! it. A full decomposition also comes at least every `FULL_EVERY` points.
//!
//! S at a point may come in factored form (`interior`): the products are then those of
//! the exact operator of the stored factors, which the affine bound covers as well, and
//! the matrix is written only where a factorisation, an anchor, a full decomposition or
//! the matrices' own bound needs it.
//!
//! Proven by those bounds: the count of the unfollowed eigenvalues and that none of them
//! passes the followed lead. Judged, not proven: the side of the axis of each followed
//! eigenvalue, from its Ritz value and twice the rounding floor plus the conditioning
//! times the Ritz residual (the Ritz values are exact for S − R Vᵀ, not for S); an
//! eigenvalue that close to the axis sends the point to a full decomposition.

use super::affine::AffinePoint;
use super::dense::Lu;
use super::eigenbasis::{Eigenbasis, Split, gamma};
use super::interior::{Factored, Interior, matrix_of, storage_for};
use super::stability::{Stability, constrained, count_tol, summarize};
use crate::spectral::kernels::{dot, mat_vec_into, wide_or_portable};
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{Mat, Par};

/// Besides the rightmost block, at most this many blocks nearest the axis are followed
/// (at most six eigenvalues in all).
const EXTRA_WATCHED: usize = 2;
/// A full decomposition at least every this many classifications: a refresh of the
/// reference that does not wait for the bound to run out.
pub const FULL_EVERY: usize = 1000;
/// A new anchor (the bound renewed in the reference's eigenbasis) is set only where its
/// own bounds, with the reference's defect, leave at least 1 − this of the room a fresh
/// reference has; otherwise the point is decomposed in full (measured with one disc for
/// all: 0.95 cost the fewest instructions on the bench path, 0.6 the most; with the
/// split bounds 0.85 cost 4 % more than 0.95, 816 M against 782 M instructions).
const ANCHOR_ROOM: f64 = 0.95;
/// Each argument must still hold with its bounds taken 1 / this larger (the bounds are
/// already upper bounds; this leaves room for rounding): for one disc for all, its
/// radius may use at most this fraction of what the argument allows.
const MARGIN: f64 = 0.9;
/// Largest Krylov space built at one point.
const MAX_KRYLOV: usize = 32;
/// Shift-and-invert steps of plain subspace iteration tried before the Krylov space.
const SUBSPACE_STEPS: usize = 3;
/// Rayleigh–Ritz on the sum of the watched subspaces of the last this many points is
/// tried first (with at least `HISTORY_MIN` of them): along a smooth branch the new
/// subspace is close to their polynomial extrapolation, which lies in that sum.
const HISTORY: usize = 4;
/// Fewer subspaces than this (just after a full decomposition) are not tried.
const HISTORY_MIN: usize = 3;
/// The leading block's residual that route must reach, as a fraction of the Krylov
/// route's: its Ritz vectors go into the next points' spaces, and the extrapolation
/// carries their errors forward, so an acceptance at the Krylov route's own tolerance
/// settles just below it and its leading values drift to 1.8e-8 relative of a full
/// decomposition's on the bench path. (Session 21 measured 4.3e-9 at a quarter, 6.3e-9
/// at 0.35 and 8.9e-9 at 0.5, N = 128, 1601 points, two sweeps.) Point by point the
/// lead's residual from this route grows smoothly after each refresh, from about 0.01
/// of the tolerance to 0.35 in ten points or so: the errors carried forward, which one
/// Davidson step (`corrected`) removes. Over 1601 points in both directions the worst
/// leading deviation from a full decomposition is 6.6e-9 with the step and 8.9e-9
/// without it (N = 128; 4.5e-10 and 4.8e-10 at N = 64).
const HISTORY_LEAD: f64 = 0.35;
/// Inverse iteration steps on a small Rayleigh quotient (`nearest_real`): the shift is
/// the last point's value, so each step gains the ratio of its distance to the sought
/// eigenvalue and to the next one, typically 10⁻³ or less.
const INVERSE_STEPS: usize = 8;
/// The leading Ritz value has settled when its error estimated from two steps is below
/// this (relative).
const SETTLED: f64 = 1e-12;
/// The leading value is judged from subspace iteration only where it converges at least
/// this fast.
const MAX_RATE: f64 = 0.5;
/// Matrices from this size up are reduced to Schur form by faer's multishift QR with
/// aggressive early deflation, smaller ones by its double-shift QR (faer's default
/// switch is at 75): at N = 64 (63 × 63) the full decompositions on the bench path cost
/// 32.5 M instructions less (58.3 M against 90.8 M for six); the Rayleigh quotients,
/// at most 32 × 32, stay with the double-shift QR.
const SCHUR_BLOCKING: usize = 40;
/// S V is formed from S K by the Ritz vectors' own column operations unless
/// orthonormalising them divides the columns by more than this in all (which would grow
/// S K's rounding by up to as much); then it is formed anew.
const MAX_GROWTH: f64 = 4.0;

/// How many classifications were full decompositions and how many were followed.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct TrackingCounts {
    pub full: usize,
    pub followed: usize,
    /// Followed points whose subspace came from plain subspace iteration (closed-form
    /// Rayleigh–Ritz on one or two vectors) without building the Krylov space.
    pub by_subspace_iteration: usize,
    /// Followed points whose subspace came from Rayleigh–Ritz on the last points'
    /// watched subspaces, with no new factorisation (`by_correction` of them with one
    /// step through the factorisation kept).
    pub by_history: usize,
    /// Points where the bounds had run out (neither argument held) and were renewed in the reference's
    /// eigenbasis (‖U⁻¹(S − S_ref)U‖₂) rather than the reference dropped (the point
    /// itself may still go to a full decomposition if following it fails).
    pub anchors: usize,
    /// Of the `by_history` points, those where Rayleigh–Ritz on the last points'
    /// subspaces fell short and one Davidson step (preconditioned by the last
    /// factorisation kept) brought it within its tolerances.
    pub by_correction: usize,
    /// Points given in factored form (`classify_factored`) whose matrix had to be
    /// written out (for a factorisation, an anchor, a full decomposition, or ‖S − S_a‖₂
    /// from the matrices).
    pub written: usize,
}

/// Classifies the equilibria of one branch in order, reusing what the last one learnt.
/// Any sequence of Jacobians is classified correctly: where the bound does not hold, the
/// tracker decomposes in full.
#[derive(Default)]
pub struct StabilityTracker {
    reference: Option<Reference>,
    /// Storage for the factorisation of S − σI.
    lu: Option<Lu>,
    /// Storage for the next point's S (the last followed point's, or the reference's
    /// that a full decomposition replaced).
    spare: Option<Mat<f64>>,
    pub counts: TrackingCounts,
}

impl std::fmt::Debug for StabilityTracker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "StabilityTracker({:?})", self.counts)
    }
}

/// What a full decomposition leaves for the points after it.
struct Reference {
    s: Mat<f64>,
    /// κ₂ of the (column-normalised) eigenvector matrix, 1 % to spare.
    kappa: f64,
    /// ‖F‖₂ bound for S_ref = U B U⁻¹ + F: the computed decomposition's own error.
    defect: f64,
    /// Where the others are: their smallest |Re λ| and their least distance from the
    /// watched ones.
    apart: Apart,
    /// The watched eigenvalues' columns of U (the index set I of the split bound).
    watched_cols: Vec<usize>,
    /// Unstable eigenvalues among the others (they cannot change side while the radii hold).
    others_unstable: usize,
    /// The largest real part among the others.
    others_right: f64,
    /// The others themselves (both members of each pair): how fast subspace iteration
    /// converges depends on the nearest of them to the shift.
    others: Vec<(f64, f64)>,
    /// The watched eigenvalues at the reference (both members of each pair).
    watched: Vec<(f64, f64)>,
    /// Spectral radius at the reference (the count's tolerance).
    radius: f64,
    /// The watched invariant subspace at the last point (orthonormal, m × p) and its
    /// Ritz values.
    basis: Mat<f64>,
    ritz: Vec<(f64, f64)>,
    /// The watched subspaces of the points before the last (newest first, at most
    /// `HISTORY` − 1).
    history: Vec<Mat<f64>>,
    since: usize,
    /// The (column-normalised) eigenvectors U of S_ref = U B U⁻¹ + F, inverted at the
    /// first anchor.
    eigenbasis: Eigenbasis,
    /// The last anchor: a point S_a with ‖U⁻¹(S_a − S_ref)U‖₂ and its blocks bounded, so
    /// that for later points each is at most that + κ₂(U)‖S − S_a‖₂ (the reference itself, with 0,
    /// until the bounds run out).
    anchor: Option<Anchor>,
    /// S_ref's affine form, where it has one.
    point: Option<AffinePoint>,
}

/// A point where the perturbation was bounded in the reference's eigenbasis.
struct Anchor {
    s: Mat<f64>,
    /// Upper bounds of ‖U⁻¹(S_a − S_ref)U‖₂ and of its blocks.
    moved: Split,
    /// S_a's affine form, where it has one.
    point: Option<AffinePoint>,
}

impl StabilityTracker {
    /// Stability of the equilibrium whose full Jacobian (boundary rows first and last) is
    /// `j`; `None` when the eigen solver fails or the constraints are degenerate.
    pub fn classify(&mut self, j: &Mat<f64>) -> Option<Stability> {
        let s = constrained(j)?;
        self.classify_interior(Interior::from_matrix(s), None)
    }

    /// `classify` for an interior operator S ((N − 1) × (N − 1)) that `fill` writes into
    /// storage the tracker keeps between points, returning false when S cannot be formed
    /// (then `None`), and S's affine form where it has one (`System::
    /// interior_operator_and_point`): between two points of one such form ‖S − S′‖₂ is
    /// bounded without a pass over the two matrices.
    pub fn classify_with(
        &mut self,
        m: usize,
        fill: impl FnOnce(&mut Mat<f64>) -> (bool, Option<AffinePoint>),
    ) -> Option<Stability> {
        let mut s = storage_for(m, self.spare.take());
        let (written, point) = fill(&mut s);
        if !written {
            self.spare = Some(s);
            return None;
        }
        self.classify_interior(Interior::from_matrix(s), point)
    }

    /// `classify` for S in factored form (`System::interior_factored`), with its affine
    /// form: S is written out only where a factorisation, a full decomposition, an
    /// anchor or ‖S − S_a‖₂ from the matrices (no affine form at the anchor) needs the
    /// matrix (about 3 % of the points along the bench path), the products coming from
    /// the factors everywhere else.
    pub fn classify_factored(
        &mut self,
        form: Factored<'_>,
        point: AffinePoint,
    ) -> Option<Stability> {
        let s = Interior::factored(form, self.spare.take());
        self.classify_interior(s, Some(point))
    }

    fn classify_interior(
        &mut self,
        mut s: Interior<'_>,
        point: Option<AffinePoint>,
    ) -> Option<Stability> {
        let followed = self.try_follow(&mut s, point.as_ref());
        // (a point with a value that is not finite leaves the reference as it was)
        let full = followed.is_none() && s.matrix().is_some();
        self.counts.written += usize::from(s.written_lazily());
        if !full {
            self.counts.followed += usize::from(followed.is_some());
            self.spare = Some(s.into_storage());
            return followed;
        }
        self.counts.full += 1;
        if let Some(old) = self.reference.take() {
            self.spare = Some(old.s);
        }
        self.full(s.into_storage(), point)
    }

    fn try_follow(
        &mut self,
        s: &mut Interior<'_>,
        point: Option<&AffinePoint>,
    ) -> Option<Stability> {
        let m = s.dim();
        let reference = self.reference.as_mut()?;
        if reference.s.nrows() != m || reference.since + 1 >= FULL_EVERY {
            return None;
        }
        let mut room = reference.room(s, point)?;
        // the radii before the followed subspace's residual
        let mut base = reference.radii(room.moved, reference.kappa * room.e);
        if base.is_none() {
            // the bound has run out: renew it here in the eigenbasis, if that leaves
            // enough room, before giving up on the reference
            let written = s.matrix()?;
            let moved = reference.eigenbasis.similar_split(
                written,
                &reference.s,
                &reference.watched_cols,
            )?;
            let spare = (1.0 - ANCHOR_ROOM) * reference.room_for(Split::default());
            // (no radii: the anchor would leave too little room)
            reference.radii(moved, reference.kappa * reference.defect + spare)?;
            let mut at = storage_for(m, reference.anchor.take().map(|old| old.s));
            at.copy_from(written);
            reference.anchor = Some(Anchor {
                s: at,
                moved,
                point: point.cloned(),
            });
            self.counts.anchors += 1;
            room = reference.room(s, point)?;
            base = reference.radii(room.moved, reference.kappa * room.e);
        }
        let reference = &*reference;
        let floor = room.floor;
        let tols = Tolerances {
            // the subspace's residual only widens the discs: a small part of the room left
            subspace: (1e-3 * (reference.room_for(room.moved) / reference.kappa - room.e))
                .max(floor),
            lead: floor,
        };
        // the subspaces of the last points first, corrected once where they fall short:
        // no new factorisation where that suffices
        let mut found = None;
        if let Some(space) = history_space(s, reference) {
            if passes_history(&space.found, tols) {
                found = judge(reference, room, &space.found).map(|st| (st, space.found));
            } else if let Some(lu) = self.lu.as_mut().filter(|lu| lu.dim() == m) {
                found = corrected(s, &reference.ritz, space, lu)
                    .filter(|f| passes_history(f, tols))
                    .and_then(|f| Some((judge(reference, room, &f)?, f)));
                self.counts.by_correction += usize::from(found.is_some());
            }
        }
        if found.is_none() {
            // (S written before the factorisation's storage is touched: a point whose
            // values are not finite leaves it as it was)
            s.matrix()?;
            let mut lu = match self.lu.take() {
                Some(lu) if lu.dim() == m => lu,
                _ => Lu::from_owned(Mat::identity(m, m)),
            };
            // every other eigenvalue of S is within this of one of the reference's others
            let others = Others {
                values: &reference.others,
                radius: base.map_or(f64::INFINITY, |r| r.others),
            };
            let followed = follow(s, &reference.basis, &reference.ritz, tols, others, &mut lu);
            self.lu = Some(lu);
            let f = followed?;
            found = Some((judge(reference, room, &f)?, f));
        }
        let (st, f) = found?;
        let reference = self.reference.as_mut()?;
        let older = std::mem::replace(&mut reference.basis, f.basis);
        reference.history.insert(0, older);
        reference.history.truncate(HISTORY - 1);
        reference.ritz = f.ritz;
        reference.since += 1;
        match f.route {
            Route::History => self.counts.by_history += 1,
            Route::SubspaceIteration => self.counts.by_subspace_iteration += 1,
            Route::Krylov => {}
        }
        Some(st)
    }

    /// The full decomposition; sets the reference when a small watched set separates.
    fn full(&mut self, s: Mat<f64>, point: Option<AffinePoint>) -> Option<Stability> {
        let m = s.nrows();
        let (re, im, u) = eigen_real(&s)?;
        let blocks = blocks_of(&re, &im);
        let all: Vec<(f64, f64)> = blocks.iter().flat_map(|b| b.values()).collect();
        let radius = all.iter().map(|z| z.0.hypot(z.1)).fold(0.0, f64::max);
        let st = summarize(&all, radius);
        self.reference = None;
        let Some((set, apart)) = choose_watched(&blocks) else {
            return Some(st);
        };
        let (vectors, kappa, smin) = match conditioning(&u, &blocks) {
            Some(x) => x,
            None => return Some(st),
        };
        // S_ref = U B U⁻¹ + F with ‖F‖₂ ≤ ‖S U − U B‖_F / σ_min(U): part of every radius,
        // with the rounding of the computed residual itself (γ_{m+4} (‖S‖_F + ‖B‖_F) ‖U‖_F;
        // ‖B‖_F² is the sum of |λ|² over all eigenvalues)
        let b_fro = all
            .iter()
            .map(|z| z.0 * z.0 + z.1 * z.1)
            .sum::<f64>()
            .sqrt();
        let rounding = gamma(m + 4) * (s.norm_l2() + b_fro) * vectors.norm_l2();
        let defect = (decomposition_defect(&s, &vectors, &blocks) + rounding) / smin;
        if !defect.is_finite() {
            return Some(st);
        }
        let watched_cols: Vec<usize> = set.iter().flat_map(|&i| blocks[i].columns()).collect();
        let mut basis = Mat::from_fn(m, watched_cols.len(), |r, c| vectors[(r, watched_cols[c])]);
        if !orthonormalize(&mut basis) {
            return Some(st);
        }
        let watched: Vec<(f64, f64)> = set.iter().flat_map(|&i| blocks[i].values()).collect();
        let rest = (0..blocks.len()).filter(|i| !set.contains(i));
        let (mut others_unstable, mut others_right) = (0, f64::NEG_INFINITY);
        let mut others = Vec::with_capacity(m);
        let tol = count_tol(radius);
        for i in rest {
            others_unstable += blocks[i].values().len() * usize::from(blocks[i].re > tol);
            others_right = others_right.max(blocks[i].re);
            others.extend(blocks[i].values());
        }
        self.reference = Some(Reference {
            s,
            kappa,
            defect,
            apart,
            watched_cols,
            others_unstable,
            others_right,
            others,
            ritz: watched.clone(),
            watched,
            radius,
            basis,
            history: Vec::new(),
            since: 0,
            eigenbasis: Eigenbasis::Vectors(vectors),
            anchor: None,
            point,
        });
        Some(st)
    }
}

/// The disc radii's ingredients at one point: the anchor's bounds of U⁻¹(S_a − S_ref)U
/// and its blocks (0 without one), the bound of ‖S − S_a‖₂ with the reference's own
/// defect (every bound growing by κ₂(U)·`e`), and the rounding floor.
#[derive(Clone, Copy)]
struct Room {
    moved: Split,
    e: f64,
    floor: f64,
}

/// Where the others lie at the reference: their smallest |Re λ| (`off_axis`) and their
/// least distance from the watched ones (`gap`).
#[derive(Debug, Clone, Copy)]
struct Apart {
    off_axis: f64,
    gap: f64,
}

impl Apart {
    /// The largest radius one disc for all may have: off the axis, and at most half the
    /// gap so that the watched discs and the others' stay apart.
    fn limit(&self) -> f64 {
        self.off_axis.min(0.5 * self.gap)
    }
}

/// Proven disc radii: every eigenvalue lies within `watched` of a watched eigenvalue of
/// the reference (as many as were watched) or within `others` of one of the others.
#[derive(Debug, Clone, Copy)]
struct Radii {
    watched: f64,
    others: f64,
}

impl Reference {
    /// The radii's ingredients for `s` (affine form `point`) from the last anchor:
    /// ‖S − S_a‖₂ from the two affine forms where both have one, else from the matrices
    /// (`None` where S must be written out for that and a value is not finite).
    fn room(&self, s: &mut Interior<'_>, point: Option<&AffinePoint>) -> Option<Room> {
        let (from, from_point, moved) = match &self.anchor {
            Some(a) => (&a.s, &a.point, a.moved),
            None => (&self.s, &self.point, Split::default()),
        };
        let apart = match point
            .zip(from_point.as_ref())
            .and_then(|(p, q)| p.distance_bound(q))
        {
            Some(bound) => bound,
            None => norm2_bound(s.matrix()?, Some(from)),
        };
        Some(Room {
            moved,
            e: apart + self.defect,
            // the count's tolerance is also the rounding floor of an exact invariant subspace
            floor: count_tol(self.radius),
        })
    }

    /// The radii proven for S with U⁻¹(S − S_ref)U bounded by `moved` grown by `x` (in
    /// every block), each argument being used only where its bounds taken 1 / `MARGIN`
    /// larger still hold; the smaller radii of the two where both hold, `None` where
    /// neither does.
    fn radii(&self, moved: Split, x: f64) -> Option<Radii> {
        let y = moved.grown(x);
        let plain = (!too_far(y.whole, MARGIN * self.apart.limit())).then_some(Radii {
            watched: y.whole,
            others: y.whole,
        });
        let blocks =
            separated(y.scaled(1.0 / MARGIN), self.apart).and_then(|_| separated(y, self.apart));
        match (plain, blocks) {
            (Some(p), Some(b)) => Some(Radii {
                watched: p.watched.min(b.watched),
                others: p.others.min(b.others),
            }),
            (p, b) => p.or(b),
        }
    }

    /// About the largest x for which `radii(moved, x)` holds (0 where none does): how
    /// much room the followed subspace's residual and later points have.
    fn room_for(&self, moved: Split) -> f64 {
        let plain = MARGIN * self.apart.limit() - moved.whole;
        let holds = |x: f64| separated(moved.grown(x).scaled(1.0 / MARGIN), self.apart).is_some();
        if !holds(plain.max(0.0)) {
            return plain.max(0.0);
        }
        // the blocks hold beyond the plain bound: double, then bisect (each condition
        // grows with x; a tolerance's share of the room needs no more than a few digits)
        let start = 1e-3 * self.apart.limit();
        let (mut lo, mut hi) = (plain.max(0.0), plain.max(start));
        for _ in 0..64 {
            if !holds(hi) {
                break;
            }
            (lo, hi) = (hi, 2.0 * hi);
        }
        for _ in 0..16 {
            let mid = 0.5 * (lo + hi);
            if holds(mid) { lo = mid } else { hi = mid }
        }
        lo
    }
}

/// The radii the split bound `y` proves (module doc), `None` where the two watched radii
/// r* < r** do not exist or the others' discs would reach the axis: with
/// ρ_I = ‖Y_II‖, ρ_J = ‖Y_JJ‖, c = ‖Y_IJ‖‖Y_JI‖ and g the gap, r* and r** are the roots
/// of r = ρ_I + c / (g − ρ_J − r), and the others' radius is ρ_J + c / (r** − ρ_I).
fn separated(y: Split, apart: Apart) -> Option<Radii> {
    let (ri, rj, c, g) = (y.ii, y.jj, y.ij * y.ji, apart.gap);
    // r² − (g − ρ_J + ρ_I) r + ρ_I (g − ρ_J) + c = 0, discriminant (g − ρ_J − ρ_I)² − 4c
    let h = g - rj - ri;
    let disc = h * h - 4.0 * c;
    // (written so that a NaN fails)
    if !(h > 0.0 && disc > 0.0 && g.is_finite()) {
        return None;
    }
    let (sum, root) = (g - rj + ri, disc.sqrt());
    let far = 0.5 * (sum + root);
    // the smaller root from the product of the two (no cancellation)
    let near = (ri * (g - rj) + c) / far;
    // (a relative 1e-12 covers the rounding of these few operations)
    let (near, others) = (near * (1.0 + 1e-12), (rj + c / (far - ri)) * (1.0 + 1e-12));
    (others < apart.off_axis).then_some(Radii {
        watched: near,
        others,
    })
}

/// How a followed point's subspace was found.
#[derive(Clone, Copy)]
enum Route {
    History,
    SubspaceIteration,
    Krylov,
}

/// A radius beyond what the argument allows (or NaN).
fn too_far(r: f64, allowed: f64) -> bool {
    r.is_nan() || r > allowed
}

/// The stability a followed subspace proves, or `None` where it does not: its Ritz
/// values must continue the watched eigenvalues, each on a certain side of the axis,
/// and the leading one must be the rightmost of all.
fn judge(reference: &Reference, room: Room, f: &Followed) -> Option<Stability> {
    let r = reference.radii(room.moved, reference.kappa * (room.e + f.residual))?;
    // each Ritz value continues a watched eigenvalue (within its disc)
    let near = |z: &(f64, f64)| {
        reference
            .watched
            .iter()
            .any(|w| (z.0 - w.0).hypot(z.1 - w.1) <= r.watched)
    };
    if f.ritz.len() != reference.watched.len() || !f.ritz.iter().all(near) {
        return None;
    }
    // each one's side of the axis is certain
    // (the Ritz values are eigenvalues of S − R Vᵀ; how far that moves them is judged
    // by the larger of the reference's and the Ritz vectors' conditioning)
    let sure = 2.0 * (room.floor + reference.kappa.max(f.kappa) * f.residual);
    // (every check below is written so that a NaN fails it)
    if !f.ritz.iter().all(|z| z.0.abs() > sure) {
        return None;
    }
    // the leading one is the rightmost of all
    let leading = f.lead.iter().map(|z| z.0).fold(f64::NEG_INFINITY, f64::max);
    let lead_ritz = f.ritz.iter().map(|z| z.0).fold(f64::NEG_INFINITY, f64::max);
    let close_to_lead = f
        .ritz
        .iter()
        .filter(|z| z.0.is_nan() || z.0 >= leading - sure)
        .count();
    let rightmost = leading > reference.others_right + r.others
        && (leading - lead_ritz).abs() <= sure
        && close_to_lead <= f.lead.len();
    rightmost.then(|| Stability {
        unstable: reference.others_unstable + summarize(&f.ritz, reference.radius).unstable,
        leading,
    })
}

/// One real eigenvalue (column `col`) or a complex pair re ± i·im (columns col, col + 1
/// hold the real and imaginary parts of the eigenvector of re + i·im).
#[derive(Debug, Clone, Copy)]
struct Block {
    col: usize,
    re: f64,
    /// |Im λ| (0 for a real eigenvalue).
    im: f64,
    /// Im λ of the eigenvalue whose vector is columns col + i·(col + 1).
    im_signed: f64,
}

impl Block {
    fn values(&self) -> Vec<(f64, f64)> {
        if self.im == 0.0 {
            vec![(self.re, 0.0)]
        } else {
            vec![(self.re, self.im), (self.re, -self.im)]
        }
    }

    fn columns(&self) -> Vec<usize> {
        if self.im == 0.0 {
            vec![self.col]
        } else {
            vec![self.col, self.col + 1]
        }
    }
}

/// faer's real eigen-decomposition (sequential): real parts, imaginary parts, vectors.
fn eigen_real(s: &Mat<f64>) -> Option<(Vec<f64>, Vec<f64>, Mat<f64>)> {
    let m = s.nrows();
    let mut re = Diag::<f64>::zeros(m);
    let mut im = Diag::<f64>::zeros(m);
    let mut u = Mat::<f64>::zeros(m, m);
    let mut p: evd::EvdParams = faer::Auto::<f64>::auto();
    p.schur.blocking_threshold = SCHUR_BLOCKING;
    let params: faer::Spec<evd::EvdParams, f64> = p.into();
    let req = evd::evd_scratch::<f64>(
        m,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        Par::Seq,
        params,
    );
    let mut buf = MemBuffer::new(req);
    evd::evd_real(
        s.as_ref(),
        re.as_mut(),
        im.as_mut(),
        None,
        Some(u.as_mut()),
        Par::Seq,
        MemStack::new(&mut buf),
        params,
    )
    .ok()?;
    let re: Vec<f64> = re.column_vector().iter().copied().collect();
    let im: Vec<f64> = im.column_vector().iter().copied().collect();
    let finite = re.iter().chain(&im).all(|v| v.is_finite());
    finite.then_some((re, im, u))
}

/// The eigenvalues grouped into real ones and conjugate pairs, by decreasing real part.
fn blocks_of(re: &[f64], im: &[f64]) -> Vec<Block> {
    let mut out = Vec::with_capacity(re.len());
    let mut j = 0;
    while j < re.len() {
        if im[j] == 0.0 || j + 1 == re.len() {
            out.push(Block {
                col: j,
                re: re[j],
                im: 0.0,
                im_signed: 0.0,
            });
            j += 1;
        } else {
            out.push(Block {
                col: j,
                re: re[j],
                im: im[j].abs(),
                im_signed: im[j],
            });
            j += 2;
        }
    }
    out.sort_by(|a, b| b.re.total_cmp(&a.re));
    out
}

/// Which blocks to follow and where the rest lie: the rightmost block and up to
/// two more of those nearest the axis. The rest must stay off the axis (radius below
/// their smallest |Re λ|) and apart from the watched ones (below half the separation);
/// the smallest set allowing at least half the best plain radius is taken.
fn choose_watched(blocks: &[Block]) -> Option<(Vec<usize>, Apart)> {
    let mut by_axis: Vec<usize> = (1..blocks.len()).collect();
    by_axis.sort_by(|&a, &b| blocks[a].re.abs().total_cmp(&blocks[b].re.abs()));
    let mut options: Vec<(Vec<usize>, Apart)> = Vec::new();
    for extra in 0..(EXTRA_WATCHED + 1).min(by_axis.len()) {
        let mut set = vec![0];
        set.extend(&by_axis[..extra]);
        let inside: Vec<(f64, f64)> = set.iter().flat_map(|&i| blocks[i].values()).collect();
        let rest = (0..blocks.len()).filter(|i| !set.contains(i));
        let (mut off_axis, mut sep) = (f64::INFINITY, f64::INFINITY);
        for i in rest {
            off_axis = off_axis.min(blocks[i].re.abs());
            for z in blocks[i].values() {
                for w in &inside {
                    sep = sep.min((z.0 - w.0).hypot(z.1 - w.1));
                }
            }
        }
        options.push((set, Apart { off_axis, gap: sep }));
    }
    let best = options.iter().map(|o| o.1.limit()).fold(0.0, f64::max);
    options
        .into_iter()
        .find(|o| o.1.limit() >= 0.5 * best && o.1.limit() > 0.0)
}

/// The eigenvector matrix with unit columns (a pair's two columns scaled together), its
/// 2-norm condition number (from the singular values, with 1 % to spare) and its
/// smallest singular value (1 % to spare the other way).
fn conditioning(u: &Mat<f64>, blocks: &[Block]) -> Option<(Mat<f64>, f64, f64)> {
    let m = u.nrows();
    let mut x = u.clone();
    for b in blocks {
        let cols = b.columns();
        let norm = cols
            .iter()
            .map(|&c| x.col(c).iter().map(|v| v * v).sum::<f64>())
            .sum::<f64>()
            .sqrt();
        if norm == 0.0 || !norm.is_finite() {
            return None;
        }
        for &c in &cols {
            x.col_mut(c).iter_mut().for_each(|v| *v /= norm);
        }
    }
    // singular values are backward stable; 1 % covers their rounding
    let sv = x.singular_values().ok()?;
    let kappa = 1.01 * sv[0] / sv[m - 1];
    (kappa.is_finite() && kappa >= 1.0).then_some((x, kappa, sv[m - 1] / 1.01))
}

/// ‖S U − U B‖_F for the computed eigenvectors U (unit columns) and the block-diagonal
/// B of the eigenvalues: how far the computed decomposition is from exact.
fn decomposition_defect(s: &Mat<f64>, u: &Mat<f64>, blocks: &[Block]) -> f64 {
    let mut r = s * u;
    for b in blocks {
        let c = b.col;
        if b.im == 0.0 {
            for i in 0..u.nrows() {
                r[(i, c)] -= b.re * u[(i, c)];
            }
        } else {
            // S [x y] = [x y] [[a, b], [−b, a]] for the eigenvector x + i y of a + i b
            // (the pair's imaginary part is stored with the sign of column c's eigenvalue)
            let (re, im) = (b.re, b.im_signed);
            for i in 0..u.nrows() {
                let (x, y) = (u[(i, c)], u[(i, c + 1)]);
                r[(i, c)] -= re * x - im * y;
                r[(i, c + 1)] -= im * x + re * y;
            }
        }
    }
    r.norm_l2()
}

/// An upper bound of ‖A − B‖₂ (B = 0 when absent): the smaller of √(‖A − B‖₁ ‖A − B‖∞)
/// and the Frobenius norm, both of which bound it from above. Which is smaller depends on
/// the matrix: the Frobenius norm is within √rank of ‖·‖₂, the other within the spread
/// of the row and column sums.
pub(super) fn norm2_bound(a: &Mat<f64>, b: Option<&Mat<f64>>) -> f64 {
    let mut rows = vec![0.0; a.nrows()];
    wide_or_portable!(norm2_bound_wide, norm2_bound_impl, a, b, &mut rows)
}

/// `norm2_bound` compiled for AVX2 (the same operations in the same order: the same
/// bits as the portable copy).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn norm2_bound_wide(a: &Mat<f64>, b: Option<&Mat<f64>>, rows: &mut [f64]) -> f64 {
    norm2_bound_impl(a, b, rows)
}

/// One pass over the columns: each column's absolute sum and squares (four partial
/// sums each, so that they vectorise), the row sums accumulated alongside.
#[inline(always)]
fn norm2_bound_impl(a: &Mat<f64>, b: Option<&Mat<f64>>, rows: &mut [f64]) -> f64 {
    let (mut col_max, mut squares): (f64, f64) = (0.0, 0.0);
    let zeros = vec![0.0; if b.is_some() { 0 } else { a.nrows() }];
    for j in 0..a.ncols() {
        let col = a.col_as_slice(j);
        let other = b.map_or(&zeros[..], |b| b.col_as_slice(j));
        let (mut sum, mut sq) = ([0.0f64; 4], [0.0f64; 4]);
        let (x4, x_tail) = col.as_chunks::<4>();
        let (y4, y_tail) = other.as_chunks::<4>();
        let (r4, r_tail) = rows.as_chunks_mut::<4>();
        for ((x, y), r) in x4.iter().zip(y4).zip(r4) {
            for k in 0..4 {
                let d = x[k] - y[k];
                sum[k] += d.abs();
                sq[k] += d * d;
                r[k] += d.abs();
            }
        }
        for ((x, y), r) in x_tail.iter().zip(y_tail).zip(r_tail) {
            let d = x - y;
            sum[0] += d.abs();
            sq[0] += d * d;
            *r += d.abs();
        }
        col_max = col_max.max(sum.iter().sum());
        squares += sq.iter().sum::<f64>();
    }
    if squares.is_nan() {
        // a NaN entry (which the maxima below would drop)
        return f64::NAN;
    }
    let row_max = rows.iter().copied().fold(0.0, f64::max);
    // rounding of the subtractions and the sums: the squares' sum has at most every
    // entry in one chain (at least 1e-12 to spare, as before), the sums of moduli a row
    // or a column
    let (r, c) = (a.nrows(), a.ncols());
    let frobenius = squares.sqrt() * (1.0 + gamma(r * c + 2).max(1e-12));
    let product = (col_max * row_max).sqrt() * (1.0 + gamma(r + c + 4));
    frobenius.min(product)
}

/// Modified Gram–Schmidt, twice; false when the columns are (nearly) dependent.
fn orthonormalize(v: &mut Mat<f64>) -> bool {
    for c in 0..v.ncols() {
        for _ in 0..2 {
            for k in 0..c {
                let dot: f64 = (0..v.nrows()).map(|i| v[(i, k)] * v[(i, c)]).sum();
                for i in 0..v.nrows() {
                    v[(i, c)] -= dot * v[(i, k)];
                }
            }
        }
        let norm = (0..v.nrows())
            .map(|i| v[(i, c)] * v[(i, c)])
            .sum::<f64>()
            .sqrt();
        if norm < 1e-10 || !norm.is_finite() {
            return false;
        }
        for i in 0..v.nrows() {
            v[(i, c)] /= norm;
        }
    }
    true
}

/// Gram–Schmidt (twice) of the columns `v` with the same column operations applied to
/// `w` (so that w = S v stays so, up to rounding); the product of the factors by which
/// the columns' norms were divided (a later column takes up the earlier ones' grown
/// rounding, so this rather than the largest factor measures, roughly, how far `w`'s
/// rounding can have grown), `None` where the columns are (nearly) dependent.
fn orthonormalize_alongside(v: &mut [Vec<f64>], w: &mut [Vec<f64>]) -> Option<f64> {
    let mut grown = 1.0f64;
    for c in 0..v.len() {
        let (done, rest) = v.split_at_mut(c);
        let (w_done, w_rest) = w.split_at_mut(c);
        let (vc, wc) = (&mut rest[0], &mut w_rest[0]);
        let before = dot(vc, vc).sqrt();
        for _ in 0..2 {
            for (vk, wk) in done.iter().zip(w_done.iter()) {
                let d = dot(vk, vc);
                axpy(vc, -d, vk);
                axpy(wc, -d, wk);
            }
        }
        let norm = dot(vc, vc).sqrt();
        if norm < 1e-10 || !norm.is_finite() {
            return None;
        }
        grown *= (before / norm).max(1.0);
        vc.iter_mut().for_each(|x| *x /= norm);
        wc.iter_mut().for_each(|x| *x /= norm);
    }
    Some(grown)
}

/// The matrix whose columns are `cols` (all of one length).
fn columns(cols: &[Vec<f64>]) -> Mat<f64> {
    matrix_of(cols[0].len(), cols.iter().map(|c| &c[..]))
}

/// y ← y + a x.
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    y.iter_mut().zip(x).for_each(|(o, x)| *o += a * x);
}

/// `orthonormalize` for a set of vectors.
fn orthonormalize_vecs(w: &mut [Vec<f64>]) -> bool {
    let mut v = columns(w);
    if !orthonormalize(&mut v) {
        return false;
    }
    for (c, col) in w.iter_mut().enumerate() {
        col.copy_from_slice(v.col_as_slice(c));
    }
    true
}

/// Residuals `follow` must reach: of the whole watched subspace, and of the leading
/// block's own Ritz vectors (what `leading` is read from).
#[derive(Debug, Clone, Copy)]
struct Tolerances {
    subspace: f64,
    lead: f64,
}

/// Where the unfollowed eigenvalues of S can be: within `radius` of `values`.
#[derive(Clone, Copy)]
struct Others<'a> {
    values: &'a [(f64, f64)],
    radius: f64,
}

/// The watched invariant subspace at a new point.
struct Followed {
    /// Orthonormal, m × p; its first columns span the leading block's Ritz vectors.
    basis: Mat<f64>,
    /// S times `basis`.
    products: Mat<f64>,
    /// The Ritz values of the whole subspace.
    ritz: Vec<(f64, f64)>,
    /// ‖S V − V H‖_F.
    residual: f64,
    /// ‖S V₁ − V₁ H₁₁‖_F for the leading block's columns V₁ (what `leading` is read
    /// from; `residual` when that block is the whole subspace).
    lead_residual: f64,
    /// The leading block's values (from its own 1 × 1 or 2 × 2 Rayleigh quotient).
    lead: Vec<(f64, f64)>,
    /// κ₂ of H's eigenvector matrix (unit columns): the Ritz vectors' conditioning.
    kappa: f64,
    /// Which route found it.
    route: Route,
}

/// The watched invariant subspace of `s`, from the last one (`basis`, Ritz values
/// `last`): block Krylov of (S − σI)⁻¹ with σ just right of the rightmost last value,
/// grown until Rayleigh–Ritz on it meets `tols` (`None` unless S is written).
fn follow(
    s: &Interior<'_>,
    basis: &Mat<f64>,
    last: &[(f64, f64)],
    tols: Tolerances,
    others: Others<'_>,
    lu: &mut Lu,
) -> Option<Followed> {
    let m = s.dim();
    let p = basis.ncols();
    let right = last.iter().copied().max_by(|a, b| a.0.total_cmp(&b.0))?;
    let sigma = right.0 + 1e-3 * right.0.hypot(right.1).max(1.0);
    let written = s.written_matrix()?;
    lu.refactor_with(|a| {
        a.copy_from(written.as_ref());
        for i in 0..m {
            a[(i, i)] -= sigma;
        }
    });
    let start: Vec<Vec<f64>> = (0..p)
        .map(|c| basis.col(c).iter().copied().collect())
        .collect();
    // (S − σI)⁻¹ damps the others against a watched λ by at most ρ = |λ − σ| / min |μ − σ|
    // per step, the μ being anywhere within the discs
    let nearest_other = others
        .values
        .iter()
        .map(|z| (z.0 - sigma).hypot(z.1))
        .fold(f64::INFINITY, f64::min)
        - others.radius;
    let rate = |ritz: &[(f64, f64)]| {
        let farthest = ritz
            .iter()
            .map(|z| (z.0 - sigma).hypot(z.1))
            .fold(0.0f64, f64::max);
        // NaN or a non-positive distance: no rate (the comparisons below then fail)
        if nearest_other > 0.0 {
            farthest / nearest_other
        } else {
            f64::NAN
        }
    };
    if p <= 2 {
        // Plain subspace iteration first: (S − σI)⁻¹ applied to the last subspace,
        // Rayleigh–Ritz in closed form on its p columns; mostly enough, and no
        // eigen-decomposition of a larger Rayleigh quotient is needed. The tolerances
        // bound the residuals, not the leading value's error: that is judged from the
        // change Δ between two steps and the lead's rate ρ, as Δ·ρ/(1 − ρ) ≤ `SETTLED`
        // relative, with ρ below `MAX_RATE`.
        let mut w = start.clone();
        let mut before: Option<Vec<(f64, f64)>> = None;
        for _ in 0..SUBSPACE_STEPS {
            w.iter_mut().for_each(|v| lu.solve_in_place(v));
            if !orthonormalize_vecs(&mut w) {
                break;
            }
            let Some(found) = ritz_select(s, &w, last) else {
                break;
            };
            // the leading Ritz pair converges at its own rate (Stewart: the i-th at
            // |λ_i − σ| / min |μ − σ|), the subspace as a whole at the slowest one's
            let rho = rate(&found.lead);
            let settled = rho < MAX_RATE
                && before.as_ref().is_some_and(|b| {
                    b.len() == found.lead.len()
                        && b.iter().zip(&found.lead).all(|(x, y)| {
                            let change = (x.0 - y.0).hypot(x.1 - y.1);
                            change * rho / (1.0 - rho) <= SETTLED * y.0.hypot(y.1).max(tols.lead)
                        })
                });
            if settled && found.residual <= tols.subspace && found.lead_residual <= tols.lead {
                return Some(Followed {
                    route: Route::SubspaceIteration,
                    ..found
                });
            }
            before = Some(found.lead);
        }
    }
    let mut k: Vec<Vec<f64>> = Vec::with_capacity(MAX_KRYLOV);
    let mut block = start;
    loop {
        let mut added = Vec::new();
        for v in block {
            if extend_orthonormal(&mut k, v) {
                added.push(k[k.len() - 1].clone());
            }
        }
        // Rayleigh–Ritz once two blocks beyond the start are in (one rarely suffices), or
        // when the space stopped growing (it is invariant)
        let exhausted = added.is_empty();
        if (k.len() >= 3 * p || exhausted)
            && let Some(found) = ritz_select(s, &k, last)
            && found.residual <= tols.subspace
            && found.lead_residual <= tols.lead
        {
            return Some(found);
        }
        if exhausted || k.len() + p > MAX_KRYLOV.min(m) {
            return None;
        }
        block = added
            .into_iter()
            .map(|mut v| {
                lu.solve_in_place(&mut v);
                v
            })
            .collect();
    }
}

/// Appends `v` to the orthonormal set `k` (Gram–Schmidt twice, then unit length);
/// false, leaving `k` as it was, when nothing of `v` is left outside it.
fn extend_orthonormal(k: &mut Vec<Vec<f64>>, v: Vec<f64>) -> bool {
    wide_or_portable!(extend_orthonormal_wide, extend_orthonormal_impl, k, v)
}

/// `extend_orthonormal` compiled for AVX2 (no fused operations: the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn extend_orthonormal_wide(k: &mut Vec<Vec<f64>>, v: Vec<f64>) -> bool {
    extend_orthonormal_impl(k, v)
}

#[inline(always)]
fn extend_orthonormal_impl(k: &mut Vec<Vec<f64>>, mut v: Vec<f64>) -> bool {
    for _ in 0..2 {
        for q in k.iter() {
            let dot = dot(q, &v);
            v.iter_mut().zip(q).for_each(|(x, y)| *x -= dot * y);
        }
    }
    let norm = dot(&v, &v).sqrt();
    if norm < 1e-12 || !norm.is_finite() {
        return false;
    }
    v.iter_mut().for_each(|x| *x /= norm);
    k.push(v);
    true
}

/// Rayleigh–Ritz on the sum of the last points' watched subspaces: the orthonormal
/// space, its products with S and what Rayleigh–Ritz found on it.
struct HistorySpace {
    k: Vec<Vec<f64>>,
    sk: Mat<f64>,
    found: Followed,
}

/// The watched subspace of `s` from Rayleigh–Ritz on the sum of the last points'
/// watched subspaces (`None` when there are too few of them or Rayleigh–Ritz fails); it
/// is taken where it passes `passes_history`.
fn history_space(s: &Interior<'_>, reference: &Reference) -> Option<HistorySpace> {
    if reference.history.len() + 1 < HISTORY_MIN {
        return None;
    }
    let p = reference.basis.ncols();
    let mut k: Vec<Vec<f64>> = Vec::with_capacity((HISTORY + 1) * p);
    for b in std::iter::once(&reference.basis).chain(&reference.history) {
        for c in 0..b.ncols() {
            extend_orthonormal(&mut k, b.col_as_slice(c).to_vec());
        }
    }
    let sk = s.products(k.iter().map(|c| &c[..]))?;
    let found = Followed {
        route: Route::History,
        ..ritz_on(s, &k, &sk, &reference.ritz)?
    };
    Some(HistorySpace { k, sk, found })
}

/// The Krylov route's residual tests, with the leading block's at `HISTORY_LEAD` of that
/// route's tolerance (these subspaces seed the next points').
fn passes_history(found: &Followed, tols: Tolerances) -> bool {
    found.residual <= tols.subspace && found.lead_residual <= HISTORY_LEAD * tols.lead
}

/// One Davidson step on the last points' space: each Ritz vector's residual, through the
/// factorisation `lu` kept from the last shift-and-invert (of an earlier point's S − σI,
/// here only a preconditioner), is added to the space, and Rayleigh–Ritz runs again (the
/// Ritz values nearest `last`).
/// Along the bench path the lead's residual from the last points' subspaces grows by a
/// few per cent of the tolerance a point (each point's error is carried into the next
/// ones' spaces); the step takes it from about 0.35 of the tolerance to below 0.01, so
/// that about one point in nine needs it and the factorisation is renewed at under
/// 1 % of points.
fn corrected(
    s: &Interior<'_>,
    last: &[(f64, f64)],
    space: HistorySpace,
    lu: &mut Lu,
) -> Option<Followed> {
    let HistorySpace { mut k, sk, found } = space;
    let (v, sv) = (&found.basis, &found.products);
    let (m, p, d) = (v.nrows(), v.ncols(), k.len());
    for j in 0..p {
        // r = S v_j − V (Vᵀ S v_j)
        let mut r = sv.col_as_slice(j).to_vec();
        for i in 0..p {
            axpy(
                &mut r,
                -dot(v.col_as_slice(i), sv.col_as_slice(j)),
                v.col_as_slice(i),
            );
        }
        lu.solve_in_place(&mut r);
        // (unit length first, so that what Gram–Schmidt leaves of it is relative)
        let norm = dot(&r, &r).sqrt();
        r.iter_mut().for_each(|x| *x /= norm);
        extend_orthonormal(&mut k, r);
    }
    let added = s.products(k[d..].iter().map(|c| &c[..]))?;
    let mut all = Mat::<f64>::zeros(m, k.len());
    for j in 0..k.len() {
        let from = if j < d {
            sk.col_as_slice(j)
        } else {
            added.col_as_slice(j - d)
        };
        all.col_as_slice_mut(j).copy_from_slice(from);
    }
    Some(Followed {
        route: Route::History,
        ..ritz_on(s, &k, &all, last)?
    })
}

/// Rayleigh–Ritz on the orthonormal space `k` (a Krylov space, the last points'
/// subspaces, or one step of subspace iteration): the Ritz values nearest `last` (as
/// many, conjugate pairs kept whole), the leading one first, as an orthonormal real basis
/// with its Ritz values and residual. Where all of `last` are real the eigenpairs of the
/// Rayleigh quotient come from inverse iteration at them (`nearest_real`); where that
/// fails, or its vectors do not give an independent basis, from the general
/// decomposition.
fn ritz_select(s: &Interior<'_>, k: &[Vec<f64>], last: &[(f64, f64)]) -> Option<Followed> {
    let sk = s.products(k.iter().map(|c| &c[..]))?;
    ritz_on(s, k, &sk, last)
}

/// `ritz_select` with the products S K already formed (`sk`, column j being S k_j).
fn ritz_on(
    s: &Interior<'_>,
    k: &[Vec<f64>],
    sk: &Mat<f64>,
    last: &[(f64, f64)],
) -> Option<Followed> {
    let d = k.len();
    // (eight partial sums per dot product: at these sizes H's rounding is a sizeable
    // part of the lead's tolerance, and four dot products per pass with four partial
    // sums each made the corrections 36 % more frequent, 0.152 a point against 0.112)
    let mut h = Mat::<f64>::zeros(d, d);
    for j in 0..d {
        for (i, ki) in k.iter().enumerate() {
            h[(i, j)] = dot(ki, sk.col_as_slice(j));
        }
    }
    let real = last.iter().all(|z| z.1 == 0.0);
    if d > 2 && real {
        let shifts: Vec<f64> = last.iter().map(|z| z.0).collect();
        let found = nearest_real(&h, &shifts).and_then(|e| ritz_from(s, k, sk, last, e));
        if found.is_some() {
            return found;
        }
    }
    let eigen = if d <= 2 {
        eigen_small(&h)?
    } else {
        eigen_real(&h)?
    };
    ritz_from(s, k, sk, last, eigen)
}

/// `ritz_select`'s second half, from the eigenpairs (re, im, y) of the Rayleigh
/// quotient on `k`.
fn ritz_from(
    s: &Interior<'_>,
    k: &[Vec<f64>],
    sk: &Mat<f64>,
    last: &[(f64, f64)],
    (re, im, y): (Vec<f64>, Vec<f64>, Mat<f64>),
) -> Option<Followed> {
    let m = k[0].len();
    let blocks = blocks_of(&re, &im);
    let dist = |b: &Block| {
        last.iter()
            .map(|z| (b.re - z.0).hypot(b.im - z.1.abs()))
            .fold(f64::INFINITY, f64::min)
    };
    let mut order: Vec<&Block> = blocks.iter().collect();
    order.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
    let mut chosen: Vec<&Block> = Vec::new();
    let mut count = 0;
    for b in order {
        if count >= last.len() {
            break;
        }
        count += b.values().len();
        chosen.push(b);
    }
    if count != last.len() {
        return None;
    }
    // the rightmost chosen block first: Gram–Schmidt keeps its span
    chosen.sort_by(|a, b| b.re.total_cmp(&a.re));
    let lead = chosen[0].values();
    let cols: Vec<usize> = chosen.iter().flat_map(|b| b.columns()).collect();
    // the Ritz vectors K y and their products S K y, one column at a time
    let mut v = vec![vec![0.0; m]; cols.len()];
    let mut sv = vec![vec![0.0; m]; cols.len()];
    for (c, &col) in cols.iter().enumerate() {
        for (i, ki) in k.iter().enumerate() {
            let w = y[(i, col)];
            axpy(&mut v[c], w, ki);
            axpy(&mut sv[c], w, sk.col_as_slice(i));
        }
    }
    // S V from S K by the same column operations, unless they amplify S K's rounding
    let (v, sv) = if orthonormalize_alongside(&mut v, &mut sv).is_some_and(|g| g <= MAX_GROWTH) {
        (columns(&v), columns(&sv))
    } else {
        let mut v = columns(&v);
        if !orthonormalize(&mut v) {
            return None;
        }
        let sv = s.products((0..v.ncols()).map(|c| v.col_as_slice(c)))?;
        (v, sv)
    };
    let p = v.ncols();
    let hp = Mat::from_fn(p, p, |i, j| dot(v.col_as_slice(i), sv.col_as_slice(j)));
    // ‖S V − V H‖_F, and ‖S V₁ − V₁ H₁₁‖_F for the leading block's q columns V₁ (its
    // own Rayleigh quotient H₁₁, the top left of H)
    let q = lead.len();
    let (mut squares, mut lead_squares) = (0.0, 0.0);
    let mut e = vec![0.0; m];
    for j in 0..p {
        e.copy_from_slice(sv.col_as_slice(j));
        for i in 0..p {
            axpy(&mut e, -hp[(i, j)], v.col_as_slice(i));
            if j < q && i + 1 == q {
                lead_squares += dot(&e, &e);
            }
        }
        squares += dot(&e, &e);
    }
    let residual = squares.sqrt();
    let lead = eigenvalues_small(hp.submatrix(0, 0, q, q).to_owned())?;
    let (ritz, kappa) = match hp.nrows() {
        1 => (vec![(hp[(0, 0)], 0.0)], 1.0),
        2 => ritz_2x2(&hp)?,
        _ => {
            let (hre, him, hy) = eigen_real(&hp)?;
            let hblocks = blocks_of(&hre, &him);
            let (_, kappa, _) = conditioning(&hy, &hblocks)?;
            (hblocks.iter().flat_map(|b| b.values()).collect(), kappa)
        }
    };
    Some(Followed {
        basis: v,
        products: sv,
        ritz,
        residual,
        lead_residual: lead_squares.sqrt(),
        lead,
        kappa,
        route: Route::Krylov,
    })
}

/// The real eigenpairs of a small `h` nearest each of `shifts`, by inverse iteration
/// from the j-th unit vector for the j-th shift (where `h` is a Rayleigh quotient on a
/// space whose first columns span the last point's followed subspace, so that the start
/// is near the sought vector; only the speed depends on it), in
/// `eigen_real`'s form; `None` when one has not converged to rounding within a few
/// steps (a complex pair nearest, or no eigenvalue near) or two found the same
/// eigenvalue: then the caller decomposes `h` in full. Cheaper than faer's general
/// decomposition at these sizes, whose set-up dominates.
fn nearest_real(h: &Mat<f64>, shifts: &[f64]) -> Option<(Vec<f64>, Vec<f64>, Mat<f64>)> {
    let d = h.nrows();
    let scale = h.norm_l2();
    let mut values = Vec::with_capacity(shifts.len());
    let mut vectors = Mat::<f64>::zeros(d, shifts.len());
    let shifted = |a: &mut Mat<f64>, shift: f64| {
        a.copy_from(h);
        (0..d).for_each(|i| a[(i, i)] -= shift);
    };
    let mut lu: Option<Lu> = None;
    let (mut y, mut hy) = (vec![0.0; d], vec![0.0; d]);
    for (j, &shift) in shifts.iter().enumerate() {
        let lu = match &mut lu {
            Some(lu) => {
                lu.refactor_with(|a| shifted(a, shift));
                lu
            }
            none => none.insert(Lu::from_owned({
                let mut a = Mat::zeros(d, d);
                shifted(&mut a, shift);
                a
            })),
        };
        y.iter_mut().for_each(|v| *v = 0.0);
        y[j.min(d - 1)] = 1.0;
        let mut found = None;
        for _ in 0..INVERSE_STEPS {
            lu.solve_in_place(&mut y);
            let norm = dot(&y, &y).sqrt();
            if norm == 0.0 || !norm.is_finite() {
                return None;
            }
            y.iter_mut().for_each(|v| *v /= norm);
            mat_vec_into(h, &y, &mut hy);
            let rq = dot(&y, &hy);
            let residual = hy
                .iter()
                .zip(&y)
                .map(|(a, b)| (a - rq * b).powi(2))
                .sum::<f64>()
                .sqrt();
            if residual <= 16.0 * f64::EPSILON * scale && rq.is_finite() {
                found = Some(rq);
                break;
            }
        }
        let value = found?;
        // two shifts on one eigenvalue: not the distinct pairs sought
        if values
            .iter()
            .any(|&v: &f64| (v - value).abs() <= 1e3 * f64::EPSILON * scale)
        {
            return None;
        }
        values.push(value);
        vectors.col_as_slice_mut(j).copy_from_slice(&y);
    }
    let zeros = vec![0.0; values.len()];
    Some((values, zeros, vectors))
}

/// An eigenvector of the 2 × 2 matrix `h` for λ = re + i·im: (b, λ − a) or (λ − d, c),
/// whichever is longer, as [Re x₀, Re x₁, Im x₀, Im x₁].
fn eigenvector_2x2(h: &Mat<f64>, re: f64, im: f64) -> [f64; 4] {
    let (a, b, c, d) = (h[(0, 0)], h[(0, 1)], h[(1, 0)], h[(1, 1)]);
    let first = [b, re - a, 0.0, im];
    let second = [re - d, c, im, 0.0];
    let norm = |v: &[f64; 4]| v.iter().map(|x| x * x).sum::<f64>();
    if norm(&first) >= norm(&second) {
        first
    } else {
        second
    }
}

/// Eigenvalues and vectors of a 1 × 1 or 2 × 2 matrix in closed form, laid out as
/// `eigen_real` gives them: a complex pair re ± i·im in columns c, c + 1, the vector of
/// re + i·im[c] being column c + i·column c + 1. `None` when the vectors are not
/// independent (a multiple eigenvalue).
fn eigen_small(h: &Mat<f64>) -> Option<(Vec<f64>, Vec<f64>, Mat<f64>)> {
    if h.nrows() == 1 {
        return Some((vec![h[(0, 0)]], vec![0.0], Mat::identity(1, 1)));
    }
    let values = eigenvalues_small(h.clone())?;
    let vector = |re: f64, im: f64| eigenvector_2x2(h, re, im);
    let (re, im, cols) = if values[0].1 == 0.0 {
        let (u, v) = (vector(values[0].0, 0.0), vector(values[1].0, 0.0));
        (
            vec![values[0].0, values[1].0],
            vec![0.0, 0.0],
            [[u[0], u[1]], [v[0], v[1]]],
        )
    } else {
        // values[0] has the positive imaginary part
        let v = vector(values[0].0, values[0].1);
        (
            vec![values[0].0, values[1].0],
            vec![values[0].1, values[1].1],
            [[v[0], v[1]], [v[2], v[3]]],
        )
    };
    let det = cols[0][0] * cols[1][1] - cols[0][1] * cols[1][0];
    let scale = cols.iter().flatten().map(|x| x * x).sum::<f64>();
    // (written so that a NaN determinant fails)
    let independent = det.abs() > 1e-12 * scale;
    if !independent || !values.iter().all(|z| z.0.is_finite() && z.1.is_finite()) {
        return None;
    }
    Some((re, im, Mat::from_fn(2, 2, |r, k| cols[k][r])))
}

/// The eigenvalues of a 2 × 2 matrix and the condition number (2-norm, with 1 % to
/// spare) of its unit eigenvector matrix — in closed form, as `conditioning` would give
/// it (a complex pair's real and imaginary parts scaled together).
fn ritz_2x2(h: &Mat<f64>) -> Option<(Vec<(f64, f64)>, f64)> {
    let values = eigenvalues_small(h.clone())?;
    let vector = |re: f64, im: f64| eigenvector_2x2(h, re, im);
    // columns of the real 2 × 2 matrix X whose condition is wanted
    let cols: [[f64; 2]; 2] = if values[0].1 == 0.0 {
        let unit = |v: [f64; 4]| {
            let n = v[0].hypot(v[1]);
            [v[0] / n, v[1] / n]
        };
        [
            unit(vector(values[0].0, 0.0)),
            unit(vector(values[1].0, 0.0)),
        ]
    } else {
        let v = vector(values[0].0, values[0].1);
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        [[v[0] / n, v[1] / n], [v[2] / n, v[3] / n]]
    };
    let (p, q, r, s) = (cols[0][0], cols[1][0], cols[0][1], cols[1][1]);
    let f = p * p + q * q + r * r + s * s;
    let det = (p * s - q * r).abs();
    let root = (f * f - 4.0 * det * det).max(0.0).sqrt();
    let big = ((f + root) / 2.0).sqrt();
    let kappa = 1.01 * big * big / det;
    (kappa.is_finite() && kappa >= 1.0).then_some((values, kappa))
}

/// Eigenvalues of a small matrix (closed form up to 2 × 2).
fn eigenvalues_small(h: Mat<f64>) -> Option<Vec<(f64, f64)>> {
    match h.nrows() {
        1 => Some(vec![(h[(0, 0)], 0.0)]),
        2 => {
            let (a, b, c, d) = (h[(0, 0)], h[(0, 1)], h[(1, 0)], h[(1, 1)]);
            let (mean, half) = (0.5 * (a + d), 0.5 * (a - d));
            let disc = half * half + b * c;
            Some(if disc >= 0.0 {
                let r = disc.sqrt();
                vec![(mean + r, 0.0), (mean - r, 0.0)]
            } else {
                let r = (-disc).sqrt();
                vec![(mean, r), (mean, -r)]
            })
        }
        _ => {
            let (re, im, _) = eigen_real(&h)?;
            Some(re.into_iter().zip(im).collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::interior::matrix_products;
    use super::*;

    /// B = diag(0, g) with the first watched and Y = [[0, a], [b, 0]]: the eigenvalues
    /// g/2 ± √(g²/4 + ab). With ab < 0 each moves by exactly g/2 − √(g²/4 − |ab|) towards
    /// the other, which is what both radii are (the roots' sum is g and their product
    /// |ab|), until they meet at 4|ab| = g², where the argument must stop; with ab > 0 they
    /// move apart by less.
    /// Groups `gap` apart, the others far from the axis.
    fn far_off_axis(gap: f64) -> Apart {
        Apart { off_axis: 1e9, gap }
    }

    /// Block bounds ‖Y_II‖, ‖Y_IJ‖, ‖Y_JI‖, ‖Y_JJ‖ (the whole not used by `separated`).
    fn blocks(ii: f64, ij: f64, ji: f64, jj: f64) -> Split {
        Split {
            whole: f64::INFINITY,
            ii,
            ij,
            ji,
            jj,
        }
    }

    #[test]
    fn the_split_radii_are_exact_for_two_eigenvalues_pulled_together() {
        let g = 10.0;
        let apart = far_off_axis(g);
        let split = |a: f64, b: f64| blocks(0.0, a.abs(), b.abs(), 0.0);
        for (a, b) in [(4.0, -2.0), (-1.0, 20.0), (0.5, -0.5), (5.0, -4.99)] {
            let r = separated(split(a, b), apart).unwrap();
            let exact = 0.5 * g - (0.25 * g * g + a * b).sqrt();
            let close = |x: f64| (x - exact).abs() <= 2e-12 * exact + 1e-14 * g;
            assert!(close(r.watched) && close(r.others), "{a} {b}: {r:?}");
            // apart: the true moves are smaller than the radii
            let moved = (0.25 * g * g + a.abs() * b.abs()).sqrt() - 0.5 * g;
            let r = separated(split(a.abs(), b.abs()), apart).unwrap();
            assert!(moved <= r.watched && moved <= r.others, "{a} {b}: {r:?}");
        }
        // where the two would meet, and past it, nothing is proven
        assert!(separated(split(5.0, -5.0), apart).is_none());
        assert!(separated(split(6.0, -5.0), apart).is_none());
        // nor where the others' discs would reach the axis
        let near_axis = Apart {
            off_axis: 0.5,
            gap: g,
        };
        assert!(separated(split(4.0, -2.0), near_axis).is_none());
    }

    /// B = diag(0, g) and Y = [[ρ_I, a], [b, −ρ_J]] with ab = −c: the characteristic
    /// polynomial of B + Y is the quadratic `separated` solves, so its eigenvalues are
    /// r* and r** themselves, the watched one moved by exactly the watched radius and the
    /// other by exactly the others' radius, g − r** (each block in its place: swapping
    /// ρ_I and ρ_J, or the roots, is off here). Past the guards nothing is proven: the
    /// groups' discs overlapping (g ≤ ρ_I + ρ_J), the two roots meeting, a NaN anywhere.
    #[test]
    fn the_split_radii_are_met_by_a_two_by_two_with_every_block() {
        let g = 10.0;
        let apart = far_off_axis(g);
        for (ri, rj, a, b) in [
            (1.0, 2.5, 4.0, -0.5),
            (2.5, 1.0, -0.3, 6.0),
            (0.2, 3.0, 2.0, -2.0),
        ] {
            let r = separated(blocks(ri, f64::abs(a), f64::abs(b), rj), apart).unwrap();
            // the eigenvalues of [[ρ_I, a], [b, g − ρ_J]] from its trace and determinant
            let (tr, det) = (ri + g - rj, ri * (g - rj) - a * b);
            let root = (tr * tr - 4.0 * det).sqrt();
            let (low, high) = ((tr - root) / 2.0, (tr + root) / 2.0);
            let close = |x: f64, e: f64| (x - e).abs() <= 1e-11 * g;
            assert!(close(r.watched, low), "{ri} {rj}: {r:?} against {low}");
            assert!(
                close(r.others, g - high),
                "{ri} {rj}: {r:?} against {}",
                g - high
            );
        }
        let y = |ii: f64, jj: f64, ij: f64, ji: f64| blocks(ii, ij, ji, jj);
        // g − ρ_I − ρ_J < 0 while the discriminant is positive: the roots are not radii
        assert!(separated(y(6.0, 6.0, 0.1, 0.1), apart).is_none());
        // the two roots meeting: (g − ρ_I − ρ_J)² = 4c
        assert!(separated(y(3.0, 5.0, 1.0, 1.0), apart).is_none());
        for k in 0..4 {
            let mut v = [1.0, 1.0, 1.0, 1.0];
            v[k] = f64::NAN;
            assert!(
                separated(y(v[0], v[1], v[2], v[3]), apart).is_none(),
                "NaN at {k}"
            );
        }
        let nan_gap = Apart {
            off_axis: 1e9,
            gap: f64::NAN,
        };
        assert!(separated(y(1.0, 1.0, 1.0, 1.0), nan_gap).is_none());
    }

    /// Deterministic numbers in [−1, 1).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// B block diagonal (two watched: a real eigenvalue and a pair; the others real and
    /// one pair) plus a random Y whose blocks have chosen sizes, Y_IJ large and Y_JI small
    /// as along the bench path; the eigenvalues of B + Y from faer against the radii
    /// `separated` proves from the blocks' exact 2-norms: as many within the watched
    /// radius of the watched eigenvalues as were watched, every other one within the
    /// others' radius of the others. Most cases are beyond one disc for all (‖Y‖₂ above
    /// half the gap), so the split argument is what proves them.
    #[test]
    fn the_split_radii_contain_the_eigenvalues_of_random_perturbations() {
        let watched = [(-1.0, 0.0), (-2.0, 1.5), (-2.0, -1.5)];
        let others = [-20.0, -24.0, -31.0, -40.0, -55.0, -70.0, -90.0];
        let pair = (-45.0, 6.0);
        let (p, m) = (3, 3 + others.len() + 2);
        let mut b = Mat::<f64>::zeros(m, m);
        b[(0, 0)] = watched[0].0;
        for (k, (re, im)) in [(1, watched[1]), (p + others.len(), pair)] {
            b[(k, k)] = re;
            b[(k + 1, k + 1)] = re;
            b[(k, k + 1)] = im;
            b[(k + 1, k)] = -im;
        }
        for (k, &v) in others.iter().enumerate() {
            b[(p + k, p + k)] = v;
        }
        let mut all_others: Vec<(f64, f64)> = others.iter().map(|&v| (v, 0.0)).collect();
        all_others.extend([pair, (pair.0, -pair.1)]);
        let gap = watched
            .iter()
            .flat_map(|w| all_others.iter().map(move |z| (z.0 - w.0).hypot(z.1 - w.1)))
            .fold(f64::INFINITY, f64::min);
        let apart = Apart {
            off_axis: 20.0,
            gap,
        };
        let norm = |y: &Mat<f64>, r: usize, c: usize, nr: usize, nc: usize| {
            y.submatrix(r, c, nr, nc).singular_values().unwrap()[0]
        };
        let mut rng = Lcg(7);
        let (mut proven, mut beyond_plain) = (0, 0);
        for case in 0..300 {
            let size = [
                2.0 * (rng.next() + 1.0),
                15.0 * (rng.next() + 1.0),
                0.1 * (rng.next() + 1.0),
                3.0 * (rng.next() + 1.0),
            ];
            let mut y = Mat::from_fn(m, m, |_, _| rng.next());
            let blocks = [
                (0, 0, p, p, 2),
                (0, p, p, m - p, 0),
                (p, 0, m - p, p, 1),
                (p, p, m - p, m - p, 3),
            ];
            for &(r, c, nr, nc, k) in &blocks {
                let scale = size[k] / norm(&y, r, c, nr, nc);
                for i in r..r + nr {
                    for j in c..c + nc {
                        y[(i, j)] *= scale;
                    }
                }
            }
            let split = Split {
                whole: y.singular_values().unwrap()[0],
                ii: norm(&y, 0, 0, p, p),
                ij: norm(&y, 0, p, p, m - p),
                ji: norm(&y, p, 0, m - p, p),
                jj: norm(&y, p, p, m - p, m - p),
            };
            let Some(r) = separated(split, apart) else {
                continue;
            };
            proven += 1;
            beyond_plain += usize::from(split.whole > apart.limit());
            let eig = (&b + &y).eigenvalues().unwrap();
            let dist = |z: &faer::c64, set: &[(f64, f64)]| {
                set.iter()
                    .map(|w| (z.re - w.0).hypot(z.im - w.1))
                    .fold(f64::INFINITY, f64::min)
            };
            let slack = 1e-9;
            let near = eig
                .iter()
                .filter(|z| dist(z, &watched) <= r.watched + slack)
                .count();
            assert_eq!(near, p, "case {case}: {split:?} {r:?}");
            for z in eig.iter().filter(|z| dist(z, &watched) > r.watched + slack) {
                assert!(
                    dist(z, &all_others) <= r.others + slack,
                    "case {case}: {z:?}, {r:?}"
                );
            }
        }
        // (seen: 249 proven, 154 of them beyond one disc for all)
        assert!(
            proven >= 150 && beyond_plain >= 100,
            "{proven} proven, {beyond_plain} beyond"
        );
    }

    /// ‖H Y − Y B‖ for the layout `eigen_real` and `eigen_small` share.
    fn eigen_defect(h: &Mat<f64>, re: &[f64], im: &[f64], y: &Mat<f64>) -> f64 {
        let blocks = blocks_of(re, im);
        decomposition_defect(h, y, &blocks)
    }

    #[test]
    fn closed_form_small_eigenpairs_satisfy_h_y_equals_y_b() {
        let cases = [
            vec![-3.5],
            vec![1.0, 2.0, 0.5, -3.0],
            vec![-4.0, 0.1, 0.2, -4.5],
            vec![0.3, -7.0, 2.0, 0.1],
            vec![-1.0, 5.0, -0.2, -1.3],
            vec![2.0, 1e-3, 0.0, 1.0],
            vec![0.0, 3.0, -3.0, 0.0],
        ];
        for c in cases {
            let n = if c.len() == 1 { 1 } else { 2 };
            let h = Mat::from_fn(n, n, |r, k| c[r * n + k]);
            let (re, im, y) = eigen_small(&h).unwrap();
            let scale = c.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            let defect = eigen_defect(&h, &re, &im, &y) / y.norm_l2();
            assert!(defect < 1e-14 * scale, "{c:?}: defect {defect:e}");
            // the same eigenvalues as the general path
            let (gre, gim, _) = eigen_real(&h).unwrap();
            let key = |r: &[f64], i: &[f64]| {
                let mut v: Vec<(f64, f64)> = r.iter().copied().zip(i.iter().copied()).collect();
                v.sort_by(|a, b| a.partial_cmp(b).unwrap());
                v
            };
            for (a, b) in key(&re, &im).iter().zip(&key(&gre, &gim)) {
                assert!((a.0 - b.0).abs() < 1e-12 * scale && (a.1 - b.1).abs() < 1e-12 * scale);
            }
        }
        // a multiple eigenvalue with one eigenvector has no basis of them
        let jordan = Mat::from_fn(2, 2, |r, k| [[2.0, 1.0], [0.0, 2.0]][r][k]);
        assert!(eigen_small(&jordan).is_none());
    }

    #[test]
    fn the_two_norm_bound_is_the_smaller_of_two_upper_bounds() {
        // not a multiple of four, so that the sums' remainder path runs too
        let m = 41;
        // an arrow (a full first row and column, as the boundary rows and columns of a
        // spectral operator are heavy): the Frobenius norm, √(2m − 1), is the smaller
        // bound against m; a diagonal matrix: the row and column sums are
        let arrow = Mat::from_fn(m, m, |i, j| {
            if i == 0 || j == 0 {
                1.0 + 0.1 * libm::sin((i + 2 * j) as f64)
            } else {
                0.0
            }
        });
        let diagonal = Mat::from_fn(
            m,
            m,
            |i, j| if i == j { 1.0 + 0.01 * i as f64 } else { 0.0 },
        );
        let dense = Mat::from_fn(m, m, |i, j| {
            libm::sin(1.0 + 0.37 * (i * i) as f64 + 1.91 * j as f64)
        });
        for (a, frobenius_smaller) in [(&arrow, true), (&diagonal, false)] {
            let zero = Mat::<f64>::zeros(m, m);
            let bound = norm2_bound(a, None);
            assert_eq!(bound, norm2_bound(a, Some(&zero)));
            let sv = a.singular_values().unwrap();
            assert!(bound >= sv[0], "bound {bound} below ‖A‖₂ = {}", sv[0]);
            let frobenius = a.norm_l2();
            let ones = (0..m)
                .map(|j| (0..m).map(|i| a[(i, j)].abs()).sum::<f64>())
                .fold(0.0, f64::max);
            let infs = (0..m)
                .map(|i| (0..m).map(|j| a[(i, j)].abs()).sum::<f64>())
                .fold(0.0, f64::max);
            let product = (ones * infs).sqrt();
            let expected = frobenius.min(product);
            assert!(
                (bound - expected).abs() <= 1e-11 * expected,
                "{bound} vs {expected}"
            );
            assert_eq!(frobenius < product, frobenius_smaller);
        }
        // of a difference: the bound of A − B, not of A
        let shifted = Mat::from_fn(m, m, |i, j| dense[(i, j)] + if i == j { 0.5 } else { 0.0 });
        let d = norm2_bound(&shifted, Some(&dense));
        assert!((d - 0.5).abs() < 1e-12, "{d}");
    }

    #[test]
    fn the_wide_and_portable_norm_bounds_give_the_same_bits() {
        for (r, c) in [(1, 1), (5, 3), (63, 63), (66, 65)] {
            let a = Mat::from_fn(r, c, |i, j| libm::sin(0.7 + (3 * i + 5 * j) as f64) * 1e3);
            let b = Mat::from_fn(r, c, |i, j| a[(i, j)] + 1e-3 * libm::cos((i * j) as f64));
            for other in [None, Some(&b)] {
                // `norm2_bound` takes the AVX2 copy where the CPU has it; the inlined
                // body here is compiled without it
                let mut rows = vec![0.0; r];
                let portable = norm2_bound_impl(&a, other, &mut rows);
                assert_eq!(
                    norm2_bound(&a, other).to_bits(),
                    portable.to_bits(),
                    "{r}×{c}"
                );
            }
        }
    }

    /// A NaN entry makes the bound NaN (the maxima of the sums would drop it, and a
    /// finite bound would let a NaN S be followed), wherever it stands.
    #[test]
    fn a_nan_entry_makes_the_norm_bound_nan() {
        let a = Mat::from_fn(9, 9, |i, j| (i as f64 - j as f64) * 0.3);
        for (i, j) in [(0, 0), (4, 7), (8, 8)] {
            let mut bad = a.clone();
            bad[(i, j)] = f64::NAN;
            assert!(norm2_bound(&bad, None).is_nan(), "({i}, {j})");
            assert!(norm2_bound(&bad, Some(&a)).is_nan(), "({i}, {j}) less a");
            assert!(norm2_bound(&a, Some(&bad)).is_nan(), "a less ({i}, {j})");
        }
        assert!(norm2_bound(&a, None).is_finite());
    }

    /// The AVX2 copy of the Gram–Schmidt step gives the same bits as the portable one
    /// (an identity of the two copies: no fused operations in either).
    #[test]
    fn the_wide_and_portable_gram_schmidt_give_the_same_bits() {
        let m = 63;
        let vectors: Vec<Vec<f64>> = (0..7)
            .map(|v| {
                (0..m)
                    .map(|i| libm::sin(0.3 * (i * (v + 1)) as f64 + v as f64))
                    .collect()
            })
            .collect();
        let (mut wide, mut portable) = (Vec::new(), Vec::new());
        for v in &vectors {
            assert_eq!(
                extend_orthonormal(&mut wide, v.clone()),
                extend_orthonormal_impl(&mut portable, v.clone())
            );
        }
        assert_eq!(wide.len(), 7);
        for (a, b) in wide.iter().zip(&portable) {
            assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
    }

    #[test]
    fn inverse_iteration_finds_the_real_eigenpairs_nearest_the_shifts() {
        // H = Q diag(λ) Q⁻¹ with a non-orthogonal Q: eigenvalues known exactly
        let lambda = [-1.0, -5.0, 30.0, 200.0];
        let q = Mat::from_fn(4, 4, |i, j| {
            if i == j {
                1.0
            } else {
                0.3 * libm::sin((1 + i + 3 * j) as f64)
            }
        });
        use faer::linalg::solvers::DenseSolveCore;
        let qinv = q.as_ref().partial_piv_lu().inverse();
        let d = Mat::from_fn(4, 4, |i, j| if i == j { lambda[i] } else { 0.0 });
        let h = &q * &d * &qinv;
        let (re, im, y) = nearest_real(&h, &[-1.001, -4.99]).unwrap();
        assert_eq!(im, vec![0.0, 0.0]);
        for (c, want) in [-1.0, -5.0].into_iter().enumerate() {
            assert!((re[c] - want).abs() < 1e-12, "{} for {want}", re[c]);
            // H y = λ y for the returned unit vector
            let defect: f64 = (0..4)
                .map(|i| {
                    let hy: f64 = (0..4).map(|k| h[(i, k)] * y[(k, c)]).sum();
                    (hy - re[c] * y[(i, c)]).powi(2)
                })
                .sum::<f64>()
                .sqrt();
            assert!(defect < 1e-12, "defect {defect:e}");
        }
        // two shifts on one eigenvalue, and a complex pair nearest: refused
        assert!(nearest_real(&h, &[-1.001, -0.999]).is_none());
        // (the pair ±i mixed with the real eigenvectors by the same Q, so that no unit
        // start vector lies in its invariant plane)
        let rotation = Mat::from_fn(4, 4, |i, j| match (i, j) {
            (0, 1) => -1.0,
            (1, 0) => 1.0,
            (2, 2) => 5.0,
            (3, 3) => 6.0,
            _ => 0.0,
        });
        let mixed = &q * &rotation * &qinv;
        assert!(nearest_real(&mixed, &[0.01]).is_none());
    }

    /// S = X diag(λ) X⁻¹ (m × m, X a non-orthogonal perturbation of I): eigenvalues
    /// known exactly, eigenvectors the columns of X.
    fn known_spectrum(m: usize, lambda: impl Fn(usize) -> f64) -> (Mat<f64>, Mat<f64>) {
        use faer::linalg::solvers::DenseSolveCore;
        let x = Mat::from_fn(m, m, |i, j| {
            f64::from(u8::from(i == j)) + 0.1 * libm::sin((1 + 2 * i + 5 * j) as f64)
        });
        let d = Mat::from_fn(m, m, |i, j| if i == j { lambda(i) } else { 0.0 });
        let s = &x * &d * x.as_ref().partial_piv_lu().inverse();
        (s, x)
    }

    /// S x for each x.
    fn times(s: &Mat<f64>, xs: &[Vec<f64>]) -> Vec<Vec<f64>> {
        xs.iter()
            .map(|x| {
                let mut out = vec![0.0; s.nrows()];
                mat_vec_into(s, x, &mut out);
                out
            })
            .collect()
    }

    /// S written out, as the tracker holds it.
    fn written(s: &Mat<f64>) -> Interior<'static> {
        Interior::from_matrix(s.clone())
    }

    /// A followed subspace's basis and its products with S, as columns.
    fn basis_and_products(f: &Followed) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let cols = |m: &Mat<f64>| (0..m.ncols()).map(|c| m.col_as_slice(c).to_vec()).collect();
        (cols(&f.basis), cols(&f.products))
    }

    /// ‖a − b‖₂ over columns.
    fn distance(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    #[test]
    fn gram_schmidt_alongside_keeps_the_products_and_reports_the_growth() {
        let (s, _) = known_spectrum(12, |i| -(i as f64) - 0.5);
        let mut rng = Lcg(7);
        let base: Vec<Vec<f64>> = (0..3)
            .map(|_| (0..12).map(|_| rng.next()).collect())
            .collect();
        let near = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter().zip(b).map(|(x, y)| x + 1e-3 * y).collect()
        };
        // well-separated columns: w = S v kept to rounding, no growth beyond the
        // columns' own lengths
        let mut v = base.clone();
        let mut w = times(&s, &v);
        let grown = orthonormalize_alongside(&mut v, &mut w).unwrap();
        assert!(grown < 3.0, "grown {grown}");
        assert!(
            distance(&w, &times(&s, &v)) < 1e-13,
            "{:e}",
            distance(&w, &times(&s, &v))
        );
        // the second column within 1e-3 of the first and the third within 1e-3 of
        // their span: each divided by about 1e3, so the growth is about 1e6 (the
        // largest factor alone would say 1e3)
        let mut v = base.clone();
        v[1] = near(&base[0], &base[1]);
        v[2] = near(&v[1], &base[2]);
        let mut w = times(&s, &v);
        let grown = orthonormalize_alongside(&mut v, &mut w).unwrap();
        assert!(grown > 1e5 && grown < 1e8, "grown {grown}");
        for (i, vi) in v.iter().enumerate() {
            for (j, vj) in v.iter().enumerate() {
                let want = f64::from(u8::from(i == j));
                assert!((dot(vi, vj) - want).abs() < 1e-14, "({i}, {j})");
            }
        }
        // w is still S v, to S's rounding grown by at most `grown`
        let err = distance(&w, &times(&s, &v));
        assert!(err < grown * 1e-14, "{err:e} with growth {grown:e}");
        // dependent columns: refused
        let mut v = vec![base[0].clone(), base[0].clone()];
        let mut w = v.clone();
        assert!(orthonormalize_alongside(&mut v, &mut w).is_none());
    }

    #[test]
    fn nearly_parallel_ritz_vectors_get_fresh_products() {
        // two eigenvectors 1e-5 apart (S non-normal, entries up to 1e4): the Ritz
        // vectors of their exact invariant plane are divided by about 1e5 when
        // orthonormalised, so S V is formed anew rather than from S K (whose rounding,
        // about 1e-12, would grow to about 1e-7)
        let m = 10;
        let x = Mat::from_fn(m, m, |i, j| match (i, j) {
            (1, 1) => 1e-5,
            (0, 1) => 1.0,
            _ => f64::from(u8::from(i == j)),
        });
        use faer::linalg::solvers::DenseSolveCore;
        let d = Mat::from_fn(m, m, |i, j| match (i, j) {
            (0, 0) => -1.0,
            (1, 1) => -1.1,
            _ if i == j => -3.0 - i as f64,
            _ => 0.0,
        });
        let s = &x * &d * x.as_ref().partial_piv_lu().inverse();
        // (the plane's basis turned by 45°, so that S K carries rounding: S times a unit
        // vector would be one of its columns, exact)
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let k: Vec<Vec<f64>> = [[h, h], [h, -h]]
            .iter()
            .map(|c| (0..m).map(|r| if r < 2 { c[r] } else { 0.0 }).collect())
            .collect();
        let sk = matrix_products(&s, k.iter().map(|c| &c[..]));
        let found = ritz_on(&written(&s), &k, &sk, &[(-1.0, 0.0), (-1.1, 0.0)]).unwrap();
        let (v, sv) = basis_and_products(&found);
        let err = distance(&sv, &times(&s, &v));
        assert!(err < 1e-10, "S V off by {err:e}");
        // the exact plane: residual at rounding, both Ritz values exact
        let mut values: Vec<f64> = found.ritz.iter().map(|z| z.0).collect();
        values.sort_by(f64::total_cmp);
        assert!(
            (values[0] + 1.1).abs() < 1e-6 && (values[1] + 1.0).abs() < 1e-6,
            "{values:?}"
        );
    }

    #[test]
    fn one_davidson_step_with_an_earlier_factorisation_cuts_the_residual() {
        // lead −0.5, the rest spread to −60 as a discretised operator's are
        let m = 40;
        let (s, x) = known_spectrum(m, |i| if i == 0 { -0.5 } else { -1.5 * i as f64 });
        let mut rng = Lcg(3);
        // the lead eigenvector with a 1e-6 error: what the last points' space gives
        let mut v: Vec<f64> = (0..m).map(|r| x[(r, 0)] + 1e-6 * rng.next()).collect();
        let norm = dot(&v, &v).sqrt();
        v.iter_mut().for_each(|a| *a /= norm);
        let space = |v: &Vec<f64>| {
            let k = vec![v.clone()];
            let sk = matrix_products(&s, k.iter().map(|c| &c[..]));
            let found = ritz_on(&written(&s), &k, &sk, &[(-0.5, 0.0)]).unwrap();
            HistorySpace { k, sk, found }
        };
        let first = space(&v).found;
        let (before, off_before) = (first.lead_residual, (first.lead[0].0 + 0.5).abs());
        // the factorisation of an earlier point's S − σI: S moved by 1e-3 in each entry
        // since, and the lead by 0.1 from the shift (where the shift lies within S's move
        // of the lead, the factor is nearly singular in another direction than the lead's
        // and the step gains nothing: 9.4e-5 → 9.4e-5 at a shift 1e-3 off; the tracker
        // then factorises anew)
        let moved = Mat::from_fn(m, m, |i, j| {
            s[(i, j)] + 1e-3 * libm::cos((i * m + j) as f64)
        });
        let mut lu = Lu::from_owned(Mat::identity(m, m));
        let sigma = -0.5 + 0.1;
        lu.refactor_with(|a| {
            a.copy_from(&moved);
            for i in 0..m {
                a[(i, i)] -= sigma;
            }
        });
        let after = corrected(&written(&s), &[(-0.5, 0.0)], space(&v), &mut lu).unwrap();
        assert!(
            after.lead_residual < 1e-2 * before,
            "residual {before:e} → {:e}",
            after.lead_residual
        );
        // and the lead's value with it
        let off_after = (after.lead[0].0 + 0.5).abs();
        assert!(
            off_after < 1e-2 * off_before,
            "{off_before:e} → {off_after:e}"
        );
        // no preconditioner (the identity: one step of a plain Krylov space) gains
        // little, so the factorisation is what does it
        let mut plain = Lu::from_owned(Mat::identity(m, m));
        plain.refactor_with(|a| a.copy_from(&Mat::<f64>::identity(m, m)));
        let unpreconditioned =
            corrected(&written(&s), &[(-0.5, 0.0)], space(&v), &mut plain).unwrap();
        assert!(
            unpreconditioned.lead_residual > 0.1 * before,
            "plain step {before:e} → {:e}",
            unpreconditioned.lead_residual
        );
        // a preconditioner that gives NaN leaves the space as it was
        let mut broken = Lu::from_owned(Mat::identity(m, m));
        broken.refactor_with(|a| a.copy_from(&Mat::<f64>::from_fn(m, m, |_, _| f64::NAN)));
        let same = corrected(&written(&s), &[(-0.5, 0.0)], space(&v), &mut broken).unwrap();
        assert_eq!(same.lead_residual, before);
    }

    #[test]
    fn one_davidson_step_corrects_every_followed_vector() {
        // two followed eigenvalues, −0.5 and −2, each vector 1e-6 off; the space the
        // last points give is their span and one more direction near them
        let m = 40;
        let (s, x) = known_spectrum(m, |i| match i {
            0 => -0.5,
            1 => -2.0,
            _ => -1.5 * (i + 1) as f64,
        });
        let mut rng = Lcg(11);
        let mut k: Vec<Vec<f64>> = Vec::new();
        for c in [0, 1, 2] {
            let v: Vec<f64> = (0..m).map(|r| x[(r, c)] + 1e-6 * rng.next()).collect();
            assert!(extend_orthonormal(&mut k, v));
        }
        let last = [(-0.5, 0.0), (-2.0, 0.0)];
        let space = || {
            let sk = matrix_products(&s, k.iter().map(|c| &c[..]));
            let found = ritz_on(&written(&s), &k, &sk, &last).unwrap();
            HistorySpace {
                k: k.clone(),
                sk,
                found,
            }
        };
        let before = space().found;
        let moved = Mat::from_fn(m, m, |i, j| {
            s[(i, j)] + 1e-3 * libm::cos((i * m + j) as f64)
        });
        let mut lu = Lu::from_owned(Mat::identity(m, m));
        lu.refactor_with(|a| {
            a.copy_from(&moved);
            for i in 0..m {
                a[(i, i)] -= -0.4;
            }
        });
        let after = corrected(&written(&s), &last, space(), &mut lu).unwrap();
        // the whole subspace's residual, not only the lead's, falls (1.7e-4 → 2.3e-6
        // and 1.2e-4 → 8.7e-7 seen: the factorisation's shift lies nearer the lead)
        assert!(
            after.residual < 0.05 * before.residual
                && after.lead_residual < 0.05 * before.lead_residual,
            "residuals {:e}, {:e} → {:e}, {:e}",
            before.residual,
            before.lead_residual,
            after.residual,
            after.lead_residual
        );
        // an orthonormal basis with its products
        let (v, sv) = basis_and_products(&after);
        for (i, vi) in v.iter().enumerate() {
            for (j, vj) in v.iter().enumerate() {
                let want = f64::from(u8::from(i == j));
                assert!((dot(vi, vj) - want).abs() < 1e-14, "({i}, {j})");
            }
        }
        assert!(distance(&sv, &times(&s, &v)) < 1e-12);
        // and both Ritz values' errors with them
        let off = |f: &Followed| {
            let mut values: Vec<f64> = f.ritz.iter().map(|z| z.0).collect();
            values.sort_by(f64::total_cmp);
            (values[0] + 2.0).abs().max((values[1] + 0.5).abs())
        };
        assert!(
            off(&after) < 0.05 * off(&before),
            "{:e} → {:e}",
            off(&before),
            off(&after)
        );
    }

    #[test]
    fn the_closed_form_2x2_agrees_with_the_general_path() {
        let cases = [
            [1.0, 2.0, 0.5, -3.0],
            [-4.0, 0.1, 0.2, -4.5],
            [0.3, -7.0, 2.0, 0.1],
            [-1.0, 5.0, -0.2, -1.3],
            [2.0, 1e-3, 0.0, 1.0],
        ];
        for [a, b, c, d] in cases {
            let h = Mat::from_fn(2, 2, |r, col| [[a, b], [c, d]][r][col]);
            let (values, kappa) = ritz_2x2(&h).unwrap();
            let (re, im, y) = eigen_real(&h).unwrap();
            let blocks = blocks_of(&re, &im);
            let mut general: Vec<(f64, f64)> = blocks.iter().flat_map(|b| b.values()).collect();
            let mut closed = values.clone();
            let key = |z: &(f64, f64)| (z.0, z.1);
            general.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
            closed.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
            for (g, c) in general.iter().zip(&closed) {
                assert!(
                    (g.0 - c.0).abs() < 1e-12 && (g.1 - c.1).abs() < 1e-12,
                    "{g:?} {c:?}"
                );
            }
            if im.iter().all(|&v| v == 0.0) {
                // real eigenvectors are unique up to sign: the condition numbers agree
                let (_, k, _) = conditioning(&y, &blocks).unwrap();
                assert!((k - kappa).abs() < 1e-9 * k, "{k} vs {kappa}");
            } else {
                assert!(kappa >= 1.0 && kappa.is_finite());
            }
        }
    }

    /// Along a path of one operator's states (N = 24, the gain and the shape moving a
    /// little at each point), points whose factors hold a NaN or an infinity give `None`
    /// and leave the tracker's results as they were: every other point classifies to the
    /// same bits, with the same counts, as without them. The bad points come before the
    /// first reference, just after it (no factorisation kept yet) and along the path:
    /// with ∞ in L's interior rows (the clamp's column or another), with NaN in the load
    /// and in its affine form (the bound refuses it), with NaN in the load only (the
    /// products refuse it), and from another grid (N = 16, ∞ in L). Seen failing with the guard
    /// before the full decomposition removed (the unwritten storage decomposed in place of
    /// S).
    #[test]
    fn a_point_whose_factors_are_not_finite_leaves_the_tracker_as_it_was() {
        use super::super::{Operator, System};
        use crate::model::Params;
        use crate::spectral::Grid;
        // L with ∞ at one entry, and a form with another L
        let poisoned = |lin: &Mat<f64>, at: (usize, usize)| {
            let mut lin = lin.clone();
            lin[at] = f64::INFINITY;
            lin
        };
        fn with_lin<'a>(form: &Factored<'a>, lin: &'a Mat<f64>) -> Factored<'a> {
            Factored {
                lin,
                tip_row: form.tip_row,
                inv: form.inv,
                diag: form.diag.clone(),
            }
        }
        let shape = |n: usize, k: f64| -> Vec<f64> {
            (0..=n)
                .map(|i| {
                    let s = i as f64 / n as f64;
                    k * (2.0 * s).sin() + 0.3 * k * s * s
                })
                .collect()
        };
        let n = 24;
        let op = Operator::new(std::sync::Arc::new(Grid::new(n)), 0.22, 0.0);
        let other = Operator::new(std::sync::Arc::new(Grid::new(16)), 0.22, 0.0);
        let (mut clean, mut broken) = (StabilityTracker::default(), StabilityTracker::default());
        for step in 0..60 {
            let a = 0.5 + 0.002 * step as f64;
            let p = Params::kernel(8.0, a, 0.22, 0.0).without_contact();
            let k = 0.6 + 0.001 * step as f64;
            let theta = shape(n, k);
            let system = System::new(&op, &p);
            let factored = || system.interior_factored(&theta).unwrap();
            if step <= 1 || step % 7 == 3 {
                let (form, point) = factored();
                let lin = poisoned(form.lin, (7, if step % 2 == 0 { 0 } else { 11 }));
                let bad = broken.classify_factored(with_lin(&form, &lin), point);
                assert!(bad.is_none(), "step {step}");
                // NaN in the load: with its affine form, and with the point's form clean
                for clean_point in [false, true] {
                    let (mut form, point) = factored();
                    form.diag[5] = f64::NAN;
                    let point = if clean_point {
                        point
                    } else {
                        AffinePoint::new(op.affine_shape(), false, a, form.diag.clone())
                    };
                    let got = broken.classify_factored(form, point);
                    assert!(got.is_none(), "step {step}, clean point {clean_point}");
                }
                let small = System::new(&other, &p);
                let (form, point) = small.interior_factored(&shape(16, k)).unwrap();
                let lin = poisoned(form.lin, (3, 4));
                let bad = broken.classify_factored(with_lin(&form, &lin), point);
                assert!(bad.is_none(), "step {step}");
            }
            let (form, point) = factored();
            let x = clean.classify_factored(form, point).unwrap();
            let (form, point) = factored();
            let y = broken.classify_factored(form, point).unwrap();
            assert_eq!(x.unstable, y.unstable, "step {step}");
            assert_eq!(x.leading.to_bits(), y.leading.to_bits(), "step {step}");
        }
        assert_eq!(clean.counts, broken.counts);
        let c = clean.counts;
        assert!(c.followed >= 50 && c.by_history > 0, "{c:?}");
    }
}
