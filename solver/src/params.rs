//! The parameters of one run: typed, (de)serializable, defaulting to the reference system of
//! `shared/design/physics.md`, and validated once, up front, by [`RunParams::validate`].
//!
//! Every field carries its unit in its name. Values the reference table leaves open are standard
//! high-speed values, each argued where it is set.

use serde::{Deserialize, Serialize};

use crate::error::ParamError;

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.80665;

/// Rail-seat (sleeper) spacing of the reference track, m: the reference study's slab track
/// (0.65 m, seats 0.26 m wide). The default track's spacing, the default mesh's unit and the bay
/// that synthetic weld positions are drawn over.
pub const SEAT_SPACING_M: f64 = 0.65;

/// One complete run: vehicle, track, the two rails' welds, and the numerics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunParams {
    /// Train speed, km/h.
    pub speed_kmh: f64,
    /// Weld (and other irregularity) on the left rail.
    pub left: RailProfile,
    /// Weld (and other irregularity) on the right rail.
    pub right: RailProfile,
    /// Distance of the weld centre from the nearest sleeper (rail-seat) centre, m; 0 = over a seat.
    pub weld_position_m: f64,
    /// The wheel starts this far before the weld centre, m (1.8 m in the reference study).
    pub start_before_weld_m: f64,
    /// The run ends this far after the weld centre, m. 1.0 m by default: a wheel that loses
    /// contact on the weld lands again up to about 0.5 m after it on the shipped system at
    /// 250–450 km/h, and that landing is often the pass's largest upward ABA; the pass must
    /// hold it (a solver test checks that a longer pass changes no peak).
    pub end_after_weld_m: f64,
    pub vehicle: VehicleParams,
    pub track: TrackParams,
    pub contact: ContactParams,
    pub numerics: Numerics,
}

impl Default for RunParams {
    fn default() -> Self {
        RunParams {
            speed_kmh: 300.0,
            left: RailProfile::default(),
            right: RailProfile::default(),
            weld_position_m: 0.0,
            start_before_weld_m: 1.8,
            end_after_weld_m: 1.0,
            vehicle: VehicleParams::default(),
            track: TrackParams::default(),
            contact: ContactParams::default(),
            numerics: Numerics::default(),
        }
    }
}

/// The vertical irregularity of one rail around the weld.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RailProfile {
    /// Cosine weld height δ, mm: + convex (proud), − concave (sunk), 0 smooth.
    pub weld_mm: f64,
    /// Cosine weld length λ, m.
    pub wavelength_m: f64,
    /// A measured weld profile; when given it replaces the cosine weld.
    pub measured: Option<Profile>,
    /// Background roughness added to the weld (e.g. synthetic short-wave roughness).
    pub roughness: Option<Profile>,
}

impl Default for RailProfile {
    fn default() -> Self {
        RailProfile { weld_mm: 0.0, wavelength_m: 0.1, measured: None, roughness: None }
    }
}

/// A sampled height profile along the rail, linearly interpolated, zero outside its span.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// Position along the rail relative to the weld centre, m, strictly increasing.
    pub position_m: Vec<f64>,
    /// Rail-top height at each position, mm, upward positive (proud).
    pub height_mm: Vec<f64>,
}

/// Vehicle side of the model: the sprung load, the primary suspension and the wheelset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Sprung mass carried by the wheelset, kg (reference: 8000 kg).
    pub sprung_mass_kg: f64,
    /// Wheelset mass, kg, everything that moves with the axle: axle, wheels, axle boxes (1168 kg).
    pub wheelset_mass_kg: f64,
    /// Nominal wheel (rolling) radius, m (0.86 m diameter).
    pub wheel_radius_m: f64,
    /// Primary suspension stiffness per axle-box side, N/m (880 kN/m).
    pub suspension_stiffness_n_per_m: f64,
    /// Primary suspension damping per axle-box side, N·s/m (4 kN·s/m).
    pub suspension_damping_ns_per_m: f64,
    /// Lateral distance between the two rolling circles, m (standard gauge: 1.493 m).
    pub rolling_circle_spacing_m: f64,
    /// Lateral distance between the two axle-box (journal) centres, m (about 2.0 m).
    pub axle_box_spacing_m: f64,
    /// Elastic axle and wheels (false: the rigid-wheelset limit case).
    pub elastic: bool,
    /// Geometry of the elastic wheelset.
    pub wheelset: WheelsetGeometry,
}

impl VehicleParams {
    /// The static load of one wheel, kN: the sprung and wheelset masses' weight shared by the
    /// two wheels (the wheelset is symmetric).
    pub fn static_wheel_load_kn(&self) -> f64 {
        (self.sprung_mass_kg + self.wheelset_mass_kg) * GRAVITY / 2.0 * 1e-3
    }
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams {
            sprung_mass_kg: 8000.0,
            wheelset_mass_kg: 1168.0,
            wheel_radius_m: 0.43,
            suspension_stiffness_n_per_m: 880e3,
            suspension_damping_ns_per_m: 4e3,
            rolling_circle_spacing_m: 1.493,
            axle_box_spacing_m: 2.0,
            elastic: true,
            wheelset: WheelsetGeometry::default(),
        }
    }
}

/// Dimensions of the elastic wheelset model (a multi-diameter Timoshenko axle with rigid wheel
/// hubs, elastic wheel webs and rigid axle boxes), standard high-speed trailer-axle values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WheelsetGeometry {
    /// Journal (bearing seat) diameter, m: 130 mm bearings are standard on high-speed axles.
    pub journal_diameter_m: f64,
    /// Length of the journal beyond the axle-box centre, m (the axle end).
    pub journal_overhang_m: f64,
    /// Half-length of the journal's bearing seat either side of the axle-box centre, m (a
    /// double-row tapered-roller unit for a 130 mm journal is about 0.18 m wide).
    pub bearing_half_width_m: f64,
    /// Diameter of the dust-guard collar between the wheel seat and the bearing seat, m.
    pub collar_diameter_m: f64,
    /// Wheel-seat diameter, m.
    pub wheel_seat_diameter_m: f64,
    /// Wheel-seat length (hub width), m.
    pub wheel_seat_length_m: f64,
    /// Axle-body diameter between the wheel seats, m.
    pub body_diameter_m: f64,
    /// Bore of the hollow axle, m (hollow axles are standard on high-speed trains for ultrasonic
    /// inspection and mass).
    pub bore_diameter_m: f64,
    /// Mass of one axle box (bearing and housing), kg, rigidly on the journal (150 kg: the fit to
    /// the study, data/synthetic/README.md, at the top of the argued 70–150 kg).
    pub axle_box_mass_kg: f64,
    /// Fraction of one wheel's mass in its rim (the part that moves on the web spring).
    pub rim_mass_fraction: f64,
    /// Radius of gyration of a wheel about a diameter, m (a uniform disc of radius R has R/2;
    /// a rim-heavy wheel a little more).
    pub wheel_gyration_radius_m: f64,
    /// Radial stiffness of one wheel web (rim relative to hub), N/m.
    pub wheel_web_stiffness_n_per_m: f64,
    /// Loss factor of the wheel web (steel with joints), dimensionless.
    pub wheel_web_loss_factor: f64,
    /// Axle-mounted brake discs (rigid bodies on the axle).
    pub brake_discs: Vec<BrakeDisc>,
    /// Axle element length target, m.
    pub axle_element_length_m: f64,
    /// Factor on the stiffness of the axle and the wheel webs (1 = steel). Large values stiffen
    /// the elastic wheelset towards the rigid one: the limit check of the elastic model.
    pub stiffness_scale: f64,
}

impl Default for WheelsetGeometry {
    fn default() -> Self {
        WheelsetGeometry {
            journal_diameter_m: 0.130,
            journal_overhang_m: 0.10,
            bearing_half_width_m: 0.09,
            collar_diameter_m: 0.165,
            wheel_seat_diameter_m: 0.200,
            wheel_seat_length_m: 0.18,
            body_diameter_m: 0.180,
            bore_diameter_m: 0.060,
            axle_box_mass_kg: 150.0,
            rim_mass_fraction: 0.5,
            wheel_gyration_radius_m: 0.25,
            wheel_web_stiffness_n_per_m: 1.0e10,
            wheel_web_loss_factor: 0.02,
            brake_discs: Vec::new(),
            axle_element_length_m: 0.05,
            stiffness_scale: 1.0,
        }
    }
}

/// A brake disc pressed on the axle, a rigid body at lateral position `y_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BrakeDisc {
    /// Lateral position from the wheelset centre, m.
    pub y_m: f64,
    /// Mass, kg (a 640–670 mm ventilated disc with its hub: about 80 kg).
    pub mass_kg: f64,
    /// Radius of gyration about a diameter, m.
    pub gyration_radius_m: f64,
}

impl Default for BrakeDisc {
    fn default() -> Self {
        BrakeDisc { y_m: 0.3, mass_kg: 80.0, gyration_radius_m: 0.2 }
    }
}

/// Slab track: rails on discrete fasteners over a concrete slab on a CA-mortar layer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackParams {
    /// Fastener stiffness per rail seat, N/m (22 MN/m; service range 10–50 MN/m).
    pub fastener_stiffness_n_per_m: f64,
    /// Fastener damping per rail seat, N·s/m (400 kN·s/m: the fit to the study at the top of the
    /// argued 50–400 kN·s/m; its Table 1 gives 200 kN·s/m).
    pub fastener_damping_ns_per_m: f64,
    /// Rail-seat spacing, m ([`SEAT_SPACING_M`], 0.65 m).
    pub seat_spacing_m: f64,
    /// Rail-seat (support) width along the rail, m (0.26 m): the fastener spring is spread over it.
    pub seat_width_m: f64,
    /// Rail Young's modulus, Pa (205.9 GPa).
    pub rail_youngs_modulus_pa: f64,
    /// Rail Poisson's ratio (0.3).
    pub rail_poisson: f64,
    /// Rail steel density, kg/m³ (7790).
    pub rail_density_kg_per_m3: f64,
    /// Rail mass per metre, kg/m (CN60: 60.64 kg/m).
    pub rail_mass_kg_per_m: f64,
    /// Rail cross-section area, m² (CN60: 77.45 cm²).
    pub rail_area_m2: f64,
    /// Rail second moment of area for vertical bending, m⁴ (CN60: 3217 cm⁴).
    pub rail_inertia_m4: f64,
    /// Timoshenko shear coefficient of the rail section (about 0.4 for flat-bottom rails).
    pub rail_shear_coefficient: f64,
    /// Lateral distance between the rail centre lines, m (gauge 1.435 m + rail head width).
    pub rail_spacing_m: f64,
    /// Slab concrete Young's modulus, Pa (34.5 GPa). Not used by the model: each seat's slab
    /// segment is rigid, because the slab bends far less than the mortar under it compresses
    /// (the slab-on-mortar characteristic length, (4EI/k)^(1/4) ≈ 0.14 m, is a fifth of a bay).
    pub slab_youngs_modulus_pa: f64,
    /// Slab concrete density, kg/m³ (2500).
    pub slab_density_kg_per_m3: f64,
    /// Slab width, m (CRTS II: 2.55 m).
    pub slab_width_m: f64,
    /// Slab thickness, m (CRTS II: 0.20 m).
    pub slab_thickness_m: f64,
    /// CA mortar Young's modulus, Pa (8 GPa).
    pub mortar_youngs_modulus_pa: f64,
    /// CA mortar Poisson's ratio (0.2).
    pub mortar_poisson: f64,
    /// CA mortar density, kg/m³ (1600).
    pub mortar_density_kg_per_m3: f64,
    /// CA mortar layer thickness, m (CRTS II: 0.03 m).
    pub mortar_thickness_m: f64,
    /// Loss factor of the CA mortar (an asphalt–cement composite, strongly damped), dimensionless.
    pub mortar_loss_factor: f64,
    /// The rail head's local flexibility on its web (on by default; see `rail_head`).
    pub rail_head: crate::rail_head::RailHead,
}

impl Default for TrackParams {
    fn default() -> Self {
        TrackParams {
            fastener_stiffness_n_per_m: 22e6,
            fastener_damping_ns_per_m: 400e3,
            seat_spacing_m: SEAT_SPACING_M,
            seat_width_m: 0.26,
            rail_youngs_modulus_pa: 205.9e9,
            rail_poisson: 0.3,
            rail_density_kg_per_m3: 7790.0,
            rail_mass_kg_per_m: 60.64,
            rail_area_m2: 77.45e-4,
            rail_inertia_m4: 3217e-8,
            rail_shear_coefficient: 0.4,
            rail_spacing_m: 1.505,
            slab_youngs_modulus_pa: 34.5e9,
            slab_density_kg_per_m3: 2500.0,
            slab_width_m: 2.55,
            slab_thickness_m: 0.20,
            mortar_youngs_modulus_pa: 8e9,
            mortar_poisson: 0.2,
            mortar_density_kg_per_m3: 1600.0,
            mortar_thickness_m: 0.03,
            mortar_loss_factor: 0.2,
            rail_head: crate::rail_head::RailHead::default(),
        }
    }
}

/// The shipped contact constant, m/N^(2/3): the fit to the study's sweep and law
/// (`weldcheck fit-model`, command in data/synthetic/README.md) within 3.6–6.0·10⁻⁸, Zhai's two
/// constants at R 0.43 m (4.25 and 5.18·10⁻⁸) widened by 15 %; it lies between the two.
pub const FITTED_CONTACT_CONSTANT: f64 = 4.596e-8;

/// Which Hertz contact constant G to use (F = (Δz/G)^(3/2)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "model", deny_unknown_fields)]
pub enum ContactModel {
    /// Zhai's constant for a worn-type tread (LM, LMA): G = 3.86·R^−0.115·10⁻⁸ m/N^(2/3).
    ZhaiWorn,
    /// Zhai's constant for a conical tread: G = 4.57·R^−0.149·10⁻⁸ m/N^(2/3).
    ZhaiConical,
    /// A given constant, m/N^(2/3).
    Custom { g_m_per_n23: f64 },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactParams {
    pub model: ContactModel,
    /// Average the rail-top height over the contact patch (the contact filter, see
    /// `contact::Patch`) instead of reading it at a point. On by default.
    pub patch_filter: bool,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams { model: ContactModel::Custom { g_m_per_n23: FITTED_CONTACT_CONSTANT }, patch_filter: true }
    }
}

/// Numerical settings. Defaults meet the 1 % convergence test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Numerics {
    /// Upper bound on the integration step, s; `None`: chosen from the stability limit. The step
    /// used is the largest that also divides the output sample period evenly.
    pub dt_s: Option<f64>,
    /// Rail element length in the fine zone around the weld, m. The default, a 20th of the seat
    /// spacing, keeps peak force and ABA within 0.5 % of a mesh twice as fine, from a 0.05 m
    /// concave weld to a wheel landing after flying over a −0.5 mm weld at 400 km/h (the contact
    /// adds the element-interior compliance, see `beam::interior_compliance`).
    pub element_length_m: f64,
    /// Rail length modelled beyond each end of the wheel's path, m.
    pub track_margin_m: f64,
    /// Sample rate of the written record, Hz.
    pub sample_rate_hz: f64,
    /// A whole run (`--welds`) rolls this long before its record's first sample, s: it starts
    /// from static equilibrium speed × `run_up_s` before 0 m, on the run's roughness, so the
    /// record begins in steady rolling, as a recording train's does. On rough rail the start
    /// from rest dies away over about 0.1 s (at 300 km/h it is still a tenth of the ABA's level
    /// 90 ms on); after 0.15 s what is left is 3–9 % of the level at 100–420 km/h
    /// (data/synthetic/README.md). 0: the record starts at the static start. The single pass
    /// (one weld) starts `start_before_weld_m` before its weld instead.
    pub run_up_s: f64,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics { dt_s: None, element_length_m: SEAT_SPACING_M / 20.0, track_margin_m: 3.0, sample_rate_hz: 25_600.0, run_up_s: 0.15 }
    }
}

/// Farthest a roughness profile may reach from the weld centre, m: the longest rail the ranges
/// allow (a 20 m pass end plus a 100 m margin). Roughness is only read along the wheel's path, so
/// a longer table is an input mistake.
pub const MAX_PROFILE_REACH_M: f64 = 120.0;

/// Parameters that passed [`RunParams::validate`]: the only way into the solver.
#[derive(Clone, Debug, PartialEq)]
pub struct ValidParams(RunParams);

impl ValidParams {
    pub fn get(&self) -> &RunParams {
        &self.0
    }
}

impl std::ops::Deref for ValidParams {
    type Target = RunParams;
    fn deref(&self) -> &RunParams {
        &self.0
    }
}

/// Checks `value` lies in `[lo, hi]`; names the parameter, its unit and the range otherwise.
fn check(name: &str, unit: &str, value: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError::OutOfRange { name: name.to_string(), unit: unit.to_string(), value, lo, hi })
    }
}

impl Profile {
    /// Checks the table, with every position (from the weld centre, m) within `span_m`.
    fn validate(&self, name: &str, span_m: (f64, f64)) -> Result<(), ParamError> {
        let bad = |why: String| Err(ParamError::Profile { name: name.to_string(), why });
        if self.position_m.len() != self.height_mm.len() {
            return bad(format!(
                "{} positions but {} heights",
                self.position_m.len(),
                self.height_mm.len()
            ));
        }
        if self.position_m.len() < 2 {
            return bad("needs at least 2 points".into());
        }
        for (i, (&x, &h)) in self.position_m.iter().zip(&self.height_mm).enumerate() {
            if !x.is_finite() || !h.is_finite() {
                return bad(format!("point {} is not a finite number", i + 1));
            }
            // The cosine weld's range (`weld_mm`, ±2 mm): what the solver is checked over.
            if h.abs() > 2.0 {
                return bad(format!("point {}: height {h} mm is outside ±2 mm, the weld heights the solver is checked over (as weld_mm)", i + 1));
            }
            if x < span_m.0 || x > span_m.1 {
                return bad(format!(
                    "point {}: position {x} m is off the rail, expected {} to {} m from the weld centre",
                    i + 1,
                    span_m.0,
                    span_m.1
                ));
            }
            if i > 0 && x <= self.position_m[i - 1] {
                return bad(format!("positions must increase (point {} at {x} m)", i + 1));
            }
        }
        Ok(())
    }
}

impl RunParams {
    /// Checks every value against its physical (or numerically sensible) range, once.
    pub fn validate(self) -> Result<ValidParams, ParamError> {
        let p = &self;
        check("speed_kmh", "km/h", p.speed_kmh, 10.0, 500.0)?;
        let half_bay = p.track.seat_spacing_m / 2.0;
        check("weld_position_m", "m", p.weld_position_m, -half_bay, half_bay)?;
        check("start_before_weld_m", "m", p.start_before_weld_m, 0.3, 20.0)?;
        check("end_after_weld_m", "m", p.end_after_weld_m, 0.0, 20.0)?;
        check("numerics.track_margin_m", "m", p.numerics.track_margin_m, 1.0, 100.0)?;
        // A measured weld's reach sets the fine mesh and the rail's length: it must lie on the
        // rail the pass models (start_before_weld_m or end_after_weld_m, plus the margin).
        let margin = p.numerics.track_margin_m;
        let rail_span_m = (-(p.start_before_weld_m + margin), p.end_after_weld_m + margin);
        let roughness_span_m = (-MAX_PROFILE_REACH_M, MAX_PROFILE_REACH_M);
        for (side, rail) in [("left", &p.left), ("right", &p.right)] {
            check(&format!("{side}.weld_mm"), "mm", rail.weld_mm, -2.0, 2.0)?;
            check(&format!("{side}.wavelength_m"), "m", rail.wavelength_m, 0.02, 2.0)?;
            if let Some(m) = &rail.measured {
                m.validate(&format!("{side}.measured (on a rail of start_before_weld_m, end_after_weld_m and numerics.track_margin_m)"), rail_span_m)?;
            }
            if let Some(r) = &rail.roughness {
                r.validate(&format!("{side}.roughness"), roughness_span_m)?;
            }
        }

        let v = &p.vehicle;
        check("vehicle.sprung_mass_kg", "kg", v.sprung_mass_kg, 0.0, 40_000.0)?;
        check("vehicle.wheelset_mass_kg", "kg", v.wheelset_mass_kg, 300.0, 5000.0)?;
        check("vehicle.wheel_radius_m", "m", v.wheel_radius_m, 0.2, 0.7)?;
        check("vehicle.suspension_stiffness_n_per_m", "N/m", v.suspension_stiffness_n_per_m, 1e4, 1e8)?;
        check("vehicle.suspension_damping_ns_per_m", "N·s/m", v.suspension_damping_ns_per_m, 0.0, 1e6)?;
        check("vehicle.rolling_circle_spacing_m", "m", v.rolling_circle_spacing_m, 0.9, 1.8)?;
        check(
            "vehicle.axle_box_spacing_m",
            "m",
            v.axle_box_spacing_m,
            v.rolling_circle_spacing_m + 0.2,
            3.0,
        )?;
        let g = &v.wheelset;
        check("vehicle.wheelset.journal_diameter_m", "m", g.journal_diameter_m, 0.05, 0.4)?;
        check("vehicle.wheelset.journal_overhang_m", "m", g.journal_overhang_m, 0.0, 0.4)?;
        check("vehicle.wheelset.bearing_half_width_m", "m", g.bearing_half_width_m, 0.0, g.journal_overhang_m.max(0.0) + 0.2)?;
        check("vehicle.wheelset.collar_diameter_m", "m", g.collar_diameter_m, 0.05, 0.4)?;
        check("vehicle.wheelset.wheel_seat_diameter_m", "m", g.wheel_seat_diameter_m, 0.05, 0.4)?;
        check("vehicle.wheelset.wheel_seat_length_m", "m", g.wheel_seat_length_m, 0.05, 0.4)?;
        check("vehicle.wheelset.body_diameter_m", "m", g.body_diameter_m, 0.05, 0.4)?;
        let min_d = g.journal_diameter_m.min(g.wheel_seat_diameter_m).min(g.body_diameter_m).min(g.collar_diameter_m);
        check("vehicle.wheelset.bore_diameter_m", "m", g.bore_diameter_m, 0.0, 0.8 * min_d)?;
        check("vehicle.wheelset.axle_box_mass_kg", "kg", g.axle_box_mass_kg, 0.0, 500.0)?;
        check("vehicle.wheelset.rim_mass_fraction", "", g.rim_mass_fraction, 0.05, 0.95)?;
        check("vehicle.wheelset.wheel_gyration_radius_m", "m", g.wheel_gyration_radius_m, 0.05, v.wheel_radius_m)?;
        check("vehicle.wheelset.wheel_web_stiffness_n_per_m", "N/m", g.wheel_web_stiffness_n_per_m, 1e8, 1e12)?;
        check("vehicle.wheelset.wheel_web_loss_factor", "", g.wheel_web_loss_factor, 0.0, 0.5)?;
        for (i, d) in g.brake_discs.iter().enumerate() {
            let half = 0.5 * v.rolling_circle_spacing_m - 0.5 * g.wheel_seat_length_m;
            check(&format!("vehicle.wheelset.brake_discs[{i}].y_m"), "m", d.y_m, -half, half)?;
            check(&format!("vehicle.wheelset.brake_discs[{i}].mass_kg"), "kg", d.mass_kg, 0.0, 300.0)?;
            check(&format!("vehicle.wheelset.brake_discs[{i}].gyration_radius_m"), "m", d.gyration_radius_m, 0.0, 0.5)?;
        }
        check("vehicle.wheelset.axle_element_length_m", "m", g.axle_element_length_m, 0.005, 0.2)?;
        check("vehicle.wheelset.stiffness_scale", "", g.stiffness_scale, 0.1, 1e4)?;

        let t = &p.track;
        check("track.fastener_stiffness_n_per_m", "N/m", t.fastener_stiffness_n_per_m, 1e6, 5e8)?;
        check("track.fastener_damping_ns_per_m", "N·s/m", t.fastener_damping_ns_per_m, 0.0, 2e6)?;
        check("track.seat_spacing_m", "m", t.seat_spacing_m, 0.3, 1.0)?;
        check("track.seat_width_m", "m", t.seat_width_m, 0.0, 0.8 * t.seat_spacing_m)?;
        check("track.rail_youngs_modulus_pa", "Pa", t.rail_youngs_modulus_pa, 1e11, 3e11)?;
        check("track.rail_poisson", "", t.rail_poisson, 0.1, 0.45)?;
        check("track.rail_density_kg_per_m3", "kg/m³", t.rail_density_kg_per_m3, 5000.0, 10_000.0)?;
        check("track.rail_mass_kg_per_m", "kg/m", t.rail_mass_kg_per_m, 20.0, 120.0)?;
        check("track.rail_area_m2", "m²", t.rail_area_m2, 2e-3, 1.5e-2)?;
        check("track.rail_inertia_m4", "m⁴", t.rail_inertia_m4, 5e-6, 1e-4)?;
        check("track.rail_shear_coefficient", "", t.rail_shear_coefficient, 0.2, 1.0)?;
        check("track.rail_spacing_m", "m", t.rail_spacing_m, 0.9, 1.8)?;
        check("track.slab_youngs_modulus_pa", "Pa", t.slab_youngs_modulus_pa, 1e10, 1e11)?;
        check("track.slab_density_kg_per_m3", "kg/m³", t.slab_density_kg_per_m3, 1500.0, 3500.0)?;
        check("track.slab_width_m", "m", t.slab_width_m, 1.5, 4.0)?;
        check("track.slab_thickness_m", "m", t.slab_thickness_m, 0.1, 0.6)?;
        check("track.mortar_youngs_modulus_pa", "Pa", t.mortar_youngs_modulus_pa, 1e7, 3e10)?;
        check("track.mortar_poisson", "", t.mortar_poisson, 0.0, 0.45)?;
        check("track.mortar_density_kg_per_m3", "kg/m³", t.mortar_density_kg_per_m3, 500.0, 3000.0)?;
        check("track.mortar_thickness_m", "m", t.mortar_thickness_m, 0.005, 0.2)?;
        check("track.mortar_loss_factor", "", t.mortar_loss_factor, 0.0, 1.0)?;
        let h = &t.rail_head;
        check("track.rail_head.head_area_m2", "m²", h.head_area_m2, 5e-4, 0.5 * t.rail_area_m2)?;
        check("track.rail_head.head_depth_m", "m", h.head_depth_m, 0.02, 0.08)?;
        check("track.rail_head.web_thickness_m", "m", h.web_thickness_m, 0.008, 0.04)?;
        check("track.rail_head.web_height_m", "m", h.web_height_m, 0.04, 0.2)?;

        if let ContactModel::Custom { g_m_per_n23 } = p.contact.model {
            check("contact.g_m_per_n23", "m/N^(2/3)", g_m_per_n23, 1e-9, 1e-6)?;
        }

        let n = &p.numerics;
        if let Some(dt) = n.dt_s {
            check("numerics.dt_s", "s", dt, 1e-8, 1e-4)?;
        }
        check("numerics.element_length_m", "m", n.element_length_m, 0.002, 0.13)?;
        check("numerics.sample_rate_hz", "Hz", n.sample_rate_hz, 1000.0, 200_000.0)?;
        check("numerics.run_up_s", "s", n.run_up_s, 0.0, 2.0)?;
        Ok(ValidParams(self))
    }

    /// Speed in m/s.
    pub fn speed_ms(&self) -> f64 {
        self.speed_kmh / 3.6
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_reference_system_and_valid() {
        let p = RunParams::default();
        assert_eq!(p.vehicle.sprung_mass_kg, 8000.0);
        assert_eq!(p.track.fastener_stiffness_n_per_m, 22e6);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn out_of_range_names_parameter_unit_and_range() {
        let mut p = RunParams::default();
        p.track.fastener_stiffness_n_per_m = -5.0;
        let msg = p.validate().unwrap_err().to_string();
        assert!(msg.contains("track.fastener_stiffness_n_per_m"), "{msg}");
        assert!(msg.contains("N/m"), "{msg}");
        assert!(msg.contains("1000000"), "{msg}");
    }

    #[test]
    fn nan_is_rejected() {
        let mut p = RunParams::default();
        p.speed_kmh = f64::NAN;
        assert!(p.validate().is_err());
    }

    #[test]
    fn toml_round_trip_and_unknown_fields_rejected() {
        let p = RunParams::default();
        let text = toml::to_string(&p).unwrap();
        let back: RunParams = toml::from_str(&text).unwrap();
        assert_eq!(p, back);
        assert!(toml::from_str::<RunParams>("speed_kmhh = 3").is_err());
        let partial: RunParams = toml::from_str("speed_kmh = 250\n[left]\nweld_mm = 0.3\n").unwrap();
        assert_eq!(partial.speed_kmh, 250.0);
        assert_eq!(partial.left.weld_mm, 0.3);
        assert_eq!(partial.right.weld_mm, 0.0);
    }

    #[test]
    fn profile_positions_stay_on_the_modelled_rail() {
        // The default rail runs 1.8 + 3 m before the weld centre and 1.0 + 3 m after it.
        let mut p = RunParams::default();
        p.left.measured = Some(Profile { position_m: vec![-1e6, 0.0, 1e6], height_mm: vec![0.0, 0.3, 0.0] });
        let msg = p.clone().validate().unwrap_err().to_string();
        assert!(msg.contains("left.measured") && msg.contains("-4.8 to 4 m"), "{msg}");
        p.left.measured = Some(Profile { position_m: vec![-4.8, 0.0, 4.0], height_mm: vec![0.0, 0.3, 0.0] });
        p.clone().validate().unwrap();
        // Roughness is read along the path only: bounded by the longest rail the ranges allow.
        p.right.roughness = Some(Profile { position_m: vec![-120.0, 120.0], height_mm: vec![0.0, 0.0] });
        p.clone().validate().unwrap();
        p.right.roughness = Some(Profile { position_m: vec![0.0, 121.0], height_mm: vec![0.0, 0.0] });
        let msg = p.validate().unwrap_err().to_string();
        assert!(msg.contains("right.roughness") && msg.contains("point 2") && msg.contains("-120 to 120 m"), "{msg}");
    }

    #[test]
    fn profile_must_increase() {
        let mut p = RunParams::default();
        p.left.measured = Some(Profile { position_m: vec![0.0, 0.0], height_mm: vec![0.1, 0.2] });
        let msg = p.validate().unwrap_err().to_string();
        assert!(msg.contains("left.measured"), "{msg}");
    }
}
