//! Fuzz the UFF58 reader: any bytes must give `Ok` or an error, never a panic, and whatever
//! parses must write and parse again.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slipsim::io::uff58::{self, Encoding};

fuzz_target!(|data: &[u8]| {
    if let Ok(records) = uff58::parse(data) {
        for enc in [Encoding::Ascii, Encoding::Binary] {
            // Writing may refuse (e.g. an over-long label read from a wide line); if it
            // writes, the result must parse.
            if let Ok(bytes) = uff58::to_bytes(&records, enc) {
                let back = uff58::parse(&bytes).expect("slipsim's own output parses");
                assert_eq!(back.len(), records.len());
            }
        }
    }
});
