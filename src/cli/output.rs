//! What the analysis commands (`sweep`, `dispersion`, `reliability`) share to write their
//! results: the JSON layout, the output file or standard output, the progress bar, the worker
//! pool and the missing-font warning.

use super::InputError;
use crate::analysis::plot;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;
use std::path::Path;

/// A rayon pool of `threads` workers (all cores when `None` or 0).
pub(crate) fn pool(threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    let n = match threads {
        Some(0) | None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        Some(n) if n > 1024 => {
            return Err(InputError(format!("--threads {n}: at most 1024")).into());
        }
        Some(n) => n,
    };
    Ok(rayon::ThreadPoolBuilder::new().num_threads(n).build()?)
}

/// A progress bar on standard error, hidden when it is not a terminal.
pub(crate) fn progress(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {what} ({{per_sec}}, eta {{eta}})"
    )) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

/// JSON pretty-printed with arrays of plain values on one line (long run lists stay short),
/// ending in a newline.
pub(crate) fn pretty(v: &serde_json::Value) -> String {
    use serde_json::Value;
    fn scalar(v: &Value) -> bool {
        !matches!(v, Value::Array(_) | Value::Object(_))
    }
    fn go(v: &Value, indent: usize, out: &mut String) {
        let pad = |n: usize| "  ".repeat(n);
        match v {
            Value::Array(a) if a.iter().all(scalar) => {
                out.push_str(&serde_json::to_string(v).unwrap_or_default())
            }
            Value::Array(a) if !a.is_empty() => {
                out.push_str("[\n");
                for (i, x) in a.iter().enumerate() {
                    out.push_str(&pad(indent + 1));
                    go(x, indent + 1, out);
                    out.push_str(if i + 1 < a.len() { ",\n" } else { "\n" });
                }
                out.push_str(&pad(indent));
                out.push(']');
            }
            Value::Object(m) if !m.is_empty() => {
                out.push_str("{\n");
                for (i, (k, x)) in m.iter().enumerate() {
                    out.push_str(&pad(indent + 1));
                    out.push_str(&serde_json::to_string(k).unwrap_or_default());
                    out.push_str(": ");
                    go(x, indent + 1, out);
                    out.push_str(if i + 1 < m.len() { ",\n" } else { "\n" });
                }
                out.push_str(&pad(indent));
                out.push('}');
            }
            other => out.push_str(&serde_json::to_string(other).unwrap_or_default()),
        }
    }
    let mut out = String::new();
    go(v, 0, &mut out);
    out.push('\n');
    out
}

/// Say once on standard error when figures will have no text (no font found).
pub(crate) fn warn_if_no_font() {
    if plot::font().is_none() {
        eprintln!(
            "warning: no font found (install fonts-dejavu-core or set NOSECAP_FONT to a .ttf \
             file): the figure is drawn without text"
        );
    }
}

/// Write `text` to `path`, or to standard output.
pub(crate) fn emit(path: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match path {
        Some(p) => std::fs::write(p, text)
            .map_err(|e| InputError(format!("{}: cannot write: {e}", p.display())).into()),
        None => {
            let mut out = std::io::stdout().lock();
            // A closed pipe (e.g. `| head`) is not an error worth a message.
            let _ = out.write_all(text.as_bytes());
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pretty_json_parses_back_and_keeps_number_lists_inline() {
        let v = serde_json::json!({"a": [1, 2, 3], "b": [{"c": null}], "d": {}, "e": "x"});
        let t = pretty(&v);
        assert!(t.contains("\"a\": [1,2,3]"), "{t}");
        assert_eq!(serde_json::from_str::<serde_json::Value>(&t).unwrap(), v);
    }
}
