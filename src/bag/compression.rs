//! rosbag2's own compression (`rosbag2_compression` with the `rosbag2_compression_zstd`
//! plugin), separate from MCAP's chunk compression:
//!
//! - **file** mode: each storage file, once closed (at a split or at the end), is compressed
//!   whole into `NAME_i.mcap.zstd` (one zstd stream, level 1) and the original removed;
//!   `relative_file_paths` names the compressed file, while `files[].path` keeps the storage
//!   file's own name, as `SequentialCompressionWriter::compress_file` leaves them.
//! - **message** mode: each message's CDR bytes are one zstd frame (level 1, with the content
//!   size, as `ZSTD_compressCCtx` writes it) inside an otherwise ordinary storage file.
//!
//! `metadata.yaml` then says `compression_format: zstd` and `compression_mode: FILE` or
//! `MESSAGE` (rosbag2's `compression_mode_to_string`; readers compare it case-insensitively).
//!
//! MCAP and message mode: Jazzy's MCAP plugin means to refuse it (`MCAPStorage::update_metadata`
//! throws for `compression_mode == "message"`), but the writer stores the mode upper-case, so
//! the check never fires and `ros2 bag record -s mcap --compression-mode message` writes such
//! files. They are what rosbag2 and `rosbags` read; MCAP tools that know nothing of
//! `metadata.yaml` (Foxglove, the `mcap` CLI) see zstd frames instead of CDR. MCAP's chunk
//! compression (`--zstd` here, the `zstd_fast` storage preset in rosbag2) keeps the file
//! readable everywhere.

use super::BagError;
use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The only compression format rosbag2 ships (`rosbag2_compression_zstd`).
pub const FORMAT_ZSTD: &str = "zstd";
/// zstd level of rosbag2's compressor (`kDefaultZstdCompressionLevel`).
pub const ZSTD_LEVEL: i32 = 1;
/// The zstd frame magic number (little-endian 0xFD2FB528).
pub const ZSTD_MAGIC: [u8; 4] = [0x28, 0xb5, 0x2f, 0xfd];
/// Largest decompressed message accepted (a frame claiming more is refused, not allocated).
pub const MAX_MESSAGE_BYTES: u64 = 256 << 20;
/// Largest decompressed file-mode storage file accepted, bytes (64 GiB). The copy goes to a
/// temporary file, so this bounds the disk a corrupt or hostile `.zstd` file can fill; reading
/// stops there with an error naming the file.
pub const MAX_DECOMPRESSED_FILE_BYTES: u64 = 64 << 30;

/// rosbag2's `--compression-mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CompressionMode {
    #[default]
    None,
    File,
    Message,
}

impl CompressionMode {
    /// The `compression_mode` value of `metadata.yaml` (empty for none, as rosbag2's plain
    /// writer leaves it).
    pub fn metadata_value(self) -> &'static str {
        match self {
            CompressionMode::None => "",
            CompressionMode::File => "FILE",
            CompressionMode::Message => "MESSAGE",
        }
    }

    /// The mode a `metadata.yaml` names: empty or `none` is none; `file`/`message` in any case.
    pub fn from_metadata(value: &str) -> Option<Self> {
        match value.to_ascii_lowercase().as_str() {
            "" | "none" => Some(CompressionMode::None),
            "file" => Some(CompressionMode::File),
            "message" => Some(CompressionMode::Message),
            _ => None,
        }
    }

    /// The mode and format a `metadata.yaml` describes, or an error naming the unsupported one.
    pub fn of_metadata(mode: &str, format: &str) -> Result<Self, String> {
        let m = Self::from_metadata(mode).ok_or_else(|| {
            format!("compression_mode `{mode}` is not one of none, file, message")
        })?;
        if m != CompressionMode::None && !format.eq_ignore_ascii_case(FORMAT_ZSTD) {
            return Err(format!(
                "compression_format `{format}` is not supported (rosbag2 ships only zstd)"
            ));
        }
        Ok(m)
    }
}

/// The compressed name of storage file `path` (`NAME_0.mcap` -> `NAME_0.mcap.zstd`).
pub fn compressed_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".");
    s.push(FORMAT_ZSTD);
    PathBuf::from(s)
}

/// Compress `path` whole into `path.zstd` (file mode) and remove `path`. On failure the
/// original is kept and a partial output removed.
pub fn compress_file(path: &Path) -> Result<PathBuf, BagError> {
    let out = compressed_path(path);
    let result = (|| -> std::io::Result<()> {
        let input = BufReader::with_capacity(1 << 20, File::open(path)?);
        let f = File::options().write(true).create_new(true).open(&out)?;
        let mut w = BufWriter::with_capacity(1 << 20, f);
        zstd::stream::copy_encode(input, &mut w, ZSTD_LEVEL)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&out);
        return Err(BagError::WriteFailed {
            path: out,
            message: format!(
                "compressing {} failed ({e}); the uncompressed file is kept",
                path.display()
            ),
        });
    }
    std::fs::remove_file(path).map_err(|e| BagError::io(path, e))?;
    Ok(out)
}

/// Decompress a file-mode storage file into an anonymous temporary file (removed when
/// closed), rewound to its start; at most [`MAX_DECOMPRESSED_FILE_BYTES`].
pub fn decompress_file(path: &Path) -> Result<File, BagError> {
    decompress_file_limited(path, MAX_DECOMPRESSED_FILE_BYTES)
}

/// [`decompress_file`] with a limit of `limit` decompressed bytes: a file that decompresses to
/// more is an error naming it and the limit (what was decompressed is dropped).
pub fn decompress_file_limited(path: &Path, limit: u64) -> Result<File, BagError> {
    use std::io::{Read, Seek, SeekFrom};
    let input = File::open(path).map_err(|e| BagError::io(path, e))?;
    let mut tmp = tempfile::tempfile().map_err(|e| {
        BagError::invalid(
            path,
            format!(
                "no temporary file to decompress into ({e}); set TMPDIR to a writable directory"
            ),
        )
    })?;
    let not_zstd = |e: std::io::Error| {
        BagError::format(
            path,
            format!("not a whole zstd stream (file-mode compression): {e}"),
        )
    };
    {
        let mut w = BufWriter::with_capacity(1 << 20, &mut tmp);
        let decoder =
            zstd::stream::read::Decoder::with_buffer(BufReader::with_capacity(1 << 20, input))
                .map_err(not_zstd)?;
        let n =
            std::io::copy(&mut decoder.take(limit.saturating_add(1)), &mut w).map_err(not_zstd)?;
        if n > limit {
            return Err(BagError::format(
                path,
                format!(
                    "decompresses to more than {limit} bytes ({:.1} GiB), the limit for one \
                     file-mode storage file; not read",
                    limit as f64 / (1u64 << 30) as f64
                ),
            ));
        }
        w.flush().map_err(|e| BagError::io(path, e))?;
    }
    tmp.seek(SeekFrom::Start(0))
        .map_err(|e| BagError::io(path, e))?;
    Ok(tmp)
}

/// One message's bytes as a zstd frame (message mode).
pub fn compress_message(data: &[u8]) -> std::io::Result<Vec<u8>> {
    zstd::bulk::compress(data, ZSTD_LEVEL)
}

/// A message-mode frame back to its CDR bytes. The frame must state its content size (rosbag2's
/// decompressor needs it too) and that size must be at most [`MAX_MESSAGE_BYTES`].
pub fn decompress_message(frame: &[u8]) -> Result<Vec<u8>, String> {
    if !frame.starts_with(&ZSTD_MAGIC) {
        return Err("not a zstd frame (message-mode compression)".into());
    }
    let size = match zstd::zstd_safe::get_frame_content_size(frame) {
        Ok(Some(n)) => n,
        Ok(None) => return Err("the zstd frame does not state its content size".into()),
        Err(_) => return Err("corrupt zstd frame header".into()),
    };
    if size > MAX_MESSAGE_BYTES {
        return Err(format!(
            "the zstd frame claims {size} bytes, more than the {MAX_MESSAGE_BYTES} accepted"
        ));
    }
    let out = zstd::bulk::decompress(frame, size as usize)
        .map_err(|e| format!("corrupt zstd frame: {e}"))?;
    if out.len() as u64 != size {
        return Err(format!(
            "the zstd frame holds {} bytes, its header says {size}",
            out.len()
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_as_rosbag2_writes_and_reads_them() {
        assert_eq!(CompressionMode::File.metadata_value(), "FILE");
        assert_eq!(CompressionMode::Message.metadata_value(), "MESSAGE");
        for (s, m) in [
            ("", CompressionMode::None),
            ("NONE", CompressionMode::None),
            ("file", CompressionMode::File),
            ("FILE", CompressionMode::File),
            ("Message", CompressionMode::Message),
        ] {
            assert_eq!(CompressionMode::from_metadata(s), Some(m), "{s}");
        }
        assert_eq!(CompressionMode::from_metadata("chunk"), None);
        assert!(CompressionMode::of_metadata("file", "lz4")
            .unwrap_err()
            .contains("lz4"));
        assert_eq!(
            CompressionMode::of_metadata("", "").unwrap(),
            CompressionMode::None
        );
    }

    #[test]
    fn file_decompression_stops_at_its_limit_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let plain = dir.path().join("bag_0.mcap");
        let size = 3u64 << 20;
        let data: Vec<u8> = (0..size).map(|i| (i % 251) as u8).collect();
        std::fs::write(&plain, &data).unwrap();
        let z = compress_file(&plain).unwrap();
        // At the limit exactly: read whole.
        let mut f = decompress_file_limited(&z, size).unwrap();
        let mut back = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut back).unwrap();
        assert!(back == data);
        // One byte over: refused, naming the file and the limit.
        let e = decompress_file_limited(&z, size - 1)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&z.display().to_string()), "{e}");
        assert!(e.contains(&format!("more than {} bytes", size - 1)), "{e}");
        // The default limit is far above it.
        assert!(decompress_file(&z).is_ok());
    }

    #[test]
    fn message_frames_round_trip_and_bad_frames_are_errors() {
        let data: Vec<u8> = (0..5000u32).map(|i| (i % 7) as u8).collect();
        let z = compress_message(&data).unwrap();
        assert!(z.starts_with(&ZSTD_MAGIC));
        assert!(z.len() < data.len() / 10);
        assert_eq!(decompress_message(&z).unwrap(), data);
        assert!(decompress_message(&[0, 1, 0, 0, 5]).is_err());
        let mut cut = z.clone();
        cut.truncate(z.len() - 3);
        assert!(decompress_message(&cut).is_err());
        // A streamed frame has no content size: refused, as rosbag2's decompressor refuses it.
        let mut streamed = Vec::new();
        {
            let mut e = zstd::stream::Encoder::new(&mut streamed, 1).unwrap();
            e.write_all(&data).unwrap();
            e.finish().unwrap();
        }
        assert!(decompress_message(&streamed)
            .unwrap_err()
            .contains("content size"));
    }
}
