//! Any text as a scene file: either a located error, or a scene that the
//! rasteriser takes and a world builds from and steps with both lasers on.
#![no_main]

use std::sync::Arc;

use libfuzzer_sys::fuzz_target;
use simx_scenes::{parse_scene, GridSpec, GroundTruth};
use simx_server::world::{World, HOKUYO_SIGNAL};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse_scene(text, "fuzz.toml") {
        Ok(scene) => {
            let _ = GroundTruth::rasterise(&scene, GridSpec::thesis());
            let mut world = World::new(Arc::new(scene), 1);
            world.signals.set_int(HOKUYO_SIGNAL, 2);
            for _ in 0..2 {
                world.step();
            }
            assert_eq!(world.steps(), 2);
        }
        Err(e) => {
            let (file, line, column, message) = e
                .location()
                .unwrap_or_else(|| panic!("an error without a place: {e}"));
            assert_eq!(file, "fuzz.toml");
            assert!(line >= 1 && column >= 1 && !message.is_empty(), "{e}");
        }
    }
});
