//! The two maps the placement compares: the box's height map (what is in it now) and an object's
//! underside profile (how far each part of its bottom is above its lowest point), both on the same
//! 5 mm grid, so that the object's resting height at a grid position is the largest difference
//! between the two over its footprint.

use crate::orient;
use crate::params::CELL;
use cell_world::cell::Cell;
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::query::Ray;

/// Heights over the box floor (box frame, z = 0 on the floor).
#[derive(Debug, Clone)]
pub struct HeightMap {
    pub nx: usize,
    pub ny: usize,
    /// Box-frame (x, y) of cell (0, 0)'s centre.
    pub origin: [f64; 2],
    /// Cell (ix, iy) is at `ix * ny + iy`.
    pub height: Vec<f64>,
    /// Object whose surface the cell's height is (None: the floor).
    pub owner: Vec<Option<usize>>,
}

impl HeightMap {
    /// Fills the lowest cells with `volume` (m^3), as water would: every cell below the level it
    /// reaches is raised to that level and belongs to no object. What is still to pack fills
    /// the low places first, as the search packs deepest first.
    pub fn pour(&mut self, volume: f64) {
        let mut heights = self.height.clone();
        heights.sort_by(f64::total_cmp);
        let area = CELL * CELL;
        let (mut level, mut left) = (heights.first().copied().unwrap_or(0.0), volume);
        // The lowest `n` cells stand at `level`; raise them to the next one while the volume lasts.
        let mut n = 1;
        while n < heights.len() {
            let fill = (heights[n] - level) * n as f64 * area;
            if fill >= left {
                break;
            }
            left -= fill;
            level = heights[n];
            n += 1;
        }
        level += left / (n as f64 * area);
        for (h, o) in self.height.iter_mut().zip(&mut self.owner) {
            if *h < level {
                *h = level;
                *o = None;
            }
        }
    }

    /// Rasterises the objects `placed` (cell indices) inside the box: one ray straight down per
    /// cell centre against their real, settled poses.
    pub fn measure(cell: &Cell, placed: &[usize]) -> HeightMap {
        let (hx, hy, depth) = cell.box_inner();
        let nx = (2.0 * hx / CELL).floor() as usize;
        let ny = (2.0 * hy / CELL).floor() as usize;
        let origin = [-hx + CELL / 2.0, -hy + CELL / 2.0];
        let mut height = vec![0.0; nx * ny];
        let mut owner = vec![None; nx * ny];
        let start_z = depth + 0.5;
        let shapes: Vec<(usize, Pose, Aabb)> = placed
            .iter()
            .map(|&i| {
                let pose = cell.box_frame.inv_mul(&cell.shape_pose(i));
                (i, pose, cell.objects[i].shape.compute_aabb(&pose))
            })
            .collect();
        for ix in 0..nx {
            for iy in 0..ny {
                let x = (origin[0] + ix as f64 * CELL) as Real;
                let y = (origin[1] + iy as f64 * CELL) as Real;
                let ray = Ray::new(
                    Vector::new(x, y, start_z as Real),
                    Vector::new(0.0, 0.0, -1.0),
                );
                let k = ix * ny + iy;
                for (i, pose, aabb) in &shapes {
                    if x < aabb.mins.x || x > aabb.maxs.x || y < aabb.mins.y || y > aabb.maxs.y {
                        continue;
                    }
                    if let Some(toi) =
                        cell.objects[*i]
                            .shape
                            .cast_ray(pose, &ray, start_z as Real + 1.0, true)
                    {
                        let z = start_z - toi as f64;
                        if z > height[k] {
                            height[k] = z;
                            owner[k] = Some(*i);
                        }
                    }
                }
            }
        }
        HeightMap {
            nx,
            ny,
            origin,
            height,
            owner,
        }
    }

    /// Height at box-frame (x, y); `outside` beyond the floor (the walls' top is the rim).
    pub fn at(&self, x: f64, y: f64, outside: f64) -> f64 {
        let ix = ((x - self.origin[0]) / CELL).round();
        let iy = ((y - self.origin[1]) / CELL).round();
        if ix < 0.0 || iy < 0.0 || ix >= self.nx as f64 || iy >= self.ny as f64 {
            return outside;
        }
        self.height[ix as usize * self.ny + iy as usize]
    }

    /// Columns (x) and rows (y) where the height steps by more than 3 mm somewhere: `cols[c]` is
    /// true when column c differs from column c - 1. Equal-height regions end there.
    pub fn steps(&self) -> (Vec<bool>, Vec<bool>) {
        let step = 0.003;
        let mut cols = vec![false; self.nx];
        let mut rows = vec![false; self.ny];
        for (ix, col) in cols.iter_mut().enumerate() {
            for (iy, row) in rows.iter_mut().enumerate() {
                let h = self.height[ix * self.ny + iy];
                if ix > 0 && (h - self.height[(ix - 1) * self.ny + iy]).abs() > step {
                    *col = true;
                }
                if iy > 0 && (h - self.height[ix * self.ny + iy - 1]).abs() > step {
                    *row = true;
                }
            }
        }
        (cols, rows)
    }

    /// For each cell, the highest surface on the straight way to it from the arm's wall: along
    /// the line from the cell towards box-frame point `base` (the arm's base axis, beyond the
    /// wall at -x), the cell itself included. An object carried out from the base along its
    /// place's bearing passes over these.
    pub fn approach(&self, base: [f64; 2]) -> Vec<f64> {
        let mut out = self.height.clone();
        for ix in 1..self.nx {
            let x = self.origin[0] + ix as f64 * CELL;
            // One column nearer the base, the line towards it is this much nearer its y.
            let k = CELL / (x - base[0]).max(CELL);
            for iy in 0..self.ny {
                let y = self.origin[1] + iy as f64 * CELL;
                let y_in = y + (base[1] - y) * k;
                let iy_in = ((y_in - self.origin[1]) / CELL)
                    .round()
                    .clamp(0.0, (self.ny - 1) as f64) as usize;
                let i = ix * self.ny + iy;
                out[i] = out[i].max(out[(ix - 1) * self.ny + iy_in]);
            }
        }
        out
    }

    /// Heights in cm, one character a 2x2 block of cells (debugging).
    pub fn ascii(&self) -> String {
        let mut s = String::new();
        for iy in (0..self.ny).step_by(2).rev() {
            for ix in (0..self.nx).step_by(2) {
                let h = self.height[ix * self.ny + iy];
                s.push(char::from_digit(((h * 100.0) as u32 / 2).min(35), 36).unwrap_or('#'));
            }
            s.push('\n');
        }
        s
    }
}

/// One point of an object's underside: grid offset from the body origin (cells), and how far (m)
/// the underside there is above the object's lowest point.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub mx: i32,
    pub my: i32,
    pub b: f64,
}

/// An object's underside in one orientation, sampled on the height-map grid (rays cast up at the
/// shape), with what the placement needs to know about its footprint and grasp.
#[derive(Debug, Clone)]
pub struct Profile {
    pub rest: Rotation,
    pub yaw: f64,
    pub samples: Vec<Sample>,
    /// Samples where the underside is flat (within 4 mm of the lowest point); at least 1.
    pub flat: usize,
    /// True when every sample is flat: a face or an upright can standing on the floor cannot tip.
    pub flat_bottom: bool,
    /// Bounds relative to the body origin, box axes.
    pub mins: [f64; 3],
    pub maxs: [f64; 3],
    pub height: f64,
    /// Centre of mass (x, y) relative to the body origin.
    pub com: [f64; 2],
    /// Sample offset range (cells): x from `span[0]` to `span[1]`, y from `span[2]` to `span[3]`.
    pub span: [i32; 4],
    /// Where the fingers go: the footprint's centre relative to the body origin, the unit direction
    /// the jaws close along, and half the object's width across the jaws.
    pub grip_centre: [f64; 2],
    pub jaw: [f64; 2],
    pub half_width: f64,
}

impl Profile {
    pub fn of(cell: &Cell, obj: usize, rest: Rotation, yaw: f64) -> Profile {
        let o = &cell.objects[obj];
        let rot = orient::rotation(rest, yaw);
        let shape_pose = Pose::from_rotation(rot) * o.shape_local;
        let aabb = o.shape.compute_aabb(&shape_pose);
        let (mins, maxs) = (aabb.mins.as_dvec3(), aabb.maxs.as_dvec3());
        let mut samples = Vec::new();
        let kx = (
            (mins.x / CELL).ceil() as i32,
            (maxs.x / CELL).floor() as i32,
        );
        let ky = (
            (mins.y / CELL).ceil() as i32,
            (maxs.y / CELL).floor() as i32,
        );
        let below = mins.z - 0.1;
        for ix in kx.0..=kx.1 {
            for iy in ky.0..=ky.1 {
                let (dx, dy) = (ix as f64 * CELL, iy as f64 * CELL);
                let ray = Ray::new(
                    Vector::new(dx as Real, dy as Real, below as Real),
                    Vector::new(0.0, 0.0, 1.0),
                );
                if let Some(toi) = o.shape.cast_ray(&shape_pose, &ray, 1.0, true) {
                    samples.push(Sample {
                        mx: ix,
                        my: iy,
                        b: (below + toi as f64 - mins.z).max(0.0),
                    });
                }
            }
        }
        if samples.is_empty() {
            samples.push(Sample {
                mx: 0,
                my: 0,
                b: 0.0,
            });
        }
        let flat = samples.iter().filter(|s| s.b < 0.004).count().max(1);
        let span = samples.iter().fold(
            [i32::MAX, i32::MIN, i32::MAX, i32::MIN],
            |[a, b, c, d], s| [a.min(s.mx), b.max(s.mx), c.min(s.my), d.max(s.my)],
        );
        let com = rot
            * cell.world.bodies[o.body]
                .mass_properties()
                .local_mprops
                .local_com;
        // The jaws close across the narrower side of the pose at yaw 0, turned by the yaw.
        let upright = o
            .shape
            .compute_aabb(&(Pose::from_rotation(rest) * o.shape_local));
        let (ex, ey) = (
            (upright.maxs.x - upright.mins.x) as f64,
            (upright.maxs.y - upright.mins.y) as f64,
        );
        let c0 = (upright.mins + upright.maxs) * 0.5;
        let c = Rotation::from_rotation_z(yaw as Real) * Vector::new(c0.x, c0.y, 0.0);
        let (s, co) = yaw.sin_cos();
        let jaw = if ex <= ey { [co, s] } else { [-s, co] };
        Profile {
            rest,
            yaw,
            flat_bottom: flat == samples.len(),
            samples,
            flat,
            mins: [mins.x, mins.y, mins.z],
            maxs: [maxs.x, maxs.y, maxs.z],
            height: maxs.z - mins.z,
            com: [com.x as f64, com.y as f64],
            span,
            grip_centre: [c.x as f64, c.y as f64],
            jaw,
            half_width: ex.min(ey) / 2.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat 20 x 11 cell map with one 20 cm column at cell (4, 5).
    fn map_with_a_column() -> HeightMap {
        let (nx, ny) = (20, 11);
        let mut height = vec![0.0; nx * ny];
        height[4 * ny + 5] = 0.2;
        HeightMap {
            nx,
            ny,
            origin: [0.0, -5.0 * CELL],
            height,
            owner: vec![None; nx * ny],
        }
    }

    #[test]
    fn poured_volume_fills_the_low_cells_to_one_level_around_what_stands() {
        let mut map = map_with_a_column();
        map.owner[4 * map.ny + 5] = Some(3);
        // Half the volume of 219 cells 5 cm deep: 2.5 cm everywhere but the column.
        let cells = (map.nx * map.ny - 1) as f64;
        map.pour(cells * CELL * CELL * 0.025);
        assert!((map.height[0] - 0.025).abs() < 1e-9, "{}", map.height[0]);
        assert_eq!(map.owner[0], None);
        assert_eq!(
            map.height[4 * map.ny + 5],
            0.2,
            "the column stands out of it"
        );
        assert_eq!(map.owner[4 * map.ny + 5], Some(3));
        // More than fills the map to the column's top: the column is covered too.
        map.pour(1.0);
        assert!(map.height.iter().all(|&h| h > 0.2));
    }

    #[test]
    fn the_way_from_the_arm_passes_over_what_stands_between_and_not_beside() {
        let map = map_with_a_column();
        // The base straight behind the column, on the map's centre line.
        let way = map.approach([-0.3, 0.0]);
        let at = |ix: usize, iy: usize| way[ix * map.ny + iy];
        assert_eq!(at(3, 5), 0.0, "nearer the arm than the column");
        assert_eq!(at(4, 5), 0.2, "the column itself");
        assert_eq!(at(19, 5), 0.2, "behind the column");
        assert_eq!(at(19, 7), 0.0, "beside the way");
        // From a base off to the side, the way runs diagonally: the shadow turns with it.
        let way = map.approach([-0.1, -0.1]);
        let at = |ix: usize, iy: usize| way[ix * map.ny + iy];
        assert_eq!(at(9, 10), 0.2);
        assert_eq!(at(9, 5), 0.0);
    }
}
