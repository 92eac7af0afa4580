//! Arbitrary bytes as a bincode result file, decoded the way `ddgame show` decodes it (magic,
//! kind tag, payload with the 2^30-byte limit: `ddgame_cli::output`), and the payload also
//! decoded as each public result type of the library crates. Every value decoded must encode
//! again, decode from that encoding, and give the same bytes and the same JSON.
#![no_main]

use ddgame_cli::output as show;
use ddgame_engine::{CheckDoc, ReportDoc, SolveDoc, SweepDoc};
use libfuzzer_sys::fuzz_target;
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Decodes `payload` as a `T`; on success checks the round trip and returns the JSON `show`
/// would print.
fn decode<T: DeserializeOwned + Serialize>(kind: &str, payload: &[u8]) -> Option<String> {
    let value: T = match show::from_bincode(payload) {
        Ok(v) => v,
        Err(e) => {
            ddgame_fuzz::note!("{kind} ({}): {}", std::any::type_name::<T>(), e.message);
            return None;
        }
    };
    ddgame_fuzz::note!("{kind} ({}): Ok", std::any::type_name::<T>());
    let json = serde_json::to_value(&value).ok()?;
    let printed = serde_json::to_string_pretty(&json).unwrap_or_default();

    // Round trip through a whole result file.
    let file = show::to_bincode(kind, &value).expect("a decoded value encodes");
    let (kind_again, payload_again) = show::bincode_kind(&file).expect("its header decodes");
    assert_eq!(kind_again, kind);
    let again: T = show::from_bincode(payload_again).expect("its payload decodes");
    let file_again = show::to_bincode(kind, &again).expect("the value decoded again encodes");
    assert!(file == file_again, "re-encoding changed the bytes");
    // JSON compares NaN (written as null) equal to itself, unlike the types' PartialEq.
    assert_eq!(
        serde_json::to_value(&again).ok().as_ref(),
        Some(&json),
        "the round trip changed the value"
    );
    Some(printed)
}

/// `commands::decode_any`, the dispatch of `ddgame show`.
fn decode_any(kind: &str, payload: &[u8]) -> Option<String> {
    match kind {
        "check" => decode::<CheckDoc>(kind, payload),
        "solve" => decode::<SolveDoc>(kind, payload),
        "known" => decode::<ddgame_oracle::KnownFinite>(kind, payload),
        "known-infinite" => decode::<ddgame_oracle::KnownInfinite>(kind, payload),
        "sweep" => decode::<SweepDoc>(kind, payload),
        "play" => decode::<ddgame_horizon::Play>(kind, payload),
        "report" => decode::<ReportDoc>(kind, payload),
        _ => None,
    }
}

/// Every public serde result type of the library crates.
fn decode_library(payload: &[u8]) {
    decode::<ddgame_backward::Equilibrium>("equilibrium", payload);
    decode::<ddgame_horizon::Sweep>("sweep", payload);
    decode::<ddgame_horizon::Play>("play", payload);
    decode::<ddgame_oracle::KnownFinite>("known", payload);
    decode::<ddgame_oracle::KnownInfinite>("known-infinite", payload);
    decode::<ddgame_hankel::RankReport>("rank", payload);
}

fuzz_target!(|bytes: &[u8]| {
    match show::bincode_kind(bytes) {
        Ok((kind, payload)) => {
            decode_any(&kind, payload);
            decode_library(payload);
        }
        Err(_) => decode_library(bytes.strip_prefix(show::MAGIC.as_slice()).unwrap_or(bytes)),
    }
});
