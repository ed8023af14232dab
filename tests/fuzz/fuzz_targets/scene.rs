//! Any text as a scene file: parsing, `spm check`'s collection of every problem, validation
//! and the print → parse round trip must return (an error or a scene), never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use spm::scene::SceneSpec;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = SceneSpec::parse(text);
    let (spec, _problems) = SceneSpec::check_text(text, &[]);
    if let Some(spec) = spec {
        if spec.validate().is_ok() {
            // Nothing is allocated by the estimate, whatever lattice.n says.
            let _ = spm::assembly::memory_estimate(&spec);
            let again = SceneSpec::parse(&spec.to_toml()).expect("a valid scene prints parseable");
            assert_eq!(again, spec, "print -> parse changed the scene");
        }
    }
});
