//! A policy's totals over a packing run: objects in the box, orders completed, fragile objects
//! overloaded, why objects are not in the box, the people replay's releases; from the episodes
//! packed in this process ([`Stats::add`]) or from what the launched cell published
//! ([`Stats::add_cell`]); and the JSON `arm_bench --json` prints of them ([`Stats::json`]).

use crate::replay::Release;
use crate::through_cell::{CellOutcome, PlacerTimes};
use arm_episode::episode::{EpisodeOutcome, OrderOutcome};
use catalog::Catalog;
use order_execution::executor::reason_code;

/// A release in the people replay that starts this deep (m) or deeper in something overlaps.
pub const OVERLAP: f64 = 0.002;

#[derive(Default)]
pub struct Stats {
    pub orders: usize,
    /// Orders that ended DONE, and orders with every object in the box (the same, as an order
    /// is DONE only then).
    pub done: usize,
    pub complete: usize,
    /// Sum over orders of the utility (objects' volume / box volume up to the highest top).
    pub utility: f64,
    /// Each order's highest top over the rim (m), of the objects in the box.
    pub tops: Vec<f64>,
    pub objects: usize,
    pub in_box: usize,
    pub below_rim: usize,
    pub fragile: usize,
    pub fragile_over: usize,
    pub orders_over: usize,
    /// Sum of the bounding volumes (m^3) of the objects that ended in the box.
    pub volume_in_box: f64,
    /// Each failed order's reason code (`OrderStatus::REASON_*`) and reason.
    pub reasons: Vec<(u8, String)>,
    /// Objects not in the box per cause ([`arm_episode::episode::ObjectOutcome::failure`]), and per
    /// (object name, cause).
    pub causes: Vec<(String, usize)>,
    pub by_object: Vec<((String, String), usize)>,
    /// Fragile objects over their limit, per order and object id, with the peak and the limit (N).
    pub overloaded: Vec<String>,
    pub wall_s: f64,
    /// People replay: releases, those starting [`OVERLAP`] or deeper in something, and the
    /// deepest start (m) with what it was.
    pub releases: usize,
    pub overlapping: usize,
    /// Releases starting [`OVERLAP`] or deeper in something where the person released it.
    pub overlapping_at_release: usize,
    pub worst_start: (f64, String),
    /// Each order's objects in the box, sorted by name.
    pub in_box_by_order: Vec<(String, Vec<String>)>,
    /// Packed through the launched cell: the figures its messages do not carry are not known.
    pub through_cell: bool,
    /// Through the cell: what the placer node said of its answer times, order by order.
    pub placer_times: Vec<PlacerTimes>,
}

/// Adds one to `key`'s count.
pub fn count<K: PartialEq>(counts: &mut Vec<(K, usize)>, key: K) {
    match counts.iter_mut().find(|(k, _)| *k == key) {
        Some(e) => e.1 += 1,
        None => counts.push((key, 1)),
    }
}

impl Stats {
    pub fn add_releases(&mut self, releases: &[Release]) {
        self.releases += releases.len();
        for r in releases {
            self.overlapping += (r.depth >= OVERLAP) as usize;
            self.overlapping_at_release += (r.depth_at_release >= OVERLAP) as usize;
            if r.depth > self.worst_start.0 {
                self.worst_start = (r.depth, format!("{} into {}", r.object, r.with));
            }
        }
    }

    pub fn add(&mut self, out: &EpisodeOutcome, catalog: &Catalog) {
        self.volume_in_box += volume_in_box(out, catalog);
        self.orders += 1;
        self.complete += (!out.objects.is_empty() && out.objects.iter().all(|o| o.in_box)) as usize;
        let (utility, top) = fullness(out, catalog);
        self.utility += utility;
        self.tops.extend(top);
        match &out.outcome {
            OrderOutcome::Done => self.done += 1,
            OrderOutcome::Failed(r) => self.reasons.push((reason_code(r), r.to_string())),
        }
        self.objects += out.objects.len();
        for o in out.objects.iter().filter(|o| !o.in_box) {
            let cause = o
                .failure
                .as_ref()
                .map_or("unknown", |f| f.label())
                .to_string();
            count(&mut self.causes, cause.clone());
            count(&mut self.by_object, (o.name.clone(), cause));
        }
        let mut names: Vec<String> = out
            .objects
            .iter()
            .filter(|o| o.in_box)
            .map(|o| o.name.clone())
            .collect();
        names.sort();
        self.in_box_by_order.push((out.order_id.clone(), names));
        let (in_box, below) = out.in_box_count();
        self.in_box += in_box;
        self.below_rim += below;
        self.fragile += out.fragile.len();
        let over = out.violations().len();
        for f in out.violations() {
            self.overloaded.push(format!(
                "{} {} {:.1}/{:.1} N",
                out.order_id, f.object, f.peak_load, f.limit
            ));
        }
        self.fragile_over += over;
        self.orders_over += (over > 0) as usize;
    }
}

/// How full an order's box is, as Zhao et al. (TOG 2023) count it: the volume of the objects in
/// the box over the box's inner volume up to the highest top of them (the rim at least), and that
/// top over the rim (m; `None`: the box is empty).
fn fullness(out: &EpisodeOutcome, catalog: &Catalog) -> (f64, Option<f64>) {
    let top = out
        .objects
        .iter()
        .filter(|o| o.in_box)
        .map(|o| o.above_rim)
        .reduce(f64::max);
    let b = &catalog.box_spec.inner;
    let height = b[2] + top.unwrap_or(0.0).max(0.0);
    (volume_in_box(out, catalog) / (b[0] * b[1] * height), top)
}

/// The bounding volumes (m^3) of an order's objects that ended in the box.
pub fn volume_in_box(out: &EpisodeOutcome, catalog: &Catalog) -> f64 {
    out.objects
        .iter()
        .filter(|o| o.in_box)
        .filter_map(|o| catalog.get(&o.name).map(|s| s.volume()))
        .sum()
}

/// The median of `v` (0 when empty).
pub fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

impl Stats {
    /// An order packed through the cell, as its messages tell it.
    pub fn add_cell(&mut self, out: &CellOutcome, items: &[String], catalog: &Catalog) {
        let in_box = out.in_box();
        self.orders += 1;
        self.objects += items.len();
        self.in_box += in_box.len();
        self.complete += (in_box.len() == items.len()) as usize;
        match out.end.state {
            packing_msgs::msg::OrderStatus::DONE => self.done += 1,
            _ => self
                .reasons
                .push((out.end.reason_code, out.end.reason.clone())),
        }
        for p in out.placements.iter().filter(|p| !p.in_box) {
            let cause = if p.note.is_empty() {
                "unknown"
            } else {
                p.note.as_str()
            };
            count(&mut self.causes, cause.to_string());
            count(&mut self.by_object, (p.object.clone(), cause.to_string()));
        }
        self.volume_in_box += in_box
            .iter()
            .filter_map(|n| catalog.get(n))
            .map(|s| s.volume())
            .sum::<f64>();
        self.fragile += items
            .iter()
            .filter(|n| catalog.get(n).is_some_and(|s| s.is_fragile()))
            .count();
        let over = out.overloads();
        for (object, peak, limit) in &over {
            self.overloaded.push(format!(
                "{} {object} {peak:.1}/{limit:.1} N",
                out.end.order_id
            ));
        }
        self.fragile_over += over.len();
        self.orders_over += (!over.is_empty()) as usize;
        self.in_box_by_order
            .push((out.end.order_id.clone(), in_box));
        self.placer_times.extend(out.placer);
    }
}

/// The placer node's answer times over a run through the cell: its answers, how many took over
/// 1 s or said DEADLINE, and the highest of each order's p50, p99 and slowest (ms).
pub fn place_object_times(times: &[PlacerTimes]) -> serde_json::Value {
    if times.is_empty() {
        return serde_json::Value::Null;
    }
    let most = |f: fn(&PlacerTimes) -> f64| times.iter().map(f).fold(0.0, f64::max);
    serde_json::json!({
        "orders": times.len(),
        "answers": times.iter().map(|t| t.answers).sum::<usize>(),
        "over_1s": times.iter().map(|t| t.over_1s).sum::<usize>(),
        "deadline": times.iter().map(|t| t.deadline).sum::<usize>(),
        "p50_ms_highest": most(|t| t.p50_ms),
        "p99_ms_highest": most(|t| t.p99_ms),
        "max_ms": most(|t| t.max_ms),
    })
}

impl Stats {
    /// The figures as `--json` prints them for one policy (shares of objects and of orders;
    /// through the cell, those its messages do not carry are null).
    pub fn json(&self) -> serde_json::Value {
        let objects = self.objects.max(1) as f64;
        let orders = self.orders.max(1) as f64;
        let known = |v: serde_json::Value| match self.through_cell {
            true => serde_json::Value::Null,
            false => v,
        };
        let map = |pairs: Vec<(String, serde_json::Value)>| {
            pairs.into_iter().collect::<serde_json::Map<_, _>>()
        };
        let causes = self
            .causes
            .iter()
            .map(|(k, n)| (k.clone(), serde_json::json!(n)));
        let in_box = self
            .in_box_by_order
            .iter()
            .map(|(k, v)| (k.clone(), serde_json::json!(v)));
        serde_json::json!({
            "objects": self.objects,
            "in_box": self.in_box as f64 / objects,
            "below_rim": known(serde_json::json!(self.below_rim as f64 / objects)),
            "completed": self.complete as f64 / orders,
            "done": self.done as f64 / orders,
            "utility": known(serde_json::json!(self.utility / orders)),
            "top_over_rim_median": known(serde_json::json!(median(&self.tops))),
            "fragile_over": self.fragile_over as f64 / self.fragile.max(1) as f64,
            "wall_s": self.wall_s,
            "not_in_box": map(causes.collect()),
            "releases": self.releases,
            "releases_overlapping": self.overlapping,
            "releases_overlapping_where_released": self.overlapping_at_release,
            "worst_start_penetration_m": self.worst_start.0,
            "place_object": place_object_times(&self.placer_times),
            "in_box_by_order": map(in_box.collect()),
        })
    }
}
