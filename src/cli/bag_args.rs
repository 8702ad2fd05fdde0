//! The bag-writing options every command that writes a bag shares (`nosecap node --record`,
//! `nosecap replay`, `nosecap bag make`), named as `ros2 bag record` names them.

use super::InputError;
use crate::bag::compression::CompressionMode;
use crate::bag::writer::{Compression, WriterOptions};
use std::time::Duration;

/// How the output bag is written.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct BagWriteArgs {
    /// Compress MCAP chunks with zstd (a storage setting, like rosbag2's `zstd_fast` preset:
    /// the file stays indexed and every MCAP tool reads it).
    #[arg(long)]
    pub zstd: bool,
    /// rosbag2 compression, as `ros2 bag record --compression-mode`: `file` compresses each
    /// storage file whole when it is closed (NAME_i.mcap.zstd), `message` each message's bytes
    /// (only rosbag2-aware readers read those: rosbag2, rosbags).
    #[arg(long, value_name = "MODE", default_value = "none", value_parser = ["none", "file", "message"])]
    pub compression_mode: String,
    /// rosbag2 compression format (zstd, the only one rosbag2 ships); needs --compression-mode.
    #[arg(long, value_name = "FORMAT", value_parser = ["zstd"])]
    pub compression_format: Option<String>,
    /// Split the bag into a new storage file when the current one reaches this many bytes
    /// (0: no splitting; otherwise at least 1024).
    #[arg(short = 'b', long, value_name = "BYTES", default_value_t = 0)]
    pub max_bag_size: u64,
    /// Split the bag into a new storage file when a message arrives more than this many seconds
    /// after the current file's first one (0: no splitting).
    #[arg(short = 'd', long, value_name = "SECONDS", default_value_t = 0)]
    pub max_bag_duration: u64,
}

impl BagWriteArgs {
    /// The writer options these arguments ask for, on top of `base`.
    pub fn options(&self, base: WriterOptions) -> Result<WriterOptions, InputError> {
        let mode = match self.compression_mode.as_str() {
            "file" => CompressionMode::File,
            "message" => CompressionMode::Message,
            _ => CompressionMode::None,
        };
        if mode == CompressionMode::None && self.compression_format.is_some() {
            return Err(InputError(
                "--compression-format: cannot specify a compression format without a compression mode (--compression-mode file|message)".into(),
            ));
        }
        if self.max_bag_size != 0 && self.max_bag_size < crate::bag::writer::MIN_SPLIT_SIZE_BYTES {
            return Err(InputError(format!(
                "--max-bag-size {}: give 0 (no splitting) or at least {} bytes (the MCAP storage's minimum split size)",
                self.max_bag_size,
                crate::bag::writer::MIN_SPLIT_SIZE_BYTES
            )));
        }
        Ok(WriterOptions {
            compression: if self.zstd {
                Compression::Zstd
            } else {
                Compression::None
            },
            compression_mode: mode,
            max_bag_size: self.max_bag_size,
            max_bag_duration: (self.max_bag_duration > 0)
                .then(|| Duration::from_secs(self.max_bag_duration)),
            ..base
        })
    }
}
