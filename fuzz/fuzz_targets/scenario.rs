//! Fuzz the scenario parser and validator: any bytes must give Ok or a clear error,
//! and a valid scenario must build a world and survive a few steps.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skyform::scenario::Scenario;
use skyform::sim::{run, World};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(s) = Scenario::from_toml(text) {
        for v in &s.variants {
            if v.file.agent_offsets().len() <= 1000 {
                let mut w = World::new(v.file.world_setup());
                let _ = run(&mut w, v.file.steps().min(20), &mut []);
            }
        }
    }
});
