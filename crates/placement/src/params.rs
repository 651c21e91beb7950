//! What shapes a placement: the search's fixed sizes and shares, the cost weights and the
//! parameters a caller may set.

/// Height-map cell size and candidate grid (m).
pub const CELL: f64 = 0.005;

/// Clearance (m) of a carried object's bottom over the rim and what it passes.
pub const CARRY_CLEARANCE: f64 = 0.02;

/// Share of a load limit the placement allows itself.
pub const SAFETY: f64 = 0.6;

/// Gap left between an object's footprint and the walls (m).
pub const WALL_GAP: f64 = 0.003;

/// Least share of the flat underside that must rest on something (off the floor).
pub const MIN_SUPPORT: f64 = 0.3;

/// How far above its resting height an object is released (m).
pub const CLEARANCE: f64 = 0.004;

/// A finger: thickness across the jaws and width along them (m, `urdf/arm.urdf`).
pub const FINGER_THICKNESS: f64 = 0.012;

pub const FINGER_WIDTH: f64 = 0.02;

/// How far (m) a top may stand above the rim unless a caller says otherwise: the default of
/// [`PlaceParams::max_above_rim`] and of the nodes' and the bench's `max_above_rim`.
pub const MAX_ABOVE_RIM: f64 = 0.10;

/// Cost weights. Lengths in metres, shares 0..1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// Mean gap left under the object.
    pub gap: f64,
    /// Height of its lowest point (deepest first).
    pub base: f64,
    /// Height of its top.
    pub top: f64,
    /// How far its top stands above the rim.
    pub above: f64,
    /// Distance of its far side from the far wall (the box's long side runs away from the arm),
    /// over the box length.
    pub far: f64,
    /// Distance of its left side from the left wall, over the box width.
    pub side: f64,
    /// Unsupported share of its flat underside.
    pub support: f64,
    /// A pose that needs a regrasp.
    pub turn: f64,
    /// Share of the footprint's bounding rectangle the object does not cover (a box turned 45
    /// degrees wastes the corners around it).
    pub waste: f64,
    /// Share of the box floor the footprint covers (a tall item standing leaves room beside it).
    pub area: f64,
    /// Mean step (m) between its top and the surface just around its footprint (walls do not
    /// count): a level top surface leaves room for wide flat things later. (Counting a wall as
    /// standing to the rim kept tall items standing more often but packed less: 80.2% against
    /// 83.1% of the objects of 20 BoxED scenes in the box.)
    pub bump: f64,
    /// Share of people's releases of the product that had another face up than this resting
    /// pose ([`crate::people_faces`]; only for objects with more than one resting pose). 0.02
    /// on 50 BoxED scenes: 96.5% in the box, 86% completed, 1 of 317 fragile objects overloaded;
    /// 0: 96.9%, 86%, 3; 0.03: 95.4%, 84%, 3.
    pub pose: f64,
    /// For a round thing (fruit, a ball, a can lying down), how far (m) its centre rests above
    /// the rim: the walls no longer hold it when it rolls.
    pub roll: f64,
    /// Distance along the long side (over the half length) of its centre from where people put
    /// an object at this point of the order ([`crate::people_along`]).
    pub people: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            gap: 1.0,
            base: 0.3,
            top: 0.02,
            above: 0.02,
            far: 0.02,
            side: 0.005,
            support: 0.03,
            turn: 0.003,
            waste: 0.01,
            area: 0.03,
            bump: 0.15,
            people: 0.0,
            pose: 0.02,
            roll: 1.0,
        }
    }
}

impl Weights {
    /// Sets weights from `name=value` pairs separated by commas (`top=0.05,far=0.01`), for the
    /// bench's comparisons.
    pub fn set(&mut self, text: &str) -> Result<(), String> {
        for pair in text.split(',').filter(|p| !p.trim().is_empty()) {
            let (k, v) = pair
                .split_once('=')
                .ok_or_else(|| format!("weight `{pair}` is not name=value"))?;
            let v: f64 = v
                .trim()
                .parse()
                .map_err(|_| format!("weight `{pair}`: not a number"))?;
            let slot = match k.trim() {
                "gap" => &mut self.gap,
                "base" => &mut self.base,
                "top" => &mut self.top,
                "above" => &mut self.above,
                "far" => &mut self.far,
                "side" => &mut self.side,
                "support" => &mut self.support,
                "turn" => &mut self.turn,
                "waste" => &mut self.waste,
                "area" => &mut self.area,
                "bump" => &mut self.bump,
                "people" => &mut self.people,
                "pose" => &mut self.pose,
                "roll" => &mut self.roll,
                other => return Err(format!("unknown weight `{other}`")),
            };
            *slot = v;
        }
        Ok(())
    }
}

/// What shapes the placement.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceParams {
    /// How far (m) a top may stand above the rim (placement and "in the box").
    pub max_above_rim: f64,
    pub weights: Weights,
    /// Drop candidates in a copy of the world before taking them.
    pub verify: bool,
    /// Most drops per placement: 20 placed 96.2% of the objects of the 50 development scenes in
    /// the box and overloaded 0.9% of their fragile ones, 10 placed 95.7% and overloaded 1.3%
    /// (more places that come to rest, fewer fallbacks), in about the same time.
    pub verify_budget: usize,
    /// Simulated settling time (s) of a drop.
    pub settle: f64,
    /// A drop is accepted if the object moved less than this (m) and tilted less than `max_tilt`.
    pub max_move: f64,
    pub max_tilt: f64,
    /// Put first the best candidates that take no remaining object's last place
    /// (`Placer::by_last_places`).
    pub lookahead: bool,
    /// Which way up people packed each product (the `pose` weight).
    pub faces: std::sync::Arc<crate::people_faces::PeopleFaces>,
    /// Report the object whose last place even the best candidate takes
    /// ([`crate::Placement::displaces`]), so that the order loop lets it go first. Off: on 20 BoxED
    /// scenes it completed more orders (heuristic 15% -> 20-50%) but left more objects out of
    /// the box (85.6% -> 78.5-84.2%) and overloaded more fragile ones (0 -> 1.5-5.9%).
    pub yield_to_displaced: bool,
}

impl Default for PlaceParams {
    fn default() -> Self {
        PlaceParams {
            max_above_rim: MAX_ABOVE_RIM,
            weights: Weights::default(),
            verify: true,
            verify_budget: 20,
            settle: 0.3,
            max_move: 0.02,
            max_tilt: 15f64.to_radians(),
            lookahead: true,
            faces: std::sync::Arc::new(crate::people_faces::PeopleFaces::builtin()),
            yield_to_displaced: false,
        }
    }
}
