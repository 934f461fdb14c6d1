//! The planners against roboticstoolbox-python 1.5.0's own outputs, stored
//! as fixtures by `planners/fixtures/make_fixtures.py` (its header says how
//! to regenerate them and describes the format).

use std::path::PathBuf;

use serde::Deserialize;
use serde_json::Value;
use simx_planners::{path_length, Cell, DistanceMap, Dstar, Grid, Metric, PlanError};

#[derive(Deserialize)]
struct Fixture {
    name: String,
    cols: usize,
    rows: usize,
    grid: Vec<String>,
    dxform: Vec<DxCase>,
    dstar: DstarCase,
    bug2: Vec<Value>,
}

#[derive(Deserialize)]
struct DxCase {
    metric: String,
    goal: [usize; 2],
    distances: Vec<Value>,
    queries: Vec<Value>,
}

#[derive(Deserialize)]
struct DstarCase {
    goal: [usize; 2],
    queries: Vec<Value>,
    replan: Option<Replan>,
}

#[derive(Deserialize)]
struct Replan {
    changed: Vec<(usize, usize, Value)>,
    start: [usize; 2],
    cost_after: Value,
    path_cost: Value,
}

fn fixtures() -> Vec<Fixture> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("fixture directory")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).expect("fixture");
            serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        })
        .collect()
}

fn grid(f: &Fixture) -> Grid {
    assert_eq!(f.grid.len(), f.rows, "{}", f.name);
    let occupied = f
        .grid
        .iter()
        .flat_map(|row| row.bytes().map(|b| b == b'#'))
        .collect();
    Grid::from_cells(f.cols, f.rows, occupied).expect("grid")
}

/// A fixture number: a float, null for NaN, "inf" for ∞.
fn number(v: &Value) -> f64 {
    match v {
        Value::Null => f64::NAN,
        Value::String(s) if s == "inf" => f64::INFINITY,
        Value::Number(n) => n.as_f64().expect("f64"),
        other => panic!("not a fixture number: {other}"),
    }
}

fn cell(v: &Value) -> Cell {
    (
        v[0].as_u64().expect("x") as usize,
        v[1].as_u64().expect("y") as usize,
    )
}

fn cells(v: &Value) -> Vec<Cell> {
    v.as_array().expect("path").iter().map(cell).collect()
}

#[test]
fn there_are_at_least_twenty_grids() {
    assert!(
        fixtures().len() >= 20,
        "only {} fixture grids",
        fixtures().len()
    );
}

#[test]
fn dxform_distance_maps_and_paths_equal_the_toolbox() {
    let mut maps = 0;
    for f in fixtures() {
        let g = grid(&f);
        for case in &f.dxform {
            let metric = match case.metric.as_str() {
                "euclidean" => Metric::Euclidean,
                "cityblock" => Metric::Cityblock,
                m => panic!("metric {m}"),
            };
            let map = DistanceMap::new(&g, (case.goal[0], case.goal[1]), metric).expect("plan");
            assert_eq!(map.values().len(), case.distances.len());
            for (i, (got, want)) in map.values().iter().zip(&case.distances).enumerate() {
                let want = number(want);
                assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "{} {}: cell {:?} is {got}, the toolbox has {want}",
                    f.name,
                    case.metric,
                    g.cell(i)
                );
            }
            for q in &case.queries {
                let start = cell(&q["start"]);
                let got = map.path_from(start);
                if q.get("error").is_some() {
                    assert!(got.is_err(), "{}: {start:?} should have no path", f.name);
                    continue;
                }
                let got = got.unwrap_or_else(|e| panic!("{} {start:?}: {e}", f.name));
                assert_eq!(
                    got,
                    cells(&q["path"]),
                    "{} {} from {start:?}",
                    f.name,
                    case.metric
                );
                let want = q["length"].as_f64().expect("length");
                assert!((path_length(&got) - want).abs() <= 1e-9, "{}", f.name);
            }
            maps += 1;
        }
    }
    assert!(maps >= 40);
}

#[test]
fn dstar_costs_equal_the_toolbox() {
    for f in fixtures() {
        let g = grid(&f);
        let goal = (f.dstar.goal[0], f.dstar.goal[1]);
        let mut d = Dstar::new(&g);
        d.plan(goal).expect("plan");
        for q in &f.dstar.queries {
            let start = cell(&q["start"]);
            let want = number(&q["cost"]);
            let got = d.cost_to_goal(start);
            if want.is_infinite() {
                assert!(got.is_infinite(), "{} {start:?}", f.name);
                assert_eq!(d.path_from(start), Err(PlanError::NoPath));
                continue;
            }
            assert!(
                (got - want).abs() <= 1e-9,
                "{} {start:?}: {got} vs {want}",
                f.name
            );
            let path = d.path_from(start).expect("path");
            assert!((path_length(&path) - want).abs() <= 1e-9, "{}", f.name);
            assert!(path.iter().all(|c| !g.occupied()[g.index(*c)]));
        }
    }
}

#[test]
fn dstar_replanning_costs_equal_the_toolbox() {
    let mut checked = 0;
    for f in fixtures() {
        let Some(r) = &f.dstar.replan else { continue };
        let g = grid(&f);
        let mut d = Dstar::new(&g);
        d.plan((f.dstar.goal[0], f.dstar.goal[1])).expect("plan");
        let changes: Vec<(Cell, f64)> = r
            .changed
            .iter()
            .map(|(x, y, c)| ((*x, *y), number(c)))
            .collect();
        d.modify_costs(&changes).expect("modify");
        let start = (r.start[0], r.start[1]);
        // Stentz's stopping rule (the toolbox's query), then the rest (Dstar.m's plan()).
        d.replan_for(start).expect("replan");
        let early = d.cost_to_goal(start);
        d.replan();
        let full = d.cost_to_goal(start);
        let want = number(&r.path_cost);
        if want.is_infinite() {
            // The change cut the start off the goal: the toolbox's h is ∞ too.
            assert!(number(&r.cost_after).is_infinite());
            assert!(
                early.is_infinite() && full.is_infinite(),
                "{}: {early} {full}",
                f.name
            );
            assert_eq!(d.path_from(start), Err(PlanError::NoPath), "{}", f.name);
            checked += 1;
            continue;
        }
        assert!((number(&r.cost_after) - want).abs() <= 1e-9);
        for got in [early, full] {
            assert!((got - want).abs() <= 1e-9, "{}: {got} vs {want}", f.name);
        }
        let path = d.path_from(start).expect("path");
        let changed: std::collections::BTreeSet<Cell> = changes
            .iter()
            .filter(|c| c.1.is_infinite())
            .map(|c| c.0)
            .collect();
        assert!(path.iter().all(|c| !changed.contains(c)), "{}", f.name);
        assert!((path_length(&path) - want).abs() <= 1e-9, "{}", f.name);
        checked += 1;
    }
    assert!(checked >= 15, "{checked}");
}

#[test]
fn bug2_follows_the_toolbox_route() {
    let (mut routes, mut trapped) = (0, 0);
    for f in fixtures() {
        let g = grid(&f);
        for case in &f.bug2 {
            let (start, goal) = (cell(&case["start"]), cell(&case["goal"]));
            // The fixture script stops the toolbox after 20 000 steps.
            let got = simx_planners::bug2(&g, start, goal, 20_000);
            if let Some(e) = case.get("error") {
                assert!(got.is_err(), "{} {start:?}: the toolbox says {e}", f.name);
                trapped += 1;
                continue;
            }
            let got = got.unwrap_or_else(|e| panic!("{} {start:?}: {e}", f.name));
            assert_eq!(got, cells(&case["path"]), "{} from {start:?}", f.name);
            routes += 1;
        }
    }
    assert!(routes >= 20, "{routes} routes, {trapped} trapped");
}
