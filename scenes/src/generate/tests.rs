use super::*;
use crate::raster::{GridSpec, GroundTruth};

const SEEDS: std::ops::Range<u64> = 1..31;

fn seeds() -> std::ops::Range<u64> {
    SEEDS
}

fn reachable(scene: &Scene) -> (GroundTruth, Vec<bool>) {
    let truth = GroundTruth::rasterise(scene, GridSpec::thesis());
    let start = scene.robots[0].start;
    let reach = truth.reachable_free([start.x, start.y]);
    (truth, reach)
}

#[test]
fn every_family_and_seed_loads_with_the_robot_in_free_space() {
    for family in FAMILIES {
        for seed in SEEDS {
            let scene = generate(family, seed).unwrap_or_else(|e| panic!("{family}:{seed}: {e}"));
            assert_eq!(scene.name, format!("gen:{family}:{seed}"));
            let (truth, reach) = reachable(&scene);
            let start = scene.robots[0].start;
            // Room for the footprint at the start, and plenty of space to explore.
            let radius = scene.robots[0].model.footprint_radius();
            assert!(
                truth.clearance([start.x, start.y]) >= radius,
                "{family}:{seed}: start too tight"
            );
            let cells = reach.iter().filter(|r| **r).count();
            assert!(
                cells > 3000,
                "{family}:{seed}: only {cells} reachable cells"
            );
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_text_and_another_seed_another() {
    for family in FAMILIES {
        assert_eq!(scene_text(family, 7), scene_text(family, 7));
        assert_ne!(scene_text(family, 7), scene_text(family, 8));
    }
}

#[test]
fn the_youbot_can_drive_to_most_of_the_free_space_it_can_see() {
    // What the laser can reveal (free cells connected to the start) should
    // mostly be drivable, by a disc of 0.4 m radius (wider than the youBot's
    // 0.35 m, so doors and gaps are 0.8 m or more, less the 0.1 m cells);
    // the sealed rooms are not connected at all.
    for family in FAMILIES {
        for seed in SEEDS {
            let scene = generate(family, seed).unwrap();
            let (truth, reach) = reachable(&scene);
            let start = scene.robots[0].start;
            let radius = 0.4;
            let drivable = truth.reachable_for_footprint([start.x, start.y], radius);
            let seen = reach.iter().filter(|r| **r).count() as f64;
            // A cell the footprint's centre can reach sees everything within
            // its radius: grow the drivable set by that much and compare.
            let near = grown(&truth, &drivable, radius + 0.15);
            let covered = reach.iter().zip(&near).filter(|(r, n)| **r && **n).count() as f64;
            assert!(
                covered / seen > 0.97,
                "{family}:{seed}: {:.3} of the free space is near drivable space",
                covered / seen
            );
        }
    }
}

fn grown(truth: &GroundTruth, cells: &[bool], radius: f64) -> Vec<bool> {
    let spec = truth.spec;
    let r = (radius * spec.resolution).ceil() as i64;
    let mut out = vec![false; cells.len()];
    for (i, _) in cells.iter().enumerate().filter(|(_, c)| **c) {
        let (c, row) = ((i % spec.cols) as i64, (i / spec.cols) as i64);
        for dr in -r..=r {
            for dc in -r..=r {
                let (x, y) = (c + dc, row + dr);
                if x >= 0
                    && y >= 0
                    && (x as usize) < spec.cols
                    && (y as usize) < spec.rows
                    && dc * dc + dr * dr <= r * r
                {
                    out[y as usize * spec.cols + x as usize] = true;
                }
            }
        }
    }
    out
}

#[test]
fn offices_sometimes_have_a_room_that_nothing_reaches() {
    let sealed = seeds()
        .filter(|s| scene_text(Family::Office, *s).contains("with no door"))
        .count();
    assert!(
        sealed > 0 && sealed < SEEDS.count(),
        "{sealed} sealed offices"
    );
    let seed = seeds()
        .find(|s| scene_text(Family::Office, *s).contains("with no door"))
        .unwrap();
    let scene = generate(Family::Office, seed).unwrap();
    let (truth, reach) = reachable(&scene);
    let free = truth.occupied.iter().filter(|o| !**o).count();
    let reached = reach.iter().filter(|r| **r).count();
    // The outside of the building is free too, so compare with a door-less room's size (≥ 2.4 m × 3 m).
    assert!(
        free - reached > 240 + 1000,
        "the sealed room should not be reachable"
    );
}

#[test]
fn names_parse_and_bad_ones_are_refused_by_name() {
    assert_eq!(parse_name("thesis_room").map(|r| r.is_ok()), None);
    assert_eq!(
        parse_name("gen:maze:3").unwrap().unwrap(),
        (Family::Maze, 3)
    );
    for bad in [
        "gen:",
        "gen:maze",
        "gen:maze:x",
        "gen:castle:1",
        "gen:maze:-1",
    ] {
        let err = parse_name(bad).unwrap().unwrap_err().to_string();
        assert!(err.contains("gen:office:SEED"), "{bad}: {err}");
    }
}
