//! Numbers derived once from the scenario: time step, wheel dynamics, sensor geometry.

use teachbots_brain::SensorModel;

use crate::geom::{self, Vec2};
use crate::scenario::Scenario;

/// Parameters derived once from the scenario.
#[derive(Clone, Debug)]
pub(crate) struct Params {
    pub(crate) step_ms: u32,
    pub(crate) substeps: u32,
    pub(crate) dt: f64,
    pub(crate) wn2: f64,
    pub(crate) two_zeta_wn: f64,
    pub(crate) max_accel: f64,
    pub(crate) speed_noise: f64,
    pub(crate) radius: f64,
    pub(crate) wheel_base: f64,
    pub(crate) rays: Vec<[Vec2; 4]>,
    /// Each sensor's rays in the robot's frame: directions and starting points on the rim
    /// (16 slots, the first `rays` used).
    pub(crate) ray_frames: [([Vec2; 16], [Vec2; 16]); 4],
    /// The same rays, one to a lane.
    pub(crate) ray_lanes: crate::sensing::distance::RayLanes,
    pub(crate) ds_range: f64,
    pub(crate) ds_c: f64,
    pub(crate) ds_max: f64,
    pub(crate) ds_noise: f64,
    pub(crate) ir_k: f64,
    pub(crate) ir_floor: f64,
    pub(crate) ir_noise: f64,
    pub(crate) ir_range: f64,
    pub(crate) ir_cos_ap: f64,
    pub(crate) half_sep: f64,
    pub(crate) tones: Option<[Vec2; 3]>,
    pub(crate) tone_radius: f64,
    pub(crate) tone_cos_ap: f64,
    pub(crate) margin: f64,
}

pub(crate) fn params(s: &Scenario) -> Params {
    let ds = &s.sensors;
    let rays: Vec<[Vec2; 4]> = (0..ds.rays)
        .map(|k| {
            let off = if ds.rays == 1 {
                0.0
            } else {
                -ds.aperture_deg * 0.5 + ds.aperture_deg * f64::from(k) / f64::from(ds.rays - 1)
            };
            ds.angles_deg.map(|a| geom::unit((a + off).to_radians()))
        })
        .collect();
    let (k, half_sep) = (s.pair_cal.k, s.pair_cal.half_sep);
    let tones = match s.brain.sense.model {
        SensorModel::Pair(_) => None,
        SensorModel::Tones(_) => Some(s.ir.tone_angles_deg.map(|a| geom::unit(a.to_radians()))),
    };
    let ir_k = f64::from(k);
    let wn = 2.0 * core::f64::consts::PI * s.dynamics.natural_hz;
    let dt = f64::from(s.physics.control_step_ms) / 1000.0 / f64::from(s.physics.substeps);
    let s_radius = s.body.radius;
    let ray_frames = core::array::from_fn(|s| {
        let (mut d, mut o) = ([Vec2::default(); 16], [Vec2::default(); 16]);
        for (k, ray) in rays.iter().enumerate() {
            d[k] = ray[s];
            o[k] = ray[s] * s_radius;
        }
        (d, o)
    });
    let ray_lanes = crate::sensing::distance::RayLanes::new(&ray_frames, rays.len(), ds.range);
    Params {
        ray_frames,
        ray_lanes,
        step_ms: s.physics.control_step_ms,
        substeps: s.physics.substeps,
        dt,
        wn2: wn * wn,
        two_zeta_wn: 2.0 * s.dynamics.damping * wn,
        max_accel: s.dynamics.max_accel,
        speed_noise: s.dynamics.speed_noise,
        radius: s.body.radius,
        wheel_base: s.body.wheel_base,
        rays,
        ds_range: ds.range,
        ds_c: ds.scale,
        ds_max: ds.max_adc,
        ds_noise: ds.noise,
        ir_k,
        ir_floor: s.ir.floor,
        ir_noise: s.ir.noise,
        // The floor at the noise peak (+3.5 σ) sets the farthest anything can be heard.
        ir_range: (ir_k * (1.0 + 3.5 * s.ir.noise) / s.ir.floor).sqrt() + s.body.radius,
        ir_cos_ap: libm::cos(s.ir.aperture_deg.to_radians()),
        half_sep: f64::from(half_sep),
        tones,
        tone_radius: s.ir.tone_radius,
        tone_cos_ap: libm::cos(s.ir.tone_aperture_deg.to_radians()),
        margin: s.placement.margin,
    }
}
