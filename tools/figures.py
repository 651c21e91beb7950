#!/usr/bin/env python3
"""Figures written by the benchmarks that measure them.

`figures/` holds one JSON file per benchmark run: the benchmark's own `--json` output, as it
printed it. This script renders each table of figures from those files into the READMEs, between
markers:

    <!-- figures:NAME -->
    (the table, written by this script)
    <!-- /figures:NAME -->

    tools/figures.py            render every table into its README
    tools/figures.py --check    exit 1, naming the file, when a README's table is not what its
                                JSON renders (tests/run.sh runs this)
    tools/figures.py --commands the command that makes each JSON file, to measure anew

To measure a figure again: run the command `--commands` prints for its file (from the
repository's root, release build), then `tools/figures.py`, and commit the JSON with the README.
Python 3 standard library only.
"""

import json
import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIGURES = ROOT / "figures"
SKIP_DIRS = {"target", "vendor", "node_modules"}
# A marker is a line of its own (one quoted in a sentence is not).
MARKER = re.compile(r"^<!-- figures:([A-Za-z0-9_]+) -->\n(.*?)^<!-- /figures:\1 -->$", re.S | re.M)
OPEN = re.compile(r"^<!-- (/?)figures:([A-Za-z0-9_]+) -->$", re.M)

ARM_BENCH_DEV = "target/release/arm_bench --skip-speed --orders 0 --scenes 50 --why --json"
EVAL = "target/release/packing eval"

# Each JSON file in figures/ and the command that printed it (from the repository's root).
RUNS = {
    "eval_no_layout": f"{EVAL} --no-layout --json",
    "eval_layout": f"{EVAL} --json",
    "eval_frontier": f"{EVAL} --frontier --no-layout --json",
    "eval_unseen": f"{EVAL} --unseen --json",
    "arm_bench_dev_random": f"{ARM_BENCH_DEV} --policy random",
    "arm_bench_dev_heuristic": f"{ARM_BENCH_DEV} --policy heuristic",
    "arm_bench_dev_beam3": f"{ARM_BENCH_DEV} --policy beam3",
    "arm_bench_dev_planner": f"{ARM_BENCH_DEV} --policy planner",
    "arm_bench_dev_planner_layout": f"{ARM_BENCH_DEV} --policy planner --layout",
    "arm_bench_dev_planner_drops10": f"{ARM_BENCH_DEV} --policy planner --drops 10",
    "arm_bench_dev_people_order": f"{ARM_BENCH_DEV} --policy people_order",
    "arm_bench_dev_people": f"{ARM_BENCH_DEV} --policy people",
    "arm_bench_dev_cell": f"{ARM_BENCH_DEV} --cell --policy planner",
    "arm_bench_dev_executor": f"{ARM_BENCH_DEV} --policy executor",
}


class FigureError(Exception):
    """A figure that cannot be rendered: names the file and what is wrong."""


def load(run):
    path = FIGURES / f"{run}.json"
    try:
        return json.loads(path.read_text())
    except OSError as e:
        raise FigureError(f"{path.relative_to(ROOT)}: cannot read it ({e.strerror})")
    except json.JSONDecodeError as e:
        raise FigureError(f"{path.relative_to(ROOT)}: not JSON ({e})")


def field(data, run, *keys):
    """data[keys[0]][keys[1]]..., or an error naming the run's file and the missing key."""
    for key in keys:
        if not isinstance(data, dict) or key not in data:
            raise FigureError(f"figures/{run}.json: no {'.'.join(keys)}")
        data = data[key]
    return data


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def source(runs, note=""):
    """The line under a table: where its figures are and the commands that made them."""
    made = "; ".join(f"`figures/{r}.json`: `{RUNS[r]}`" for r in runs)
    return f"Written by `tools/figures.py` from {made}.{' ' + note if note else ''}"


def pm(pair, digits=3):
    return f"{pair[0]:.{digits}f} +- {pair[1]:.{digits}f}"


def percent(share, whole=False):
    """A share as a percentage with one decimal; `whole` drops a `.0` (shares of 50 orders);
    `-` for a figure the run could not know (null)."""
    if share is None:
        return "-"
    text = f"{100 * share:.1f}"
    if whole and text.endswith(".0"):
        text = text[:-2]
    return text + "%"


# Sequence learning: `packing eval` (crates/sequence_research).

EVAL_ROWS = [
    ("random", "random"),
    ("frequency", "frequency"),
    ("greedy", "greedy (chain)"),
    ("beamN", "Beam-N (paper)"),
    ("beam3", "Beam-3 (paper)"),
    ("choice", "choice"),
    ("choice_sample", "choice_sample"),
    ("choice_mean", "choice_mean"),
    ("choice_medoid", "**choice_medoid** (planner default)"),
    ("choice_consensus", "choice_consensus"),
]
EVAL_COLUMNS = ["tau", "first", "top1", "top3", "loglik", "c2st"]


def eval_table(run, methods):
    data = load(run)
    rows = []
    for key, label in EVAL_ROWS:
        if key not in methods:
            continue
        m = field(data, run, "methods", key)
        cells = [label]
        for col in EVAL_COLUMNS:
            value = field(data, run, "methods", key, col)
            cell = "-" if value is None else pm(value)
            if col == "c2st" and "c2st_seeds" in m:
                cell += f" ({m['c2st_seeds']} seeds)"
            cells.append(cell)
        rows.append(cells)
    header = ["method", "tau", "first", "top-1", "top-3", "log-lik / step", "c2st (0.5 = human)"]
    folds = field(data, run, "folds")
    note = f"{folds} folds by participant."
    return table(header, rows) + "\n\n" + source([run], note)


def eval_no_layout():
    return eval_table("eval_no_layout", [k for k, _ in EVAL_ROWS])


def eval_layout():
    # The chain methods and `frequency` read no layout: their rows are the table above's.
    return eval_table("eval_layout", [k for k, _ in EVAL_ROWS if k.startswith("choice")])


def eval_frontier():
    run = "eval_frontier"
    rows = []
    for p in field(load(run), run, "frontier"):
        label = p["method"]
        if label == "choice_medoid" and p["temperature"] == 1 and p["draws"] == 16:
            label = "**choice_medoid** (planner default)"
        rows.append([label, f"{p['temperature']:g}", str(p["draws"]),
                     pm(p["tau"]), pm(p["c2st"])])
    header = ["drawn plan", "temperature", "draws", "tau (over folds)", "c2st (over seeds)"]
    return table(header, rows) + "\n\n" + source([run])


def eval_unseen():
    run = "eval_unseen"
    data = load(run)
    labels = [
        ("known", "`known` (trained normally)"),
        ("attributes", "`attributes` (unseen, planned from its catalog entry)"),
        ("appended", "`appended` (unseen, appended last)"),
    ]
    rows = []
    for key, label in labels:
        f = lambda k: field(data, run, key, k)  # noqa: E731
        rows.append([label, f"{f('tau'):.3f}", f"{f('top1'):.3f}", f"{f('position_error'):.3f}"])

    def recovered(key, lower_better=False):
        known, attr, app = (field(data, run, r, key) for r in ("known", "attributes", "appended"))
        share = (app - attr) / (app - known) if lower_better else (attr - app) / (known - app)
        return f"{100 * share:.0f}%"

    objects = field(data, run, "objects")
    text = (f"Over {objects} objects, the attributes recover {recovered('tau')} of the gap from "
            f"`appended` to `known` in tau, {recovered('top1')} in top-1 and "
            f"{recovered('position_error', True)} in X's position error.")
    header = ["X is", "tau", "top-1", "position error of X"]
    return table(header, rows) + "\n\n" + text + "\n\n" + source([run])


# Packing BoxED scenes: `arm_bench` (tools/arm_bench).

DEV_ROWS = [
    ("arm_bench_dev_random", "random", "random (`--policy random`)"),
    ("arm_bench_dev_heuristic", "heuristic",
     "heuristic, large first, fragile last (`--policy heuristic`)"),
    ("arm_bench_dev_beam3", "beam3", "the paper's Beam-3, careful (`--policy beam3`)"),
    ("arm_bench_dev_planner", "planner",
     "**planner**: `choice_medoid`, careful, the planner node's default (`--policy planner`)"),
    ("arm_bench_dev_planner_layout", "planner",
     "planner told where the objects lie, arm_sim's `send_layout:=true` "
     "(`--policy planner --layout`)"),
    ("arm_bench_dev_planner_drops10", "planner",
     "planner with at most 10 drop tests a placement, not 20 (`--policy planner --drops 10`)"),
    ("arm_bench_dev_people_order", "people_order",
     "people's own order, packed by our placer (`--policy people_order`)"),
    ("arm_bench_dev_people", "people",
     "people's own placements replayed, no arm (`--policy people`)"),
    ("arm_bench_dev_cell", "planner",
     "**planner through the cell**: intake, planner, placer and arm_sim as `cell.sh` starts "
     "them, over DDS (`--cell --policy planner`)"),
    ("arm_bench_dev_executor", "executor",
     "planner's order packed by the `executor`'s library through the simulated hardware's "
     "controllers, seeing only joints and frames (`--policy executor`)"),
]


def not_in_box(causes):
    """The count and its causes; through the cell the causes are the placements' notes
    (`frame F: note`), counted by note."""
    if not causes:
        return "0"
    merged = {}
    for cause, n in causes.items():
        cause = re.sub(r"^frame \S+: ", "", cause)
        cause = re.sub(r"its top ended [0-9.]+ cm above the rim \(more than [0-9.]+ cm\)",
                       "its top ended over the limit", cause)
        merged[cause] = merged.get(cause, 0) + n
    causes = merged
    parts = sorted(causes.items(), key=lambda kv: (-kv[1], kv[0]))
    return f"{sum(causes.values())}: " + ", ".join(f"{k} {n}" for k, n in parts)


def arm_bench_dev():
    rows = []
    scenes = set()
    for run, policy, label in DEV_ROWS:
        data = load(run)
        scenes.add(field(data, run, "scenes"))
        p = lambda k: field(data, run, "policies", policy, k)  # noqa: E731
        rows.append([
            label,
            percent(p("in_box")),
            percent(p("below_rim")),
            percent(p("utility")),
            "-" if p("top_over_rim_median") is None else f"{100 * p('top_over_rim_median'):+.1f} cm",
            percent(p("completed"), whole=True),
            percent(p("fragile_over")),
            not_in_box(p("not_in_box")),
            f"{p('wall_s'):.0f}",
        ])
    if len(scenes) != 1:
        raise FigureError(f"the arm_bench_dev runs packed different numbers of scenes: {scenes}")
    header = ["order policy", "in box", "below rim", "utility", "top", "completed",
              "fragile over", "not in the box, why (`--why`)", "wall s"]
    text = ("Written by `tools/figures.py` from `figures/arm_bench_dev_*.json`, each row one run "
            f"of `{ARM_BENCH_DEV}` with the flags it names. Through the cell, heights over the "
            "rim are not in the messages (-) and fragile over counts the loads the placements "
            "carry; it packs two cells at once. Wall s with the other core busy (other builds), "
            "so an upper bound.")
    for run, _, _ in DEV_ROWS:
        if not RUNS[run].startswith(ARM_BENCH_DEV):
            raise FigureError(f"tools/figures.py: RUNS[{run!r}] is not an {ARM_BENCH_DEV} run")
    return table(header, rows) + "\n\n" + text


def arm_bench_cell_place_object():
    run = "arm_bench_dev_cell"
    times = lambda k: field(load(run), run, "policies", "planner", "place_object", k)  # noqa: E731
    answers, over = times("answers"), times("over_1s")
    met = "met" if over <= 0.01 * answers else "not met"
    row = ["the placer node answering arm_sim, the 50 development scenes with hulls "
           "(`--cell --policy planner`)", str(times("orders")), str(answers),
           f"{over} ({100 * over / answers:.2f}%)", str(times("deadline")),
           f"{times('p50_ms_highest'):.0f} / {times('p99_ms_highest'):.0f} ms",
           f"{times('max_ms') / 1000:.2f} s", f"p99 <= 1 s: {met} (1% or fewer over 1 s)"]
    header = ["`/place_object` as the cell calls it", "orders", "answers", "over 1 s",
              "`DEADLINE`", "the highest p50 / p99 of an order", "slowest", "target"]
    note = ("The placer's own count (a request sent again while it is computed is one more "
            "answer); two cells at once on the 2 cores, other builds beside them.")
    return table(header, [row]) + "\n\n" + source([run], note)


# Each table: the runs (files in figures/) it reads, and what renders it.
TABLES = {
    "eval_no_layout": (["eval_no_layout"], eval_no_layout),
    "eval_layout": (["eval_layout"], eval_layout),
    "eval_frontier": (["eval_frontier"], eval_frontier),
    "eval_unseen": (["eval_unseen"], eval_unseen),
    "arm_bench_dev": ([r for r, _, _ in DEV_ROWS], arm_bench_dev),
    "arm_bench_cell_place_object": (["arm_bench_dev_cell"], arm_bench_cell_place_object),
}


def readmes():
    for top, dirs, files in os.walk(ROOT):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS and not d.startswith("."))
        if "README.md" in files:
            yield Path(top) / "README.md"


def render(text, path):
    """The README with every figures block rendered, the names of its blocks, and of those that
    changed."""
    names, changed = [], []
    opened = None
    for m in OPEN.finditer(text):
        closing, name = m.group(1) == "/", m.group(2)
        if not closing and opened:
            raise FigureError(f"{path}: figures:{name} opens inside figures:{opened}")
        if closing and opened != name:
            raise FigureError(f"{path}: /figures:{name} closes what is not open")
        opened = None if closing else name
    if opened:
        raise FigureError(f"{path}: figures:{opened} is not closed (<!-- /figures:{opened} -->)")

    def block(m):
        name = m.group(1)
        if name not in TABLES:
            raise FigureError(f"{path}: figures:{name} is no table of tools/figures.py "
                              f"({', '.join(TABLES)})")
        names.append(name)
        rendered = TABLES[name][1]() + "\n"
        if m.group(2) != rendered:
            changed.append(name)
        return f"<!-- figures:{name} -->\n{rendered}<!-- /figures:{name} -->"

    return MARKER.sub(block, text), names, changed


def main(argv):
    check = "--check" in argv
    if "--commands" in argv:
        for run, command in RUNS.items():
            print(f"{command} > figures/{run}.json")
        return 0
    unknown = [a for a in argv if a not in ("--check", "--commands")]
    if unknown:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    stale, placed = [], {}
    try:
        for path in readmes():
            rel = path.relative_to(ROOT)
            text = path.read_text()
            new, names, changed = render(text, rel)
            for name in names:
                if name in placed:
                    raise FigureError(f"{rel}: figures:{name} is also in {placed[name]}: "
                                      "a figure has one place")
                placed[name] = rel
            if new != text:
                stale.append((path, rel, new, changed))
        missing = [n for n in TABLES if n not in placed]
        if missing:
            raise FigureError(f"no README has the figures of {', '.join(missing)} "
                              "(<!-- figures:NAME --> ... <!-- /figures:NAME -->)")
        read = {r for runs, _ in TABLES.values() for r in runs}
        unused = sorted(p.stem for p in FIGURES.glob("*.json") if p.stem not in read)
        if unused:
            raise FigureError(f"figures/{unused[0]}.json: no table reads it (tools/figures.py TABLES)")
        without = sorted(r for r in read if r not in RUNS)
        if without:
            raise FigureError(f"figures/{without[0]}.json: no command in tools/figures.py RUNS")
    except FigureError as e:
        print(f"figures: {e}", file=sys.stderr)
        return 1
    for path, rel, new, changed in stale:
        if check:
            for name in changed:
                files = ", ".join(f"figures/{r}.json" for r in TABLES[name][0])
                print(f"figures: {rel}: the table figures:{name} is not what {files} renders "
                      "(run tools/figures.py, then review and commit)", file=sys.stderr)
        else:
            path.write_text(new)
            print(f"figures: rendered into {rel}")
    return 1 if check and stale else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
