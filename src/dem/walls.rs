//! Straight walls: infinite lines through `point` with unit `normal` pointing into the
//! grains' side. A wall may move at a constant `velocity`. Grain–wall contacts follow the
//! same law as grain–grain ones with d_ij = d_i (and can be bonded).

/// One straight wall.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wall {
    /// A point of the wall, m.
    pub point: [f64; 2],
    /// Unit normal pointing towards the grains.
    pub normal: [f64; 2],
    /// Velocity, m/s.
    pub velocity: [f64; 2],
}

impl Wall {
    /// A fixed wall; `normal` is normalised here.
    pub fn new(point: [f64; 2], normal: [f64; 2]) -> Self {
        let l = normal[0].hypot(normal[1]);
        Wall {
            point,
            normal: [normal[0] / l, normal[1] / l],
            velocity: [0.0; 2],
        }
    }

    /// Signed distance of `p` from the wall (positive on the grains' side).
    pub fn distance(&self, p: [f64; 2]) -> f64 {
        (p[0] - self.point[0]) * self.normal[0] + (p[1] - self.point[1]) * self.normal[1]
    }
}
