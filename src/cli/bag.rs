//! `nosecap bag`: look inside rosbag2 bags without ROS (`info`, `echo`), rebuild the file a
//! killed recorder left (`recover`) or a lost `metadata.yaml` (`reindex`), and make input bags
//! from scenario files (`make`).

use super::InputError;
use crate::bag::compression::CompressionMode;
use crate::bag::writer::WriterOptions;
use crate::bag::{recover, reindex, BagError, BagReader};
use crate::msgs::{self, dynamic};
use crate::pipeline::make::{default_output, make, MakeStorage};
use crate::pipeline::scenario::Scenario;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `nosecap bag`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Topics, types, message counts and time range (like `ros2 bag info`).
    Info {
        /// A bag directory, a .mcap or a .db3 file.
        bag: PathBuf,
    },
    /// Print the messages of one topic as YAML (like `ros2 topic echo`), from the bag's own
    /// schemas, so any bag works.
    Echo {
        bag: PathBuf,
        /// Topic name (fully qualified, e.g. /cap_pose).
        topic: String,
        /// Print at most N messages.
        #[arg(long, short = 'n', value_name = "N")]
        limit: Option<u64>,
    },
    /// Rebuild a complete bag from an MCAP file with no footer (a killed or disk-full writer),
    /// up to its last whole chunk.
    Recover {
        /// The unfinished .mcap file, or the bag directory holding it.
        input: PathBuf,
        /// New bag directory.
        output: PathBuf,
    },
    /// Rebuild a bag directory's metadata.yaml from its storage files (like `ros2 bag
    /// reindex`): every `<name>_<N>.<ext>` file, compressed (`.zstd`) or not, in order of N.
    Reindex {
        /// The bag directory.
        bag: PathBuf,
    },
    /// Draw what config/nosecap.rviz shows of a bag the node wrote (PNG): its /markers placed
    /// by /tf, seen from -y onto the pitch plane of the fixed frame.
    View {
        bag: PathBuf,
        /// The picture (.png).
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        /// Draw the cap at every N-th markers message (and the last).
        #[arg(long, default_value_t = 8, value_name = "N")]
        every: usize,
        /// The markers topic.
        #[arg(long, default_value = "/markers")]
        topic: String,
        /// The fixed frame (RViz's Fixed Frame).
        #[arg(long, default_value = "booster")]
        fixed_frame: String,
        /// The picture's title.
        #[arg(long, default_value = "config/nosecap.rviz: the pitch plane from -y")]
        title: String,
    },
    /// Write an input bag (booster_state, separation_command, /clock) from a scenario file.
    Make {
        /// Scenario file (.toml or .yaml; see config/scenarios/example.toml).
        scenario: PathBuf,
        /// New bag directory (default: the scenario's name).
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Storage: `mcap` (Jazzy) or `sqlite3` (a Humble-era .db3 bag).
        #[arg(long, default_value = "mcap", value_parser = ["mcap", "sqlite3"])]
        storage: String,
        /// How the bag is written (compression, splitting).
        #[command(flatten)]
        write: super::bag_args::BagWriteArgs,
        /// Also write what a replay under default parameters must give (from `Case::run`) as JSON.
        #[arg(long, value_name = "FILE")]
        expect: Option<PathBuf>,
    },
}

fn input(e: BagError) -> anyhow::Error {
    match e {
        BagError::WriteFailed { .. } => anyhow::Error::new(e),
        other => anyhow::Error::new(InputError(other.to_string())),
    }
}

fn fmt_time(ns: u64) -> String {
    format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000)
}

/// `Mon dd yyyy hh:mm:ss.nnnnnnnnn (sec.nsec)` in UTC, as `ros2 bag info` prints a time.
fn fmt_date(ns: u64) -> String {
    let secs = ns / 1_000_000_000;
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Days since 1970-01-01 to a civil date (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    format!(
        "{} {day:>2} {year} {:02}:{:02}:{:02}.{:09} ({})",
        MONTHS[(month - 1) as usize],
        rem / 3600,
        rem / 60 % 60,
        rem % 60,
        ns % 1_000_000_000,
        fmt_time(ns)
    )
}

fn human_size(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["B", "KiB", "MiB", "GiB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1024.0 && u < UNITS.len() - 1 {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{bytes} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

fn dir_size(p: &std::path::Path) -> u64 {
    if p.is_dir() {
        std::fs::read_dir(p)
            .map(|it| it.filter_map(|e| e.ok()).map(|e| dir_size(&e.path())).sum())
            .unwrap_or(0)
    } else {
        std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)
    }
}

fn info(bag: PathBuf) -> anyhow::Result<u8> {
    let mut r = BagReader::open(&bag).map_err(input)?;
    let range = r.time_range_ns().map_err(input)?;
    let mut out = std::io::stdout().lock();
    for w in r.warnings() {
        eprintln!("[WARN] {w}");
    }
    match r
        .metadata()
        .filter(|m| !m.relative_file_paths.is_empty() && bag.is_dir())
    {
        Some(m) => {
            for (i, f) in m.relative_file_paths.iter().enumerate() {
                let lead = if i == 0 { "Files:" } else { "" };
                writeln!(out, "{lead:<19}{f}")?;
            }
        }
        None => writeln!(out, "Files:             {}", bag.display())?,
    }
    writeln!(out, "Bag size:          {}", human_size(dir_size(&bag)))?;
    writeln!(out, "Storage id:        {}", r.kind().identifier())?;
    if let Some(m) = r.metadata() {
        writeln!(out, "Metadata version:  {}", m.version)?;
        if !m.ros_distro.is_empty() {
            writeln!(out, "ROS Distro:        {}", m.ros_distro)?;
        }
    }
    if r.compression() != CompressionMode::None {
        writeln!(
            out,
            "Compression:       zstd, mode {}",
            r.compression().metadata_value()
        )?;
    }
    match range {
        Some((a, b)) => {
            writeln!(out, "Duration:          {}s", fmt_time(b - a))?;
            writeln!(out, "Start:             {} UTC", fmt_date(a))?;
            writeln!(out, "End:               {} UTC", fmt_date(b))?;
        }
        None => writeln!(out, "Duration:          0s (no messages)")?,
    }
    writeln!(out, "Messages:          {}", r.message_count())?;
    let mut first = true;
    for t in r.topics() {
        let lead = if first {
            "Topic information: "
        } else {
            "                   "
        };
        first = false;
        writeln!(
            out,
            "{lead}Topic: {} | Type: {} | Count: {} | Serialization Format: {}",
            t.name, t.type_name, t.message_count, t.serialization_format
        )?;
    }
    if r.topics().is_empty() {
        writeln!(out, "Topic information: (none)")?;
    }
    writeln!(out, "Service:           0")?;
    writeln!(out, "Service information: ")?;
    Ok(0)
}

fn echo(bag: PathBuf, topic: String, limit: Option<u64>) -> anyhow::Result<u8> {
    let mut r = BagReader::open(&bag).map_err(input)?;
    let idx = r.require_topic(&topic).map_err(input)?;
    let t = r.topics()[idx].clone();
    // The bag's own schema first; this build's definitions for bags without one (sqlite3).
    let (set, root) = match &t.schema {
        Some((enc, text)) if enc == "ros2msg" && !text.is_empty() => {
            dynamic::TypeSet::from_schema(&t.type_name, text)
                .map_err(|e| InputError(format!("{}: schema of {topic}: {e}", bag.display())))?
        }
        _ => {
            if msgs::type_info(&t.type_name).is_none() {
                return Err(InputError(format!(
                    "{}: topic {topic} has type {} and the bag carries no definition of it",
                    bag.display(),
                    t.type_name
                ))
                .into());
            }
            (msgs::type_set().clone(), t.type_name.clone())
        }
    };
    let mut out = std::io::stdout().lock();
    let mut n = 0u64;
    let mut bad = 0u64;
    for m in r.messages() {
        let m = m.map_err(input)?;
        if m.topic != idx {
            continue;
        }
        if limit.is_some_and(|l| n >= l) {
            break;
        }
        match dynamic::decode_value(&set, &root, &m.data) {
            Ok(v) => {
                let text = dynamic::to_yaml(&v);
                if out
                    .write_all(text.as_bytes())
                    .and_then(|_| writeln!(out, "---"))
                    .is_err()
                {
                    // A closed pipe (`| head`) ends the output quietly.
                    return Ok(0);
                }
                n += 1;
            }
            Err(e) => {
                bad += 1;
                eprintln!(
                    "[WARN] message at {} s: cannot decode: {e}",
                    fmt_time(m.log_time_ns)
                );
            }
        }
    }
    if bad > 0 {
        eprintln!("[WARN] {bad} messages on {topic} could not be decoded");
    }
    Ok(0)
}

fn recover_cmd(input_path: PathBuf, output: PathBuf) -> anyhow::Result<u8> {
    let rep = recover(&input_path, &output, WriterOptions::default()).map_err(input)?;
    if rep.was_complete {
        println!(
            "{} was complete; copied {} messages into {}",
            rep.input.display(),
            rep.messages,
            output.display()
        );
    } else {
        println!(
            "recovered {} messages in {} whole chunks from {} into {} ({} trailing bytes dropped{})",
            rep.messages,
            rep.chunks,
            rep.input.display(),
            output.display(),
            rep.dropped_bytes,
            rep.stopped
                .as_ref()
                .map(|s| format!(": {s}"))
                .unwrap_or_default()
        );
    }
    Ok(0)
}

fn view(
    bag: PathBuf,
    output: PathBuf,
    every: usize,
    topic: String,
    fixed: String,
    title: String,
) -> anyhow::Result<u8> {
    use crate::analysis::markers_view::{rviz_view_figure, ViewStep};
    use crate::msgs::tf2_msgs::TFMessage;
    use crate::msgs::visualization_msgs::MarkerArray;
    let mut r = BagReader::open(&bag).map_err(input)?;
    let markers = r.require_topic(&topic).map_err(input)?;
    let tf = r.topic("/tf");
    let mut latest: std::collections::HashMap<String, crate::msgs::geometry_msgs::Transform> =
        Default::default();
    let mut steps = Vec::new();
    for m in r.messages() {
        let m = m.map_err(input)?;
        if Some(m.topic) == tf {
            if let Ok(t) = msgs::decode::<TFMessage>(&m.data) {
                for t in t.transforms {
                    if t.header.frame_id == fixed {
                        latest.insert(t.child_frame_id, t.transform);
                    }
                }
            }
        } else if m.topic == markers {
            let a: MarkerArray = msgs::decode(&m.data).map_err(|e| {
                InputError(format!(
                    "{}: {topic} at {} s: {e}",
                    bag.display(),
                    fmt_time(m.log_time_ns)
                ))
            })?;
            let moving = a
                .markers
                .iter()
                .map(|k| &k.header.frame_id)
                .find(|f| **f != fixed && !f.is_empty());
            let cap = moving.and_then(|f| latest.get(f).cloned());
            steps.push(ViewStep { markers: a, cap });
        }
    }
    // From the last run's start (its DELETEALL) on, as RViz shows it.
    let start = steps
        .iter()
        .rposition(|s| {
            s.markers
                .markers
                .iter()
                .any(|k| k.action == crate::msgs::visualization_msgs::Marker::DELETEALL)
        })
        .unwrap_or(0);
    rviz_view_figure(&steps[start..], &fixed, every, &title, &output)
        .map_err(|e| InputError(e.to_string()))?;
    println!(
        "{}: {} markers messages of the last run drawn into {}",
        bag.display(),
        steps.len() - start,
        output.display()
    );
    Ok(0)
}

fn reindex_cmd(bag: PathBuf) -> anyhow::Result<u8> {
    let rep = reindex::reindex(&bag).map_err(input)?;
    for w in &rep.warnings {
        eprintln!("[WARN] {w}");
    }
    let m = &rep.metadata;
    println!(
        "{}: metadata.yaml rebuilt from {} file(s) ({}): {} messages on {} topics{}",
        bag.display(),
        rep.files.len(),
        m.relative_file_paths.join(", "),
        m.message_count,
        m.topics.len(),
        if m.compression_mode.is_empty() {
            String::new()
        } else {
            format!(
                ", compression {} {}",
                m.compression_format, m.compression_mode
            )
        }
    );
    Ok(0)
}

fn make_cmd(
    path: PathBuf,
    output: Option<PathBuf>,
    storage: String,
    write: super::bag_args::BagWriteArgs,
    expect: Option<PathBuf>,
) -> anyhow::Result<u8> {
    let s = Scenario::load(&path).map_err(|e| InputError(e.to_string()))?;
    let out = output.unwrap_or_else(|| default_output(&s));
    let storage = if storage == "sqlite3" {
        MakeStorage::HumbleSqlite3
    } else {
        MakeStorage::Mcap
    };
    let options = write.options(WriterOptions::default())?;
    if storage == MakeStorage::HumbleSqlite3 && options != WriterOptions::default() {
        return Err(InputError(
            "--storage sqlite3 writes a Humble-era bag as it was: one uncompressed .db3; compression and splitting apply to mcap".into(),
        )
        .into());
    }
    let summary = make(&s, &out, storage, options).map_err(input)?;
    println!(
        "{}: {} messages ({}) into {}",
        s.name,
        summary.message_count,
        summary
            .topics
            .iter()
            .map(|(t, n)| format!("{t} {n}"))
            .collect::<Vec<_>>()
            .join(", "),
        summary.dir.display()
    );
    if let Some(e) = expect {
        let params = crate::ros::params::NodeParams::default();
        let exp = s.expectations(&params.engine);
        let v = serde_json::json!({
            "scenario": s.name,
            "origin": format!(
                "nosecap bag make {} --expect: Case::run() of each accepted command with the booster state latched at it, default node parameters",
                path.display()
            ),
            "commands": exp,
        });
        std::fs::write(&e, serde_json::to_string_pretty(&v)? + "\n")
            .map_err(|err| InputError(format!("{}: {err}", e.display())))?;
    }
    Ok(0)
}

/// Run `nosecap bag`.
pub fn run(args: Args) -> anyhow::Result<u8> {
    match args.command {
        Command::Info { bag } => info(bag),
        Command::Echo { bag, topic, limit } => echo(bag, topic, limit),
        Command::Recover { input, output } => recover_cmd(input, output),
        Command::Reindex { bag } => reindex_cmd(bag),
        Command::View {
            bag,
            output,
            every,
            topic,
            fixed_frame,
            title,
        } => view(bag, output, every, topic, fixed_frame, title),
        Command::Make {
            scenario,
            output,
            storage,
            write,
            expect,
        } => make_cmd(scenario, output, storage, write, expect),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn dates_as_ros2_bag_info_prints_them() {
        assert_eq!(
            super::fmt_date(1_700_000_000_105_000_000),
            "Nov 14 2023 22:13:20.105000000 (1700000000.105000000)"
        );
        assert_eq!(
            super::fmt_date(0),
            "Jan  1 1970 00:00:00.000000000 (0.000000000)"
        );
        assert_eq!(
            super::fmt_date(1_709_210_096_000_000_000),
            "Feb 29 2024 12:34:56.000000000 (1709210096.000000000)"
        );
    }
}
