//! Draws the learned chain as the paper's figure does: objects as nodes, layered from the objects
//! packed first (top) to those packed last (bottom), kept transitions as arrows labelled with
//! their probability. Plain SVG text, no dependencies.
//!
//! Layers: `start` alone on top, then the objects sorted by mean position in training, cut into
//! rows of `per_row`. Within a row, nodes are ordered by the probability-weighted mean x of their
//! predecessors in the rows above (fewer crossings), then by mean position. Arrows below
//! `min_prob` are left out; self-loops are drawn as a small loop beside the node.

use sequence::chain::START;
use sequence::Model;
use std::fmt::Write;

#[derive(Debug, Clone, Copy)]
pub struct SvgOptions {
    pub min_prob: f64,
    pub per_row: usize,
}

impl Default for SvgOptions {
    fn default() -> Self {
        SvgOptions {
            min_prob: 0.1,
            per_row: 4,
        }
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The label of a state: the object name without its catalog number.
fn label(name: &str) -> &str {
    match name.split_once(' ') {
        Some((num, rest)) if num.chars().all(|c| c.is_ascii_digit()) => rest,
        _ => name,
    }
}

/// Sizes of the drawing, in pixels: a node, a column and a row of nodes, the margin.
const NODE_W: f64 = 150.0;
const NODE_H: f64 = 34.0;
const COL_W: f64 = 230.0;
const ROW_H: f64 = 150.0;
const MARGIN: f64 = 60.0;

/// Where each state is drawn (`placed`: drawn at all).
struct Positions {
    pos: Vec<(f64, f64)>,
    placed: Vec<bool>,
}

/// Renders the model's chain.
pub fn chain_svg(model: &Model, opt: &SvgOptions) -> String {
    let per_row = opt.per_row.max(1);
    let rows = layers(model, per_row);
    let width = MARGIN * 2.0 + COL_W * (per_row as f64 + 0.5);
    let height = MARGIN * 2.0 + ROW_H * (rows.len() - 1) as f64 + NODE_H;
    let at = positions(model, &rows, width);
    let mut svg = String::new();
    header(&mut svg, model, opt, width, height);
    arrows(&mut svg, model, opt, &at);
    nodes(&mut svg, model, &at);
    svg += "</svg>\n";
    svg
}

/// The rows of states: `start`, then the objects by mean position, `per_row` a row.
fn layers(model: &Model, per_row: usize) -> Vec<Vec<usize>> {
    let n = model.catalog.len();
    let mut order: Vec<usize> = model.fallback.clone(); // by mean position
    order.retain(|&o| o < n);
    std::iter::once(vec![START])
        .chain(
            order
                .chunks(per_row)
                .map(|c| c.iter().map(|&o| o + 1).collect()),
        )
        .collect()
}

/// Each state's centre, row by row from the top.
fn positions(model: &Model, rows: &[Vec<usize>], width: f64) -> Positions {
    let n = model.catalog.len();
    let mut at = Positions {
        pos: vec![(0.0f64, 0.0f64); n + 1],
        placed: vec![false; n + 1],
    };
    for (r, row) in rows.iter().enumerate() {
        let mut row = row.clone();
        if r > 0 {
            row = by_predecessors(model, &row, &at, width);
        }
        let k = row.len() as f64;
        for (i, &s) in row.iter().enumerate() {
            // Odd rows shift by a quarter column so arrows between rows do not run vertically
            // through the nodes in between.
            let stagger = if r % 2 == 1 {
                -COL_W / 4.0
            } else {
                COL_W / 4.0
            };
            let x = width / 2.0
                + (i as f64 - (k - 1.0) / 2.0) * COL_W
                + if r > 0 { stagger } else { 0.0 };
            let y = MARGIN + r as f64 * ROW_H + NODE_H / 2.0;
            at.pos[s] = (x, y);
            at.placed[s] = true;
        }
    }
    at
}

/// A row's states by the probability-weighted mean x of their predecessors already placed
/// (the middle when none), then by their place in the row: fewer crossings.
fn by_predecessors(model: &Model, row: &[usize], at: &Positions, width: f64) -> Vec<usize> {
    let n = model.catalog.len();
    let bary = |s: usize| {
        let (mut wsum, mut xsum) = (0.0, 0.0);
        for f in 0..=n {
            if at.placed[f] {
                let p = model.chain.prob(f, s);
                wsum += p;
                xsum += p * at.pos[f].0;
            }
        }
        if wsum > 0.0 {
            xsum / wsum
        } else {
            width / 2.0
        }
    };
    let mut keyed: Vec<(f64, usize, usize)> = row
        .iter()
        .enumerate()
        .map(|(i, &s)| (bary(s), i, s))
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    keyed.into_iter().map(|k| k.2).collect()
}

/// The `<svg>` element, the arrow head, the background and the title.
fn header(svg: &mut String, model: &Model, opt: &SvgOptions, width: f64, height: f64) {
    let _ = writeln!(
        svg,
        concat!(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" "#,
            r#"viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif">"#,
            "\n",
            r#"<defs><marker id="arrow" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="7" "#,
            r##"markerHeight="7" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" "##,
            r##"fill="#444"/></marker></defs>"##,
            "\n",
            r#"<rect width="100%" height="100%" fill="white"/>"#,
            "\n",
            r#"<text x="{:.0}" y="24" text-anchor="middle" font-size="15">Packing order chain: "#,
            "{} pairs kept (support &gt;= {}), arrows with probability &gt;= {}</text>",
        ),
        width / 2.0,
        model.chain.n_pairs(),
        model.params.support_threshold,
        opt.min_prob,
        width = width,
        height = height,
    );
}

/// Every kept transition of at least `min_prob` between drawn states, then all their labels
/// (so that no arrow is drawn over a label).
fn arrows(svg: &mut String, model: &Model, opt: &SvgOptions, at: &Positions) {
    let n = model.catalog.len();
    let mut labels = String::new();
    for f in 0..=n {
        for (t, p) in model.chain.out(f) {
            if p < opt.min_prob || !at.placed[f] || !at.placed[t] {
                continue;
            }
            if f == t {
                self_loop(svg, &mut labels, at.pos[f], p);
                continue;
            }
            arrow(svg, &mut labels, at.pos[f], at.pos[t], p);
        }
    }
    *svg += &labels;
}

/// An arrow's stroke width and opacity: the likelier, the bolder.
fn stroke(p: f64) -> (f64, f64) {
    (0.6 + 3.5 * p, 0.35 + 0.65 * p)
}

/// A transition from a state to itself: a small loop beside the node at `(x1, y1)`.
fn self_loop(svg: &mut String, labels: &mut String, (x1, y1): (f64, f64), p: f64) {
    let (sw, op) = stroke(p);
    let (cx, cy) = (x1 + NODE_W / 2.0, y1);
    let _ = writeln!(
        svg,
        concat!(
            r##"<path d="M{:.1},{:.1} C{:.1},{:.1} {:.1},{:.1} {:.1},{:.1}" "##,
            r##"fill="none" stroke="#444" stroke-opacity="{op:.2}" "##,
            r##"stroke-width="{sw:.2}" marker-end="url(#arrow)"/>"##,
        ),
        cx - 10.0,
        cy - NODE_H / 2.0,
        cx + 30.0,
        cy - 45.0,
        cx + 40.0,
        cy + 10.0,
        cx,
        cy + 4.0,
        op = op,
        sw = sw,
    );
    let _ = writeln!(
        labels,
        r##"<text x="{:.1}" y="{:.1}" font-size="11" fill="#a00">{p:.2}</text>"##,
        cx + 30.0,
        cy - 22.0
    );
}

/// The curve of an arrow between two node centres: where it leaves, its control point, where
/// it enters.
fn curve((x1, y1): (f64, f64), (x2, y2): (f64, f64)) -> [(f64, f64); 3] {
    // Leave and enter at the node borders; curve sideways so opposite arrows separate.
    let (dx, dy) = (x2 - x1, y2 - y1);
    let len = (dx * dx + dy * dy).sqrt().max(1e-6);
    let clip = |dxu: f64, dyu: f64| {
        let tx = if dxu.abs() > 1e-9 {
            (NODE_W / 2.0) / dxu.abs()
        } else {
            f64::INFINITY
        };
        let ty = if dyu.abs() > 1e-9 {
            (NODE_H / 2.0) / dyu.abs()
        } else {
            f64::INFINITY
        };
        tx.min(ty)
    };
    let (ux, uy) = (dx / len, dy / len);
    let c = clip(ux, uy) + 2.0;
    let (sx, sy) = (x1 + ux * c, y1 + uy * c);
    let (ex, ey) = (x2 - ux * c, y2 - uy * c);
    // Arrows within a row arc well clear of the nodes between their ends.
    let bend = if dy.abs() < 1.0 {
        0.25 * len.min(700.0)
    } else {
        0.12 * len.min(400.0)
    };
    let (mx, my) = ((sx + ex) / 2.0 - uy * bend, (sy + ey) / 2.0 + ux * bend);
    [(sx, sy), (mx, my), (ex, ey)]
}

/// A transition between two states: a curved arrow, and its probability on the curve.
fn arrow(svg: &mut String, labels: &mut String, from: (f64, f64), to: (f64, f64), p: f64) {
    let (sw, op) = stroke(p);
    let [(sx, sy), (mx, my), (ex, ey)] = curve(from, to);
    let _ = writeln!(
        svg,
        concat!(
            r##"<path d="M{sx:.1},{sy:.1} Q{mx:.1},{my:.1} {ex:.1},{ey:.1}" "##,
            r##"fill="none" stroke="#444" stroke-opacity="{op:.2}" "##,
            r##"stroke-width="{sw:.2}" marker-end="url(#arrow)"/>"##,
        ),
        sx = sx,
        sy = sy,
        mx = mx,
        my = my,
        ex = ex,
        ey = ey,
        op = op,
        sw = sw,
    );
    // Label on the curve at t = 0.5.
    let (lx, ly) = (
        0.25 * sx + 0.5 * mx + 0.25 * ex,
        0.25 * sy + 0.5 * my + 0.25 * ey,
    );
    let _ = writeln!(
        labels,
        concat!(
            r##"<text x="{lx:.1}" y="{ly:.1}" font-size="11" text-anchor="middle" "##,
            r##"fill="#a00" stroke="white" stroke-width="3" paint-order="stroke">"##,
            "{p:.2}</text>",
        ),
        lx = lx,
        ly = ly,
        p = p,
    );
}

/// Every drawn state as a labelled box (`start` in yellow).
fn nodes(svg: &mut String, model: &Model, at: &Positions) {
    let name = |s: usize| {
        if s == START {
            "start".to_string()
        } else {
            label(&model.catalog.names[s - 1]).to_string()
        }
    };
    for s in 0..=model.catalog.len() {
        if !at.placed[s] {
            continue;
        }
        let (x, y) = at.pos[s];
        let fill = if s == START { "#ffe7a8" } else { "#d8e8ff" };
        let _ = writeln!(
            svg,
            concat!(
                r##"<rect x="{:.1}" y="{:.1}" width="{node_w}" height="{node_h}" rx="10" "##,
                r##"fill="{fill}" stroke="#246"/>"##,
                r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle" font-size="13">{}</text>"#,
            ),
            x - NODE_W / 2.0,
            y - NODE_H / 2.0,
            y + 4.5,
            esc(&name(s)),
            node_w = NODE_W,
            node_h = NODE_H,
            fill = fill,
            x = x,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_every_object_and_strong_arrow() {
        let m = Model::builtin();
        let svg = chain_svg(&m, &SvgOptions::default());
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<rect x=").count(), m.catalog.len() + 1);
        let strong = (0..=m.catalog.len())
            .flat_map(|f| m.chain.out(f).map(|e| e.1).collect::<Vec<_>>())
            .filter(|&p| p >= 0.1)
            .count();
        assert_eq!(svg.matches("marker-end").count(), strong);
        assert_eq!(label("003 cracker box"), "cracker box");
    }
}
