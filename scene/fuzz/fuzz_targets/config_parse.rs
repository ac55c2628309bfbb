//! Any bytes as a config: parsing and planning return a value or an error naming what is
//! wrong; they never panic, hang or allocate without bound.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(config) = slurry_scene::config::Config::parse(text, &[]) {
            let _ = slurry_scene::plan::Plan::new(&config);
        }
    }
});
