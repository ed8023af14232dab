//! Any bytes as an operator-store entry: the file (magic, versions, key, length, checksum) and
//! the payload alone (as if its checksum matched) must decode to checked operators or an
//! error, never panic or allocate without bound.
#![no_main]
use libfuzzer_sys::fuzz_target;
use spm::assembly::RunOperators;
use spm::store::{format, Key};

fuzz_target!(|data: &[u8]| {
    let key = Key([0; 32]);
    let _ = format::decode::<RunOperators>(data, &key, 1 << 28);
    if let Ok(ops) = format::decode_payload::<RunOperators>(data) {
        let _ = ops.verify(ops.particles);
    }
});
