//! Messages known only at run time: parsing `.msg` definitions ([`parse`], the grammar), the
//! registry of definitions that refer to one another ([`registry`]: `.msg`, `.srv`, `.action`
//! and the concatenated MCAP `ros2msg` schema form), decoding CDR by a definition into a generic
//! [`Value`] (printed as YAML like `ros2 topic echo`), and the RIHS01 type hash of REP-2016.
//!
//! The static message types of [`crate::msgs`] take their [`crate::msgs::TypeInfo`] (schema text
//! and hash) from this module, computed from the `.msg` text, so a bag's schema, its hash and the
//! Rust type all come from the one definition.

pub mod decode;
pub mod hash;
pub mod parse;
pub mod registry;

pub use decode::{decode_value, decode_value_counted, python_float, to_yaml, Value};
pub use hash::{rihs01, type_description_json};
pub use parse::{
    normalize_type_name, parse_msg, ArrayKind, BaseType, Constant, Field, FieldType, MsgDef,
    Primitive,
};
pub use registry::{TypeSet, SCHEMA_SEPARATOR};

/// What can go wrong with a run-time definition or its data.
#[derive(Debug, thiserror::Error)]
pub enum DynamicError {
    #[error("message definition {type_name}, line {line}: {message}")]
    Parse {
        type_name: String,
        line: usize,
        message: String,
    },
    #[error("{type_name} refers to {missing}, which has no definition")]
    Missing { type_name: String, missing: String },
    #[error("CDR data ends at byte {offset} while reading `{field}` ({needed} more bytes needed)")]
    Eof {
        field: String,
        offset: usize,
        needed: usize,
    },
    #[error("bad CDR data at byte {offset} in `{field}`: {what}")]
    Invalid {
        field: String,
        offset: usize,
        what: String,
    },
    #[error(transparent)]
    Cdr(#[from] super::CdrError),
}
