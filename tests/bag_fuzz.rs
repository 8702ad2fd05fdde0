//! A bounded fuzz campaign of the bag readers (proptest): mutated MCAP files, sqlite3
//! databases and metadata.yaml texts must give an error or a (partial) read, never a panic.
//! Crashes found are kept below as regression cases.

use nosecap::bag::{recover, BagMetadata, BagReader, WriterOptions};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bags")
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip { at: usize, mask: u8 },
    Truncate { at: usize },
    Insert { at: usize, bytes: Vec<u8> },
    Overwrite { at: usize, value: u64 },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1u8..=255).prop_map(|(at, mask)| Mutation::Flip { at, mask }),
        any::<usize>().prop_map(|at| Mutation::Truncate { at }),
        (
            any::<usize>(),
            proptest::collection::vec(any::<u8>(), 1..16)
        )
            .prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        (any::<usize>(), any::<u64>()).prop_map(|(at, value)| Mutation::Overwrite { at, value }),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let n = bytes.len().max(1);
    match m {
        Mutation::Flip { at, mask } => {
            let i = at % n;
            if let Some(b) = bytes.get_mut(i) {
                *b ^= mask;
            }
        }
        Mutation::Truncate { at } => bytes.truncate(at % n),
        Mutation::Insert { at, bytes: ins } => {
            let i = at % n;
            bytes.splice(i..i, ins.iter().copied());
        }
        Mutation::Overwrite { at, value } => {
            let i = at % n;
            for (k, b) in value.to_le_bytes().iter().enumerate() {
                if let Some(x) = bytes.get_mut(i + k) {
                    *x = *b;
                }
            }
        }
    }
}

fn read_all(path: &Path) {
    if let Ok(mut r) = BagReader::open(path) {
        let _ = r.time_range_ns();
        for m in r.messages() {
            if m.is_err() {
                break;
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, .. ProptestConfig::default() })]

    #[test]
    fn mutated_mcap_never_panics(ms in proptest::collection::vec(mutation(), 1..4)) {
        let orig = std::fs::read(data().join("several/several_0.mcap")).unwrap();
        let mut bytes = orig.clone();
        for m in &ms {
            apply(&mut bytes, m);
        }
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("f.mcap");
        std::fs::write(&f, &bytes).unwrap();
        read_all(&f);
        let _ = recover(&f, &tmp.path().join("rec"), WriterOptions::default());
    }

    #[test]
    fn mutated_sqlite3_never_panics(ms in proptest::collection::vec(mutation(), 1..4)) {
        let orig = std::fs::read(data().join("humble_run0464_afterbody/humble_run0464_afterbody_0.db3")).unwrap();
        let mut bytes = orig.clone();
        for m in &ms {
            apply(&mut bytes, m);
        }
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("f.db3");
        std::fs::write(&f, &bytes).unwrap();
        read_all(&f);
    }

    #[test]
    fn mutated_metadata_never_panics(ms in proptest::collection::vec(mutation(), 1..6)) {
        let orig = std::fs::read(data().join("several/metadata.yaml")).unwrap();
        let mut bytes = orig.clone();
        for m in &ms {
            apply(&mut bytes, m);
        }
        let _ = BagMetadata::parse_file_text(&String::from_utf8_lossy(&bytes));
    }
}

/// Regression: a chunk record whose length is still the writer's placeholder (a killed
/// writer) made the MCAP crate's linear reader overflow; recovery must stop there instead.
#[test]
fn placeholder_chunk_length_is_not_a_crash() {
    let orig = std::fs::read(data().join("run0464_sled/run0464_sled_0.mcap")).unwrap();
    // magic(8), header record, then the first data-section record: find the first chunk.
    let mut at = 8;
    let mut chunk_at = None;
    while at + 9 <= orig.len() {
        let op = orig[at];
        let len = u64::from_le_bytes(orig[at + 1..at + 9].try_into().unwrap()) as usize;
        if op == 0x06 {
            chunk_at = Some(at);
            break;
        }
        at += 9 + len;
    }
    let c = chunk_at.expect("a chunk");
    let mut bytes = orig[..c + 40].to_vec();
    bytes[c + 1..c + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("killed.mcap");
    std::fs::write(&f, &bytes).unwrap();
    assert!(BagReader::open(&f).is_err());
    let rep = recover(&f, &tmp.path().join("rec"), WriterOptions::default()).unwrap();
    assert_eq!(rep.messages, 0);
    assert!(rep.stopped.is_some());
}
