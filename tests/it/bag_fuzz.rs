//! A bounded fuzz campaign of the bag readers (proptest): mutated MCAP files, sqlite3
//! databases and metadata.yaml texts (the mutators of `support::mutate`) must give an error or a (partial) read, never a panic.
//! Crashes found are kept below as regression cases.

use crate::support::mutate::{apply_bytes, byte_edit};
use nosecap::bag::{recover, BagMetadata, BagReader, WriterOptions};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bags")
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
    fn mutated_mcap_never_panics(ms in proptest::collection::vec(byte_edit(), 1..4)) {
        let orig = std::fs::read(data().join("several/several_0.mcap")).unwrap();
        let bytes = apply_bytes(orig, &ms);
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("f.mcap");
        std::fs::write(&f, &bytes).unwrap();
        read_all(&f);
        let _ = recover(&f, &tmp.path().join("rec"), WriterOptions::default());
    }

    #[test]
    fn mutated_sqlite3_never_panics(ms in proptest::collection::vec(byte_edit(), 1..4)) {
        let orig = std::fs::read(data().join("humble_run0464_afterbody/humble_run0464_afterbody_0.db3")).unwrap();
        let bytes = apply_bytes(orig, &ms);
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("f.db3");
        std::fs::write(&f, &bytes).unwrap();
        read_all(&f);
    }

    #[test]
    fn mutated_metadata_never_panics(ms in proptest::collection::vec(byte_edit(), 1..6)) {
        let orig = std::fs::read(data().join("several/metadata.yaml")).unwrap();
        let bytes = apply_bytes(orig, &ms);
        let _ = BagMetadata::parse_file_text(&String::from_utf8_lossy(&bytes));
    }
}

/// The offset of the first chunk record (opcode 0x06) of an MCAP file: after the magic (8
/// bytes), records of opcode (1), length (8) and body.
fn first_chunk(mcap: &[u8]) -> usize {
    let mut at = 8;
    while at + 9 <= mcap.len() {
        let len = u64::from_le_bytes(mcap[at + 1..at + 9].try_into().unwrap()) as usize;
        if mcap[at] == 0x06 {
            return at;
        }
        at += 9 + len;
    }
    panic!("no chunk record in the MCAP file")
}

/// Regression: a chunk record whose length is still the writer's placeholder (a killed
/// writer) made the MCAP crate's linear reader overflow; recovery must stop there instead.
#[test]
fn placeholder_chunk_length_is_not_a_crash() {
    let orig = std::fs::read(data().join("run0464_sled/run0464_sled_0.mcap")).unwrap();
    let c = first_chunk(&orig);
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

/// Regression (found by `mutated_mcap_never_panics`): a damaged length of a record inside a
/// chunk (here 2^64 - 1) overflowed the MCAP crate's chunk reader, which reads with no record
/// limit; the reader must refuse the bag and recovery must stop at that chunk, keeping what
/// came before it.
#[test]
fn damaged_record_length_inside_a_chunk_is_not_a_crash() {
    let orig = std::fs::read(data().join("several/several_0.mcap")).unwrap();
    let c = first_chunk(&orig);
    // Chunk body: start, end, uncompressed size (8 each), CRC (4), compression string
    // (u32 length + bytes), records length (8), then the records.
    let h = c + 9;
    let compression_len = u32::from_le_bytes(orig[h + 28..h + 32].try_into().unwrap()) as usize;
    assert_eq!(
        compression_len, 0,
        "the committed bag's chunks are uncompressed"
    );
    let first_record = h + 32 + compression_len + 8;
    let mut bytes = orig.clone();
    bytes[first_record + 1..first_record + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("damaged.mcap");
    std::fs::write(&f, &bytes).unwrap();
    read_all(&f);
    let rep = recover(&f, &tmp.path().join("rec"), WriterOptions::default()).unwrap();
    let why = rep.stopped.expect("recovery stops at the damaged chunk");
    assert!(why.contains("claims 18446744073709551615 bytes"), "{why}");
}
