//! Broken scene files: seeded random mutations of every shipped scene
//! either load, and then build a world that steps and scans, or fail with
//! an error that names the file, a line and a column. Nothing panics.

use std::sync::Arc;

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use simx_scenes::{parse_scene, GridSpec, GroundTruth, BUILTIN_SCENES};
use simx_server::world::{World, HOKUYO_SIGNAL};

/// A uniform index below `n` (0 if `n` is 0).
fn below(r: &mut ChaCha8Rng, n: usize) -> usize {
    (r.next_u64() % n.max(1) as u64) as usize
}

/// One random edit of `text`: a character deleted or inserted, a number
/// replaced by an absurd one, a line deleted or doubled, or the text cut short.
fn mutate(text: &str, r: &mut ChaCha8Rng) -> String {
    if text.is_empty() {
        return String::new();
    }
    let mut chars: Vec<char> = text.chars().collect();
    match r.next_u64() % 6 {
        0 => {
            chars.remove(below(r, chars.len()));
        }
        1 => {
            let inserts = [
                '[', ']', '{', '}', '=', ',', '.', '"', '#', '\n', '-', '7', 'x',
            ];
            let c = inserts[below(r, inserts.len())];
            chars.insert(below(r, chars.len() + 1), c);
        }
        2 => {
            // A number literal: a run of digits (with its sign, point, exponent).
            let digits: Vec<usize> = (0..chars.len())
                .filter(|&i| chars[i].is_ascii_digit())
                .collect();
            if let Some(&at) = digits.get(below(r, digits.len())) {
                let num = |c: char| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e');
                let mut a = at;
                while a > 0 && num(chars[a - 1]) {
                    a -= 1;
                }
                let mut b = at;
                while b < chars.len() && num(chars[b]) {
                    b += 1;
                }
                let absurd = [
                    "nan",
                    "inf",
                    "-inf",
                    "1e308",
                    "-1e308",
                    "0",
                    "-0.0",
                    "1e-320",
                    "-5",
                    "0.0001",
                    "99999999999999999999",
                    "1e6",
                ];
                let with = absurd[below(r, absurd.len())];
                chars.splice(a..b, with.chars());
            }
        }
        3 | 4 => {
            let lines: Vec<&str> = text.lines().collect();
            let k = below(r, lines.len());
            let mut out: Vec<&str> = Vec::new();
            for (i, l) in lines.iter().enumerate() {
                if i != k || r.next_u64() % 2 == 0 {
                    out.push(l);
                }
                if i == k {
                    out.push(l);
                }
            }
            return out.join("\n");
        }
        _ => chars.truncate(below(r, chars.len())),
    }
    chars.into_iter().collect()
}

#[test]
fn mutated_scenes_load_and_run_or_fail_with_a_located_error() {
    let mut r = ChaCha8Rng::seed_from_u64(0xC0FF_EE00_1234_5678);
    let (mut loaded, mut refused) = (0, 0);
    for (name, text) in BUILTIN_SCENES {
        for _ in 0..400 {
            let mut bad = mutate(text, &mut r);
            if r.next_u64() % 3 == 0 {
                bad = mutate(&bad, &mut r);
            }
            match parse_scene(&bad, "mutated.toml") {
                Ok(scene) => {
                    loaded += 1;
                    let _ = GroundTruth::rasterise(&scene, GridSpec::thesis());
                    let mut world = World::new(Arc::new(scene), 1);
                    world.signals.set_int(HOKUYO_SIGNAL, 2);
                    for _ in 0..3 {
                        world.step();
                    }
                    assert_eq!(world.steps(), 3);
                }
                Err(e) => {
                    let (file, line, column, message) = e
                        .location()
                        .unwrap_or_else(|| panic!("{name}: an error without a place: {e}\n{bad}"));
                    refused += 1;
                    let lines = bad.lines().count().max(1);
                    assert_eq!(file, "mutated.toml");
                    assert!(
                        (1..=lines + 1).contains(&line) && column >= 1,
                        "{name}: {line}:{column} in {lines} lines: {message}"
                    );
                    assert!(!message.is_empty());
                }
            }
        }
    }
    // Both outcomes happen often, or the mutations test little.
    assert!(
        loaded > 400 && refused > 600,
        "{loaded} loaded, {refused} refused"
    );
}
