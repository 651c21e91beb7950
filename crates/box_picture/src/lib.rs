//! A picture of a packed box (`packing order --svg FILE`, `arm_bench --svg-dir DIR`), drawn from
//! the order's placements (`/placements`: each object's settled pose in the world frame) and the
//! catalog (its size).
//!
//! Two views of the box's inside, to scale: from above (x away from the arm to the right, y to
//! the left of the arm up the page) and from the side (looking along +y: x to the right, z up),
//! each object the outline of its upright bounding box as it settled (the eight corners turned
//! by its orientation, projected, their convex hull). Colours go from blue (packed first) to red
//! (packed last), each outline is labelled with its packing number; the rim is a dashed line in
//! the side view, what stands above it is outlined in red and named with how far; objects left
//! on the table are listed. Higher objects are drawn over lower ones from above, nearer over
//! farther from the side.

use catalog::{Catalog, ObjectSpec, Shape};
use packing_msgs::geometry_msgs::{Point, Quaternion};
use packing_msgs::msg::PlacementResult;
use std::fmt::Write as _;

/// Where the `box` frame (centre of the inner floor) is in the world: `urdf/cell.urdf`'s
/// `world_to_box` joint, the source of truth (`planning::CELL_BOX_XY` is this too): a test checks
/// this against it.
pub const BOX_ORIGIN: [f64; 3] = [0.48, 0.0, 0.865];
/// Pixels per metre.
const SCALE: f64 = 1000.0;
const MARGIN: f64 = 40.0;
/// Space left above the rim in the side view (m), so what stands above it shows.
const HEADROOM: f64 = 0.12;

/// One packed object as drawn.
struct Drawn<'a> {
    number: usize,
    name: &'a str,
    top: Outline,
    side: Outline,
    /// Highest point above the box floor (m) and lowest y (for the side view's depth order).
    height: f64,
    near_y: f64,
    colour: String,
}

/// What an object looks like in one view (box-frame metres).
enum Outline {
    Polygon(Vec<[f64; 2]>),
    Circle([f64; 2], f64),
}

/// A sphere is a circle in both views, an upright cylinder one from above; the rest are the
/// hulls of their turned bounding boxes.
fn outlines(
    shape: Shape,
    size: [f64; 3],
    corners: &[[f64; 3]],
    q: &Quaternion,
) -> (Outline, Outline) {
    let centre = corners.iter().fold([0.0; 3], |a, c| {
        [a[0] + c[0] / 8.0, a[1] + c[1] / 8.0, a[2] + c[2] / 8.0]
    });
    let project =
        |i: usize, j: usize| Outline::Polygon(hull(corners.iter().map(|c| [c[i], c[j]]).collect()));
    match shape {
        Shape::Sphere => {
            let r = size.iter().copied().fold(0.0, f64::max) / 2.0;
            (
                Outline::Circle([centre[0], centre[1]], r),
                Outline::Circle([centre[0], centre[2]], r),
            )
        }
        Shape::Cylinder if rotate(q, [0.0, 0.0, 1.0])[2].abs() > 0.99 => {
            let r = size[0].max(size[1]) / 2.0;
            (Outline::Circle([centre[0], centre[1]], r), project(0, 2))
        }
        _ => (project(0, 1), project(0, 2)),
    }
}

/// The SVG of an order's packed box. `placements` in any order; those not in the box are listed.
pub fn packed_box(order_id: &str, catalog: &Catalog, placements: &[PlacementResult]) -> String {
    let mut placements: Vec<&PlacementResult> = placements.iter().collect();
    placements.sort_by_key(|p| p.index);
    let packed: Vec<&PlacementResult> = placements.iter().copied().filter(|p| p.in_box).collect();
    let left: Vec<&str> = placements
        .iter()
        .filter(|p| !p.in_box)
        .map(|p| p.object.as_str())
        .collect();
    let (drawn, unknown) = draw_packed(catalog, &packed);
    let layout = Layout::new(catalog.box_spec.inner, drawn.len() + 3);

    let mut svg = String::new();
    header(&mut svg, &layout, order_id, packed.len(), placements.len());
    top_view(&mut svg, &layout, &drawn);
    side_view(&mut svg, &layout, &drawn);
    legend(&mut svg, &layout, &drawn, &left, &unknown);
    svg.push_str("</svg>\n");
    svg
}

/// The packed objects as drawn, numbered and coloured in packing order, and the names of those
/// the catalog does not know (not drawn, only listed).
fn draw_packed<'a>(
    catalog: &Catalog,
    packed: &[&'a PlacementResult],
) -> (Vec<Drawn<'a>>, Vec<&'a str>) {
    let mut drawn = Vec::new();
    let mut unknown = Vec::new();
    for (i, p) in packed.iter().enumerate() {
        let Some(spec) = catalog.lookup(&p.object) else {
            unknown.push(p.object.as_str());
            continue;
        };
        drawn.push(Drawn::new(i, packed.len(), spec, p));
    }
    (drawn, unknown)
}

impl<'a> Drawn<'a> {
    /// The `i`th of `n` packed objects, `spec` from the catalog, where it settled.
    fn new(i: usize, n: usize, spec: &ObjectSpec, p: &'a PlacementResult) -> Drawn<'a> {
        let corners = corners(spec.size, &p.pose.position, &p.pose.orientation);
        let (r, g, b) = ramp(i, n);
        let (top, side) = outlines(spec.shape, spec.size, &corners, &p.pose.orientation);
        Drawn {
            number: i + 1,
            name: &p.object,
            top,
            side,
            height: corners.iter().map(|c| c[2]).fold(f64::MIN, f64::max),
            near_y: corners.iter().map(|c| c[1]).fold(f64::MAX, f64::min),
            colour: format!("#{r:02x}{g:02x}{b:02x}"),
        }
    }
}

/// Where things go in the picture: the top view, then the side view to its right; the legend
/// below both.
struct Layout {
    /// The box's inside (m): length along x, width along y, the rim's height above the floor.
    inner_x: f64,
    inner_y: f64,
    rim: f64,
    /// Left edge of the side view's panel (px).
    side_x0: f64,
    /// Height of the taller view (px): the legend starts below it.
    views_h: f64,
    width: f64,
    height: f64,
}

impl Layout {
    fn new([inner_x, inner_y, rim]: [f64; 3], legend_lines: usize) -> Layout {
        let panel_w = inner_x * SCALE + 2.0 * MARGIN;
        let top_h = inner_y * SCALE + 2.0 * MARGIN;
        let side_h = (rim + HEADROOM) * SCALE + 2.0 * MARGIN;
        let views_h = top_h.max(side_h);
        Layout {
            inner_x,
            inner_y,
            rim,
            side_x0: panel_w + MARGIN,
            views_h,
            width: 2.0 * panel_w + MARGIN,
            height: views_h + 18.0 * legend_lines as f64 + MARGIN,
        }
    }

    /// Box coordinates (m, box frame) to pixels, from above.
    fn top_px(&self, [x, y]: [f64; 2]) -> [f64; 2] {
        [
            MARGIN + (x + self.inner_x / 2.0) * SCALE,
            MARGIN + (self.inner_y / 2.0 - y) * SCALE,
        ]
    }

    /// Box coordinates (m, box frame) to pixels, from the side.
    fn side_px(&self, [x, z]: [f64; 2]) -> [f64; 2] {
        [
            self.side_x0 + MARGIN + (x + self.inner_x / 2.0) * SCALE,
            MARGIN + (self.rim + HEADROOM - z) * SCALE,
        ]
    }

    /// Whether `d` stands above the rim (by more than a millimetre), so is outlined in red.
    fn above_rim(&self, d: &Drawn) -> bool {
        d.height > self.rim + 0.001
    }
}

/// The opening tag, the background and the two views' titles.
fn header(svg: &mut String, layout: &Layout, order_id: &str, packed: usize, placed: usize) {
    let Layout { width, height, .. } = *layout;
    let _ = writeln!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" \
         viewBox=\"0 0 {width:.0} {height:.0}\" font-family=\"sans-serif\" font-size=\"13\">"
    );
    let _ = writeln!(svg, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let _ = writeln!(
        svg,
        "<text x=\"{MARGIN}\" y=\"22\" font-size=\"15\">order {}: {} of {} in the box, from above</text>",
        escape(order_id),
        packed,
        placed
    );
    let _ = writeln!(
        svg,
        "<text x=\"{}\" y=\"22\" font-size=\"15\">from the side (looking along +y), rim dashed</text>",
        layout.side_x0 + MARGIN
    );
}

/// Top view: the inner walls, where the arm is (in both views), then the objects, lowest first.
fn top_view(svg: &mut String, layout: &Layout, drawn: &[Drawn]) {
    let Layout {
        inner_x,
        inner_y,
        rim,
        side_x0,
        ..
    } = *layout;
    let [x0, y0] = layout.top_px([-inner_x / 2.0, inner_y / 2.0]);
    let _ = writeln!(
        svg,
        "<rect x=\"{x0:.1}\" y=\"{y0:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"#f4ead9\" stroke=\"#8a6d3b\" stroke-width=\"3\"/>",
        inner_x * SCALE,
        inner_y * SCALE
    );
    // "arm" on the arm's side (-x) of each view, half way down the box.
    for (x, y) in [
        (x0 - 30.0, y0 + inner_y * SCALE / 2.0),
        (
            side_x0 + MARGIN - 30.0,
            MARGIN + (rim / 2.0 + HEADROOM) * SCALE,
        ),
    ] {
        let _ = writeln!(
            svg,
            "<text x=\"{x:.1}\" y=\"{y:.1}\" fill=\"#666\">arm</text>"
        );
    }
    let mut by_height: Vec<&Drawn> = drawn.iter().collect();
    by_height.sort_by(|a, b| a.height.total_cmp(&b.height));
    for d in &by_height {
        let to_px = |p| layout.top_px(p);
        polygon(svg, "top", d, &d.top, to_px, layout.above_rim(d));
    }
}

/// Side view: walls and floor, the objects, farthest (largest y) first, then the rim over them.
fn side_view(svg: &mut String, layout: &Layout, drawn: &[Drawn]) {
    let Layout { inner_x, rim, .. } = *layout;
    let [fx0, fy] = layout.side_px([-inner_x / 2.0, 0.0]);
    let [fx1, ry] = layout.side_px([inner_x / 2.0, rim]);
    let _ = writeln!(
        svg,
        "<polyline points=\"{fx0:.1},{ry:.1} {fx0:.1},{fy:.1} {fx1:.1},{fy:.1} {fx1:.1},{ry:.1}\" fill=\"#f4ead9\" stroke=\"#8a6d3b\" stroke-width=\"3\"/>"
    );
    let mut by_depth: Vec<&Drawn> = drawn.iter().collect();
    by_depth.sort_by(|a, b| b.near_y.total_cmp(&a.near_y));
    for d in &by_depth {
        let to_px = |p| layout.side_px(p);
        polygon(svg, "side", d, &d.side, to_px, layout.above_rim(d));
    }
    let _ = writeln!(
        svg,
        "<line x1=\"{:.1}\" y1=\"{ry:.1}\" x2=\"{:.1}\" y2=\"{ry:.1}\" stroke=\"#c0392b\" stroke-width=\"2\" stroke-dasharray=\"8 5\"/>",
        fx0 - 15.0,
        fx1 + 15.0
    );
    let _ = writeln!(
        svg,
        "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"#c0392b\">rim</text>",
        fx1 + 18.0,
        ry + 4.0
    );
}

/// Legend, below the views: packing order, what stands above the rim, what was left out.
fn legend(svg: &mut String, layout: &Layout, drawn: &[Drawn], left: &[&str], unknown: &[&str]) {
    let mut y = layout.views_h + 10.0;
    for d in drawn {
        let above = d.height - layout.rim;
        let note = if above > 0.001 {
            format!(" (stands {:.1} cm above the rim)", above * 100.0)
        } else {
            String::new()
        };
        let _ = writeln!(
            svg,
            "<rect x=\"{MARGIN}\" y=\"{:.1}\" width=\"12\" height=\"12\" fill=\"{}\"/><text x=\"{:.1}\" y=\"{:.1}\">{} {}{}</text>",
            y - 10.0,
            d.colour,
            MARGIN + 18.0,
            y,
            d.number,
            escape(d.name),
            note
        );
        y += 18.0;
    }
    for line in not_drawn(left, unknown) {
        let _ = writeln!(
            svg,
            "<text x=\"{MARGIN}\" y=\"{:.1}\">{}</text>",
            y + 4.0,
            escape(&line)
        );
        y += 18.0;
    }
}

/// The legend's last lines: what is not in the picture, or that nothing is missing.
fn not_drawn(left: &[&str], unknown: &[&str]) -> Vec<String> {
    let mut rest = Vec::new();
    if !left.is_empty() {
        rest.push(format!("left out: {}", left.join(", ")));
    }
    if !unknown.is_empty() {
        rest.push(format!(
            "not in the catalog (not drawn): {}",
            unknown.join(", ")
        ));
    }
    if rest.is_empty() {
        rest.push("nothing left out".into());
    }
    rest
}

fn polygon(
    svg: &mut String,
    view: &str,
    d: &Drawn,
    outline: &Outline,
    to_px: impl Fn([f64; 2]) -> [f64; 2],
    above_rim: bool,
) {
    let (stroke, width) = if above_rim {
        ("#c0392b", 3)
    } else {
        ("#333333", 1)
    };
    let style = format!(
        "fill=\"{}\" fill-opacity=\"0.8\" stroke=\"{stroke}\" stroke-width=\"{width}\"",
        d.colour
    );
    let (shape, [cx, cy]) = match outline {
        Outline::Polygon(points) => {
            let px: Vec<[f64; 2]> = points.iter().map(|p| to_px(*p)).collect();
            let list: Vec<String> = px.iter().map(|[x, y]| format!("{x:.1},{y:.1}")).collect();
            let n = px.len().max(1) as f64;
            let centre = [
                px.iter().map(|p| p[0]).sum::<f64>() / n,
                px.iter().map(|p| p[1]).sum::<f64>() / n,
            ];
            (
                format!("<polygon points=\"{}\" {style}/>", list.join(" ")),
                centre,
            )
        }
        Outline::Circle(centre, r) => {
            let [x, y] = to_px(*centre);
            let r = r * SCALE;
            (
                format!("<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{r:.1}\" {style}/>"),
                [x, y],
            )
        }
    };
    let _ = writeln!(
        svg,
        "<g data-view=\"{view}\" data-object=\"{}\">{shape}\
         <text x=\"{cx:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-weight=\"bold\">{}</text></g>",
        escape(d.name),
        cy + 4.0,
        d.number
    );
}

/// The eight corners of an upright `size` box turned by `q` and centred on `at`, in the box
/// frame (metres from the centre of the inner floor).
fn corners(size: [f64; 3], at: &Point, q: &Quaternion) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(8);
    for sx in [-0.5, 0.5] {
        for sy in [-0.5, 0.5] {
            for sz in [-0.5, 0.5] {
                let v = rotate(q, [sx * size[0], sy * size[1], sz * size[2]]);
                out.push([
                    at.x + v[0] - BOX_ORIGIN[0],
                    at.y + v[1] - BOX_ORIGIN[1],
                    at.z + v[2] - BOX_ORIGIN[2],
                ]);
            }
        }
    }
    out
}

/// `v` turned by the unit quaternion `q` (normalised here; a zero one turns nothing).
fn rotate(q: &Quaternion, v: [f64; 3]) -> [f64; 3] {
    let n = (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
    if n < 1e-12 {
        return v;
    }
    let (w, x, y, z) = (q.w / n, q.x / n, q.y / n, q.z / n);
    // v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z).
    let u = [x, y, z];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(u, v);
    let t2 = cross(u, t);
    [
        v[0] + 2.0 * (w * t[0] + t2[0]),
        v[1] + 2.0 * (w * t[1] + t2[1]),
        v[2] + 2.0 * (w * t[2] + t2[2]),
    ]
}

/// Convex hull (Andrew's monotone chain), counter-clockwise.
fn hull(mut points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points.dedup_by(|a, b| (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
    if points.len() < 3 {
        return points;
    }
    let turn = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut lower: Vec<[f64; 2]> = Vec::new();
    for &p in &points {
        while lower.len() >= 2 && turn(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<[f64; 2]> = Vec::new();
    for &p in points.iter().rev() {
        while upper.len() >= 2 && turn(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// Blue (first) to red (last), as 8-bit RGB.
fn ramp(i: usize, n: usize) -> (u8, u8, u8) {
    let t = if n <= 1 {
        0.0
    } else {
        i as f64 / (n - 1) as f64
    };
    let (r, g, b) = hsv((1.0 - t) * 0.62, 0.7, 0.9);
    let byte = |f: f64| (f * 255.0).round().clamp(0.0, 255.0) as u8;
    (byte(r), byte(g), byte(b))
}

/// HSV (all in 0..1) to RGB (0..1): the colours of the cell's pictures and markers.
pub fn hsv(h: f64, s: f64, v: f64) -> (f64, f64, f64) {
    let h6 = (h.rem_euclid(1.0)) * 6.0;
    let c = v * s;
    let x = c * (1.0 - (h6 % 2.0 - 1.0).abs());
    let (r, g, b) = match h6 as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    (r + m, g + m, b + m)
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use packing_msgs::geometry_msgs::Pose;

    fn placed(
        index: u32,
        object: &str,
        at: [f64; 3],
        q: [f64; 4],
        in_box: bool,
    ) -> PlacementResult {
        PlacementResult {
            order_id: "o-1".into(),
            object: object.into(),
            index,
            in_box,
            pose: Pose {
                position: Point {
                    x: at[0],
                    y: at[1],
                    z: at[2],
                },
                orientation: Quaternion {
                    x: q[0],
                    y: q[1],
                    z: q[2],
                    w: q[3],
                },
            },
            ..PlacementResult::default()
        }
    }

    const UPRIGHT: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

    #[test]
    fn every_packed_object_is_drawn_in_both_views_and_the_rest_is_listed() {
        let catalog = Catalog::builtin();
        let z = BOX_ORIGIN[2];
        let placements = [
            // A sugar box standing (0.176 high) and a tuna can lying flat, in the box; an apple
            // left on the table.
            placed(0, "004 sugar box", [0.40, 0.05, z + 0.088], UPRIGHT, true),
            placed(2, "013 apple", [0.0, 0.4, 0.9], UPRIGHT, false),
            placed(
                1,
                "007 tuna fish can",
                [0.55, -0.05, z + 0.017],
                UPRIGHT,
                true,
            ),
        ];
        let svg = packed_box("o-1", &catalog, &placements);
        assert!(svg.starts_with("<svg ") && svg.ends_with("</svg>\n"));
        for object in ["004 sugar box", "007 tuna fish can"] {
            for view in ["top", "side"] {
                let tag = format!("<g data-view=\"{view}\" data-object=\"{object}\">");
                assert_eq!(svg.matches(&tag).count(), 1, "{object} {view}");
            }
        }
        assert!(!svg.contains("data-object=\"013 apple\""));
        assert!(svg.contains("left out: 013 apple"));
        assert!(svg.contains("2 of 3 in the box"));
        // The sugar box (0.176) stands 1.1 cm above the 0.165 rim, the can does not.
        assert!(svg.contains("1 004 sugar box (stands 1.1 cm above the rim)"));
        assert!(svg.contains("2 007 tuna fish can</text>"));
        assert_eq!(
            svg.matches("stroke=\"#c0392b\" stroke-width=\"3\"").count(),
            2
        );
    }

    #[test]
    fn a_box_on_its_side_has_its_turned_footprint() {
        // The sugar box (0.049 x 0.094 x 0.176) turned 90 degrees about x: y and z swap.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let c = corners(
            [0.049, 0.094, 0.176],
            &Point {
                x: BOX_ORIGIN[0],
                y: 0.0,
                z: BOX_ORIGIN[2] + 0.047,
            },
            &Quaternion {
                x: h,
                y: 0.0,
                z: 0.0,
                w: h,
            },
        );
        let span = |k: usize| {
            c.iter().map(|p| p[k]).fold(f64::MIN, f64::max)
                - c.iter().map(|p| p[k]).fold(f64::MAX, f64::min)
        };
        assert!((span(0) - 0.049).abs() < 1e-9);
        assert!((span(1) - 0.176).abs() < 1e-9);
        assert!((span(2) - 0.094).abs() < 1e-9);
        let top = hull(c.iter().map(|p| [p[0], p[1]]).collect());
        assert_eq!(top.len(), 4, "a rectangle from above: {top:?}");
    }

    #[test]
    fn the_box_origin_is_the_one_in_the_cell_urdf() {
        assert_eq!(urdf_box_origin(), BOX_ORIGIN);
    }

    /// The `xyz` of `urdf/cell.urdf`'s `world_to_box` joint: where the `box` frame is in the world.
    fn urdf_box_origin() -> Vec<f64> {
        let urdf = include_str!("../../../urdf/cell.urdf");
        let joint = urdf.split("<joint name=\"world_to_box\"").nth(1).unwrap();
        let joint = joint.split("</joint>").next().unwrap();
        let xyz = joint.split("<origin xyz=\"").nth(1).unwrap();
        let xyz = xyz.split('"').next().unwrap();
        xyz.split_whitespace().map(|v| v.parse().unwrap()).collect()
    }

    #[test]
    fn colours_run_from_blue_to_red() {
        let (r0, _, b0) = ramp(0, 5);
        let (r4, _, b4) = ramp(4, 5);
        assert!(b0 > r0 && r4 > b4);
        assert_eq!(ramp(0, 1), ramp(0, 1));
    }
}
