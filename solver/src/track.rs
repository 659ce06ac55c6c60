//! The slab track: two Timoshenko rails on fasteners spread over each rail seat, each seat's
//! slab segment a rigid body (heave and roll) on the CA-mortar layer.
//!
//! Both rails share one mesh, fine (the requested element length) around the wheel's path and
//! coarser towards the clamped rail ends. The rails' dofs are stored in contiguous blocks for the
//! dynamic kernel ([`Rails`]); the static solve renumbers them along the track, where the
//! stiffness matrix is banded.

use crate::beam::{ElementStiffness, Section, interior_compliance, lumped_mass, shape, shear_parameter};
use crate::model::{Combo, Model};
use crate::rails::{Rails, Seat};
use crate::params::{GRAVITY, RunParams, TrackParams};

/// Lateral position of the two rails (and rolling circles, axle boxes), sign of y.
pub const SIDE_Y: [f64; 2] = [-1.0, 1.0];

/// Where the track's pieces sit in the model.
#[derive(Clone, Debug)]
pub struct TrackLayout {
    /// Node positions along the track, m (shared by both rails).
    pub node_x: Vec<f64>,
    /// Rails and fasteners (the hot kernel).
    pub rails: Rails,
    /// Shear parameter Φ of each element (between node e and e + 1).
    pub element_phi: Vec<f64>,
    /// Rail-seat centres, m.
    pub seat_x: Vec<f64>,
    /// Number of track dofs (they come first in the model).
    pub n_dofs: usize,
    /// Position of each track dof in track order (node by node: left w, θ, right w, θ, then a
    /// seat's slab heave and roll after its centre node), where the stiffness is banded.
    pub banded_order: Vec<usize>,
    /// Smallest element length, m (in the fine zone).
    pub fine_element_m: f64,
    /// Rail section.
    pub section: Section,
    /// Compliance of the rail at the contact beyond the beam's, m/N, in series with the Hertz
    /// spring: the head on its web when `track.rail_head` is enabled, else 0.
    pub local_compliance_m_per_n: f64,
}

/// A point on a rail where a wheel touches it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RailPoint {
    pub element: usize,
    /// Shape functions on [w_e, θ_e, w_e+1, θ_e+1].
    pub weights: [f64; 4],
    /// Deflection per unit force inside the element, m/N (see [`interior_compliance`]).
    pub compliance_m_per_n: f64,
}

/// Span of track the wheel rolls over, and the weld, in track coordinates (m): seat k sits at
/// x = k·spacing, the weld centre at `weld_position_m`.
#[derive(Clone, Copy, Debug)]
pub struct Path {
    pub start_m: f64,
    pub end_m: f64,
    pub weld_m: f64,
    /// The welds reach this far either side of the weld centre, m (the longer of the two rails).
    pub weld_reach_m: f64,
}

impl Path {
    pub fn of(p: &RunParams) -> Path {
        let reach = |r: &crate::params::RailProfile| match &r.measured {
            Some(m) => m.position_m[0].abs().max(m.position_m[m.position_m.len() - 1].abs()),
            None => 0.5 * r.wavelength_m,
        };
        Path {
            start_m: p.weld_position_m - p.start_before_weld_m,
            end_m: p.weld_position_m + p.end_after_weld_m,
            weld_m: p.weld_position_m,
            weld_reach_m: reach(&p.left).max(reach(&p.right)),
        }
    }
}

/// The fine mesh covers the weld and this much track either side of it, m: the impact, and the
/// landing of a wheel that flew over the weld, happen there.
pub const IMPACT_ZONE_M: f64 = 0.5;
/// Element growth per seat bay away from the impact zone; elements grow to at most
/// `MAX_COARSENING` times the fine length (under the wheel's path, over
/// `COARSE_BAYS_UNDER_PATH` bays only), so halving the fine length halves every element.
const GROWTH_PER_BAY: f64 = 1.5;
const MAX_COARSENING: f64 = 4.0;
/// Bays under the wheel's path that coarsen beyond the fine zone; farther under the path the
/// elements are fine again. Elements passing under the wheel excite it at speed / element
/// length: 0.13 m elements pass at 641 Hz at 300 km/h, on the axle's bending mode (644 Hz),
/// and 0.065 m ones at 150 km/h, and over a long start they ring it up (ABA peaks 1–4.7 %
/// off). Over two bays (1.3 m: at the default 0.65 m seat spacing the standard 1.8 m start lies
/// within them, its mesh as before) they move no peak by 0.5 %, and save a tenth of the
/// standard pass's work.
const COARSE_BAYS_UNDER_PATH: f64 = 2.0;

pub fn rail_section(t: &TrackParams) -> Section {
    let shear_modulus = t.rail_youngs_modulus_pa / (2.0 * (1.0 + t.rail_poisson));
    Section {
        ei: t.rail_youngs_modulus_pa * t.rail_inertia_m4,
        kga: t.rail_shear_coefficient * shear_modulus * t.rail_area_m2,
        mass_per_m: t.rail_mass_kg_per_m,
        rotary_per_m: t.rail_density_kg_per_m3 * t.rail_inertia_m4,
    }
}

/// Node positions: seat centres, seat-region edges, subdivided per bay.
pub fn mesh(p: &RunParams, path: Path) -> Vec<f64> {
    let t = &p.track;
    let s = t.seat_spacing_m;
    let le = p.numerics.element_length_m;
    let fine_lo = path.weld_m - path.weld_reach_m - IMPACT_ZONE_M;
    let fine_hi = path.weld_m + path.weld_reach_m + IMPACT_ZONE_M;
    let k_lo = ((path.start_m.min(fine_lo) - p.numerics.track_margin_m) / s).floor() as i64;
    let k_hi = ((path.end_m.max(fine_hi) + p.numerics.track_margin_m) / s).ceil() as i64;
    let half_w = 0.5 * t.seat_width_m;
    let mut x = vec![k_lo as f64 * s];
    for k in k_lo..k_hi {
        let a = k as f64 * s;
        let b = a + s;
        // Bays (counted from the fine zone) coarsen geometrically.
        let gap = if b < fine_lo {
            (fine_lo - b) / s
        } else if a > fine_hi {
            (a - fine_hi) / s
        } else {
            0.0
        };
        let under_path = b > path.start_m && a < path.end_m;
        let gap = if under_path && gap.ceil() > COARSE_BAYS_UNDER_PATH { 0.0 } else { gap };
        let len = le * GROWTH_PER_BAY.powf(gap.ceil()).min(MAX_COARSENING);
        let mut cuts = vec![a];
        if half_w > 0.0 {
            cuts.push(a + half_w);
            cuts.push(b - half_w);
        }
        cuts.push(b);
        for w in cuts.windows(2) {
            let n = ((w[1] - w[0]) / len - 1e-9).ceil().max(1.0) as usize;
            for i in 1..=n {
                x.push(w[0] + (w[1] - w[0]) * i as f64 / n as f64);
            }
        }
    }
    x
}

/// Node positions within one seat bay, m from the bay's first seat centre, every element at
/// most `element_length_m` long: the nodes after the bay's start, up to and including its end
/// (the next seat centre). Every bay of a run's window is meshed alike, so moving the window
/// by one bay maps the mesh onto itself.
pub fn bay_nodes(t: &TrackParams, element_length_m: f64) -> Vec<f64> {
    let (s, half_w) = (t.seat_spacing_m, 0.5 * t.seat_width_m);
    let mut cuts = vec![0.0];
    if half_w > 0.0 {
        cuts.push(half_w);
        cuts.push(s - half_w);
    }
    cuts.push(s);
    let mut x = Vec::new();
    for w in cuts.windows(2) {
        let n = ((w[1] - w[0]) / element_length_m - 1e-9).ceil().max(1.0) as usize;
        for i in 1..=n {
            x.push(w[0] + (w[1] - w[0]) * i as f64 / n as f64);
        }
    }
    x
}

/// Node positions of `bays` seat bays from seat `first_bay` (at `first_bay` × spacing, m), every
/// bay meshed by [`bay_nodes`].
pub fn window_mesh(t: &TrackParams, element_length_m: f64, first_bay: i64, bays: usize) -> Vec<f64> {
    let local = bay_nodes(t, element_length_m);
    let s = t.seat_spacing_m;
    let mut x = Vec::with_capacity(1 + bays * local.len());
    x.push(first_bay as f64 * s);
    for b in 0..bays as i64 {
        let a = (first_bay + b) as f64 * s;
        x.extend(local.iter().map(|l| a + l));
    }
    x
}

/// Builds the track on the nodes `node_x` (m, along the track; a node at every seat centre and
/// seat-region edge, the first and last at seat centres; [`mesh`] for a pass) into an empty
/// model: each rail's deflections then rotations as contiguous blocks, then the slab segments.
pub fn build_on(p: &RunParams, node_x: Vec<f64>, model: &mut Model) -> TrackLayout {
    assert!(model.is_empty(), "the track's dofs come first");
    let t = &p.track;
    let section = rail_section(t);
    let s = t.seat_spacing_m;
    let n = node_x.len();
    let seat_index = |x: f64| (x / s).round();
    let seat_nodes: Vec<usize> = (0..n).filter(|&i| (node_x[i] - seat_index(node_x[i]) * s).abs() < 1e-9).collect();
    let seat_x: Vec<f64> = seat_nodes.iter().map(|&i| seat_index(node_x[i]) * s).collect();

    for _ in 0..4 * n {
        model.add_dof(0.0);
    }
    let base = [0, 2 * n];
    let slab = slab_properties(t);
    let slab_dof: Vec<(usize, usize)> = seat_x
        .iter()
        .map(|_| {
            let z = model.add_dof(slab.mass_kg);
            let r = model.add_dof(slab.roll_inertia_kgm2);
            model.load[z] = -slab.mass_kg * GRAVITY;
            (z, r)
        })
        .collect();

    // Rail elements: lumped mass, shared stiffness.
    let mut elements = Vec::with_capacity(n - 1);
    let mut element_phi = Vec::with_capacity(n - 1);
    let mut fine = f64::INFINITY;
    for e in 0..n - 1 {
        let len = node_x[e + 1] - node_x[e];
        fine = fine.min(len);
        element_phi.push(shear_parameter(&section, len));
        elements.push(ElementStiffness::new(&section, len));
        let (m, j) = lumped_mass(&section, len);
        for b in base {
            for node in [e, e + 1] {
                model.mass[b + node] += m;
                model.mass[b + n + node] += j;
            }
        }
    }
    for b in base {
        for node in 0..n {
            model.load[b + node] = -model.mass[b + node] * GRAVITY;
        }
        // Clamped rail ends.
        for node in [0, n - 1] {
            model.fix(b + node);
            model.fix(b + n + node);
        }
    }
    // Fasteners spread over each seat width, to the slab segment; mortar under the segment.
    let half_w = 0.5 * t.seat_width_m;
    let mut seats = Vec::with_capacity(seat_x.len());
    for (k, &xs) in seat_x.iter().enumerate() {
        let (z, r) = slab_dof[k];
        let weights = seat_weights(&node_x, xs, half_w);
        let first = weights[0].0;
        debug_assert!(weights.iter().enumerate().all(|(j, w)| w.0 == first + j));
        seats.push(Seat {
            first,
            k: weights.iter().map(|w| w.1 * t.fastener_stiffness_n_per_m).collect(),
            c: weights.iter().map(|w| w.1 * t.fastener_damping_ns_per_m).collect(),
            heave: z,
            roll: r,
        });
        model.add_link(Combo::one(z), slab.mortar_k, slab.mortar_c);
        let roll = t.slab_width_m * t.slab_width_m / 12.0;
        model.add_link(Combo::one(r), slab.mortar_k * roll, slab.mortar_c * roll);
    }
    let half_gauge = 0.5 * t.rail_spacing_m;
    let rails = Rails::new(n, base, [SIDE_Y[0] * half_gauge, SIDE_Y[1] * half_gauge], elements, seats);

    // Track order for the banded static solve.
    let n_dofs = model.len();
    let mut banded_order = vec![0; n_dofs];
    let mut next = 0;
    let mut seat_iter = seat_nodes.iter().zip(&slab_dof).peekable();
    for node in 0..n {
        for d in [rails.w(0, node), rails.theta(0, node), rails.w(1, node), rails.theta(1, node)] {
            banded_order[d] = next;
            next += 1;
        }
        if let Some((_, &(z, r))) = seat_iter.next_if(|(sn, _)| **sn == node) {
            banded_order[z] = next;
            banded_order[r] = next + 1;
            next += 2;
        }
    }
    debug_assert_eq!(next, n_dofs);
    let local_compliance_m_per_n = if t.rail_head.enabled {
        crate::rail_head::HeadOnWeb::new(&t.rail_head, t.rail_youngs_modulus_pa, t.rail_poisson, t.rail_density_kg_per_m3)
            .compliance_m_per_n()
    } else {
        0.0
    };
    TrackLayout { node_x, rails, element_phi, seat_x, n_dofs, banded_order, fine_element_m: fine, section, local_compliance_m_per_n }
}

/// Share of one seat's fastener carried by each node: uniform support over [xs − h, xs + h]
/// lumped to the nodes (a point support when h = 0). Weights sum to 1.
fn seat_weights(node_x: &[f64], xs: f64, half_w: f64) -> Vec<(usize, f64)> {
    if half_w <= 0.0 {
        let i = node_x.iter().position(|&x| (x - xs).abs() < 1e-9).expect("a node at every seat");
        return vec![(i, 1.0)];
    }
    let (lo, hi) = (xs - half_w - 1e-9, xs + half_w + 1e-9);
    let mut w = Vec::new();
    for e in 0..node_x.len() - 1 {
        let (a, b) = (node_x[e], node_x[e + 1]);
        if a >= lo && b <= hi {
            let share = 0.5 * (b - a) / (2.0 * half_w);
            w.push((e, share));
            w.push((e + 1, share));
        }
    }
    // Merge duplicates.
    let mut merged: Vec<(usize, f64)> = Vec::new();
    for (n, s) in w {
        match merged.last_mut() {
            Some(last) if last.0 == n => last.1 += s,
            _ => merged.push((n, s)),
        }
    }
    merged
}

/// One seat's slab segment and the mortar under it.
pub struct SlabSegment {
    pub mass_kg: f64,
    pub roll_inertia_kgm2: f64,
    /// Mortar heave stiffness under the segment, N/m.
    pub mortar_k: f64,
    /// Mortar heave damping, N·s/m.
    pub mortar_c: f64,
}

/// The slab segment of one seat bay: concrete slab plus a third of the mortar layer (the
/// consistent share of a spring's mass), resting on the mortar as a confined layer.
pub fn slab_properties(t: &TrackParams) -> SlabSegment {
    let area = t.slab_width_m * t.seat_spacing_m;
    let mass = area * (t.slab_thickness_m * t.slab_density_kg_per_m3
        + t.mortar_thickness_m * t.mortar_density_kg_per_m3 / 3.0);
    // A thin bonded layer cannot expand sideways: its stiffness is the constrained modulus.
    let nu = t.mortar_poisson;
    let constrained = t.mortar_youngs_modulus_pa * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let k = constrained * area / t.mortar_thickness_m;
    // Hysteretic loss factor η represented as viscous damping at the segment's own frequency.
    let omega = (k / mass).sqrt();
    SlabSegment {
        mass_kg: mass,
        roll_inertia_kgm2: mass * t.slab_width_m * t.slab_width_m / 12.0,
        mortar_k: k,
        mortar_c: t.mortar_loss_factor * k / omega,
    }
}

impl TrackLayout {
    /// The rail point under position x: its element, the deflection weights there, and the
    /// element-interior compliance the weights cannot show (plus the rail's local compliance).
    #[inline]
    pub fn point(&self, x: f64, hint: &mut usize) -> RailPoint {
        let (element, len, xi) = self.find(x, hint);
        RailPoint {
            element,
            weights: shape(self.element_phi[element], len, xi),
            compliance_m_per_n: interior_compliance(&self.section, len, xi) + self.local_compliance_m_per_n,
        }
    }

    /// The element holding position x and the rail deflection weights there:
    /// (element e, shape functions on [w_e, θ_e, w_e+1, θ_e+1]).
    #[inline]
    pub fn locate(&self, x: f64, hint: &mut usize) -> (usize, [f64; 4]) {
        let (e, len, xi) = self.find(x, hint);
        (e, shape(self.element_phi[e], len, xi))
    }

    /// The element holding position x (searched from `hint`), its length and ξ = local x / length.
    #[inline]
    fn find(&self, x: f64, hint: &mut usize) -> (usize, f64, f64) {
        let xs = &self.node_x;
        let mut e = (*hint).min(xs.len() - 2);
        while e + 1 < xs.len() - 1 && x > xs[e + 1] {
            e += 1;
        }
        while e > 0 && x < xs[e] {
            e -= 1;
        }
        *hint = e;
        let len = xs[e + 1] - xs[e];
        (e, len, ((x - xs[e]) / len).clamp(0.0, 1.0))
    }

    /// Rail deflection dofs [w_e, θ_e, w_e+1, θ_e+1] of element e on one rail.
    #[inline]
    pub fn element_dofs(&self, side: usize, e: usize) -> [usize; 4] {
        let r = &self.rails;
        [r.w(side, e), r.theta(side, e), r.w(side, e + 1), r.theta(side, e + 1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_has_nodes_at_seats_and_seat_edges_and_refines_near_the_path() {
        let p = RunParams::default();
        let path = Path::of(&p);
        let x = mesh(&p, path);
        let s = p.track.seat_spacing_m;
        for k in -2..=2 {
            let xs = k as f64 * s;
            assert!(x.iter().any(|&xi| (xi - xs).abs() < 1e-9));
            assert!(x.iter().any(|&xi| (xi - xs - 0.13).abs() < 1e-9));
        }
        let fine = x.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
        let coarse = x.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        assert!(fine <= p.numerics.element_length_m + 1e-12);
        assert!(coarse <= MAX_COARSENING * p.numerics.element_length_m + 1e-9);
        // Elements around the weld are all fine.
        for w in x.windows(2) {
            if w[0] > path.weld_m - 0.5 && w[1] < path.weld_m + 0.5 {
                assert!(w[1] - w[0] <= p.numerics.element_length_m + 1e-12);
            }
        }
    }

    #[test]
    fn seat_weights_sum_to_one() {
        let p = RunParams::default();
        let x = mesh(&p, Path::of(&p));
        let w = seat_weights(&x, 0.0, 0.13);
        let sum: f64 = w.iter().map(|(_, s)| s).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert!(w.len() >= 3);
    }
}
