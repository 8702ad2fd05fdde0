//! Every message type nosecap knows, as JSON (name, DDS name, hash, schema text): written to the
//! file named by `NOSECAP_TYPES_JSON` when set (the input of `tests/peers/rosbags_hashes.py`),
//! and checked for shape either way.

use nosecap::msgs;

#[test]
fn type_infos_are_complete_and_written_on_request() {
    let infos: Vec<serde_json::Value> = msgs::all_type_infos()
        .map(|t| {
            assert!(
                t.hash.starts_with("RIHS01_") && t.hash.len() == 71,
                "{}",
                t.name
            );
            assert!(t.dds_name.ends_with('_') && t.dds_name.contains("::msg::dds_::"));
            assert!(!t.schema_text.is_empty());
            serde_json::json!({
                "name": t.name,
                "dds_name": t.dds_name,
                "hash": t.hash,
                "schema_text": t.schema_text,
            })
        })
        .collect();
    assert_eq!(infos.len(), msgs::DEFINITIONS.len());
    if let Ok(path) = std::env::var("NOSECAP_TYPES_JSON") {
        let text = serde_json::to_string_pretty(&infos).unwrap();
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("cannot write {path}: {e}"));
    }
}
