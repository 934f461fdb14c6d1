//! Path lookups on a tree shaped like simx's `multi_robot` scene.

use super::*;
use crate::tree::{ObjectNode, ObjectTree};

const PARTS: [&str; 4] = [
    "youBot_center",
    "rollingJoint_fl",
    "rollingJoint_rr",
    "fastHokuyo_sensor1",
];

/// Three robots `youBot`, `youBot#0`, `youBot#1` (handles 0, 10, 20) with
/// their parts (+1 …), then `Wall1` (30) and `map` (31).
fn scene() -> ObjectTree {
    let mut nodes = Vec::new();
    for (r, suffix) in ["", "#0", "#1"].iter().enumerate() {
        nodes.extend(ObjectNode::youbot(10 * r as i32, suffix, &PARTS));
    }
    nodes.push(ObjectNode::root(30, "Wall1"));
    nodes.push(ObjectNode::root(31, "map"));
    ObjectTree::new(nodes).unwrap()
}

fn get(t: &ObjectTree, path: &str) -> Option<i32> {
    t.resolve(path, -1, None).unwrap()
}

#[test]
fn absolute_paths_and_sibling_order() {
    let t = scene();
    assert_eq!(get(&t, "/youBot"), Some(0));
    assert_eq!(get(&t, "/youBot[0]"), Some(0));
    assert_eq!(get(&t, "/youBot[1]"), Some(10));
    assert_eq!(get(&t, "/youBot[2]"), Some(20));
    assert_eq!(get(&t, "/youBot[3]"), None);
    assert_eq!(get(&t, "/youBot/rollingJoint_fl"), Some(2));
    assert_eq!(get(&t, "/youBot[1]/rollingJoint_fl"), Some(12));
    assert_eq!(get(&t, "/youBot[2]/fastHokuyo_sensor1"), Some(24));
    assert_eq!(get(&t, "/Wall1"), Some(30));
    assert_eq!(get(&t, "/youBot/Wall1"), None);
}

#[test]
fn an_alias_is_found_anywhere_below() {
    let t = scene();
    assert_eq!(get(&t, "/rollingJoint_fl"), Some(2));
    assert_eq!(t.resolve("/rollingJoint_fl", 2, None), Ok(Some(22)));
    assert_eq!(t.resolve("/rollingJoint_fl", 3, None), Ok(None));
    assert_eq!(get(&t, "/rollingJoint_fl{1}"), Some(12));
    assert_eq!(get(&t, "/youBot{2}"), Some(20));
    assert_eq!(get(&t, "/youBot{1}/rollingJoint_rr"), Some(13));
}

#[test]
fn wildcards() {
    let t = scene();
    assert_eq!(get(&t, "/roll*"), Some(2));
    assert_eq!(get(&t, "/youBot[1]/*_rr"), Some(13));
    assert_eq!(get(&t, "/fastHokuyo_sensor?"), Some(4));
    assert_eq!(get(&t, "/W?ll*"), Some(30));
    assert_eq!(get(&t, "/*x"), None);
    assert!(wildcard_match(b"*a*b*c", b"xxaxxbxxc"));
    assert!(!wildcard_match(b"*a*b*c", b"xxaxxbxx"));
    assert!(wildcard_match(b"", b""));
    assert!(!wildcard_match(b"?", b""));
    assert!(wildcard_match(b"**", b""));
}

#[test]
fn relative_paths_need_a_proxy() {
    let t = scene();
    assert_eq!(t.resolve("./rollingJoint_fl", -1, Some(10)), Ok(Some(12)));
    assert_eq!(t.resolve(".", -1, Some(12)), Ok(Some(12)));
    assert_eq!(t.resolve("..", -1, Some(12)), Ok(Some(10)));
    assert_eq!(t.resolve(":", -1, Some(12)), Ok(Some(10)));
    assert_eq!(t.resolve(":/rollingJoint_rr", -1, Some(22)), Ok(Some(23)));
    assert_eq!(t.resolve("../rollingJoint_rr", -1, Some(12)), Ok(Some(13)));
    assert_eq!(
        t.resolve("::", -1, Some(12)),
        Ok(None),
        "no model above the robot"
    );
    // Without a proxy a remote client's "." is nothing and "./" starts at the roots.
    assert_eq!(get(&t, "."), None);
    assert_eq!(get(&t, "./youBot[2]"), Some(20));
}

#[test]
fn malformed_paths_find_nothing() {
    let t = scene();
    for p in [
        "",
        "youBot",
        "youBot#0",
        "/",
        "//youBot",
        "/.youBot",
        "/youBot[x]",
        "/youBot[1",
        "..x",
        "./",
    ] {
        assert_eq!(get(&t, p), None, "{p:?}");
    }
}

#[test]
fn hostile_paths_end_quickly() {
    let t = scene();
    let stars = "/*".repeat(200) + "/nothing";
    let started = std::time::Instant::now();
    assert!(matches!(
        t.resolve(&stars, -1, None),
        Ok(None) | Err(PathError::TooComplex)
    ));
    let pattern = "/".to_string() + &"*a".repeat(400);
    assert_eq!(t.resolve(&pattern, -1, None), Ok(None));
    assert!(started.elapsed().as_secs() < 2);
    assert_eq!(
        t.resolve(&"/x".repeat(600), -1, None),
        Err(PathError::TooLong)
    );
}

#[test]
fn a_deep_match_in_an_earlier_subtree_comes_first() {
    // As in CoppeliaSim: each root's subtree is searched in turn, after the root level.
    let t = ObjectTree::new([
        ObjectNode::root(0, "A"),
        ObjectNode::child(1, "B", 0),
        ObjectNode::child(2, "x", 1),
        ObjectNode::root(3, "D"),
        ObjectNode::child(4, "x#0", 3),
    ])
    .unwrap();
    assert_eq!(get(&t, "/x"), Some(2));
    assert_eq!(t.resolve("/x", 1, None), Ok(Some(4)));
}

#[test]
fn aliases_by_option() {
    let t = scene();
    assert_eq!(t.alias_of(12, -1), Some(Ok("rollingJoint_fl".into())));
    assert_eq!(
        t.alias_of(12, 0),
        Some(Ok("rollingJoint_fl".into())),
        "unique among its siblings"
    );
    assert_eq!(t.alias_of(10, 0), Some(Ok("youBot[1]".into())));
    assert_eq!(
        t.alias_of(12, 2),
        Some(Ok("/youBot[1]/rollingJoint_fl".into()))
    );
    assert_eq!(t.alias_of(30, 3), Some(Ok("Wall1".into())));
    assert_eq!(t.alias_of(12, 3), Some(Ok("rollingJoint_fl__12__".into())));
    assert_eq!(t.alias_of(30, 4), Some(Ok("Wall1__30__".into())));
    assert_eq!(t.alias_of(30, 1), Some(Err(())));
    assert_eq!(t.alias_of(99, -1), None);
}
