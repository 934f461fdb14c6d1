//! Planning times on a trs_house map at 10 cells/m (the fixture exported
//! from a `simx-explore --scene trs_house --frontier grid` run, unknown
//! cells counted as occupied, obstacles dilated by 2 cells): DXform and D*
//! from scratch, and D* replanning after a change of fewer than 5 % of the
//! cells. `planners/fixtures/time_toolbox.py` times the toolbox's Python
//! on the same grid and queries.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use serde_json::Value;
use simx_planners::{Cell, DistanceMap, Dstar, Grid, Metric};

const FIXTURE: &str = "explore_x_house_inflated.json";

/// The grid, its goal and one start, from the fixture.
fn house() -> (Grid, Cell, Cell) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(FIXTURE);
    let text = std::fs::read_to_string(&path).expect("trs_house fixture");
    let v: Value = serde_json::from_str(&text).expect("json");
    let cols = v["cols"].as_u64().expect("cols") as usize;
    let rows = v["rows"].as_u64().expect("rows") as usize;
    let occupied = v["grid"]
        .as_array()
        .expect("grid")
        .iter()
        .flat_map(|r| {
            r.as_str()
                .expect("row")
                .bytes()
                .map(|b| b == b'#')
                .collect::<Vec<_>>()
        })
        .collect();
    let grid = Grid::new(cols, rows, occupied, [0.0, 0.0], 10.0).expect("grid");
    let cell = |p: &Value| {
        (
            p[0].as_u64().unwrap() as usize,
            p[1].as_u64().unwrap() as usize,
        )
    };
    let goal = cell(&v["dstar"]["goal"]);
    let start = v["dstar"]["queries"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|q| q["cost"].is_number())
        .map(|q| cell(&q["start"]))
        .max_by_key(|s| s.0.abs_diff(goal.0) + s.1.abs_diff(goal.1))
        .expect("a reachable start");
    (grid, goal, start)
}

/// A scan's worth of change: the free cells of a square around the middle
/// of the current path become obstacles (under 5 % of the grid).
fn scan_change(grid: &Grid, path: &[Cell], side: usize) -> Vec<(Cell, f64)> {
    let (cx, cy) = path[path.len() / 2];
    let half = side / 2;
    let mut out = Vec::new();
    for y in cy.saturating_sub(half)..(cy + half + 1).min(grid.rows()) {
        for x in cx.saturating_sub(half)..(cx + half + 1).min(grid.cols()) {
            if !grid.occupied()[grid.index((x, y))] && (x, y) != path[0] {
                out.push(((x, y), f64::INFINITY));
            }
        }
    }
    assert!(out.len() * 20 < grid.len(), "{} cells changed", out.len());
    out
}

/// How much of the grid a change reaches: the states a replan expands, and
/// the cells whose cost to the goal it changes, against a plan from scratch.
fn report_change(planned: &Dstar, change: &[(Cell, f64)], start: Cell) {
    let mut replanned = planned.clone();
    replanned.modify_costs(change).unwrap();
    let expanded = replanned.replan();
    let (cols, rows) = planned.size();
    let cells = (0..rows).flat_map(|r| (0..cols).map(move |c| (c, r)));
    let moved = cells
        .filter(|&cell| {
            let (a, b) = (planned.cost_to_goal(cell), replanned.cost_to_goal(cell));
            a != b && (a - b).abs() > 1e-9
        })
        .count();
    eprintln!(
        "replan: {} cells changed, {expanded} states expanded (from scratch {}), \
         cost to goal changed on {moved} of {} cells ({:.1} %); start's {:.2} -> {:.2}",
        change.len(),
        planned.expanded(),
        cols * rows,
        100.0 * moved as f64 / (cols * rows) as f64,
        planned.cost_to_goal(start),
        replanned.cost_to_goal(start),
    );
}

fn benches(c: &mut Criterion) {
    let (grid, goal, start) = house();
    c.bench_function("dxform plan+path trs_house", |b| {
        b.iter(|| {
            let map = DistanceMap::new(&grid, goal, Metric::Euclidean).unwrap();
            map.path_from(start).unwrap()
        })
    });
    c.bench_function("dstar plan+path trs_house", |b| {
        b.iter(|| {
            let mut d = Dstar::new(&grid);
            d.plan(goal).unwrap();
            d.path_from(start).unwrap()
        })
    });
    let mut planned = Dstar::new(&grid);
    planned.plan(goal).unwrap();
    let path = planned.path_from(start).unwrap();
    let change = scan_change(&grid, &path, 9);
    report_change(&planned, &change, start);
    c.bench_function("dstar replan (to empty list) after a scan trs_house", |b| {
        b.iter_batched(
            || planned.clone(),
            |mut d| {
                d.modify_costs(&change).unwrap();
                d.replan();
                d.path_from(start).unwrap()
            },
            BatchSize::LargeInput,
        )
    });
    c.bench_function("dstar replan_for start after a scan trs_house", |b| {
        b.iter_batched(
            || planned.clone(),
            |mut d| {
                d.modify_costs(&change).unwrap();
                d.replan_for(start).unwrap();
                d.path_from(start).unwrap()
            },
            BatchSize::LargeInput,
        )
    });
}

criterion_group!(planner_benches, benches);
criterion_main!(planner_benches);
