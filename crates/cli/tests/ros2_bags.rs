//! ROS 2 bags in MCAP storage against the ROS1 bags they come from: the four real Freiburg bags
//! are converted by the independent `rosbags` library (`bench/ros2_fixtures.sh`, which makes its
//! own venv; cached in `target/ros2-fixtures/`; the messages in the source's file order), to
//! uncompressed chunks and, for mit-csail, to zstd chunks. `info` must count what rosbags'
//! `metadata.yaml` counts (and the numbers of the ROS1 bags), the stream of records must equal
//! the ROS1 reader's record by record, `slam` must write the same bytes, and broken MCAP files
//! must be refused with exit code 2 naming the file and the byte.

use slamcorr_io::{LaserLog, LogFormat, LogOptions, LogRecord};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// (name, scans, odometry) of the Freiburg bags, as `rosbags` counts `/scan` and `/odom`.
const BAGS: [(&str, u64, u64); 4] =
    [("mit-csail", 1988, 1988), ("aces", 7374, 7375), ("fr079", 4934, 8951), ("intel", 13631, 26915)];

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn ros1_bag(name: &str) -> PathBuf {
    let p = repo().join(format!("../shared/data/freiburg/bags/{name}.orig.bag"));
    assert!(p.is_file(), "shared data missing: {}", p.display());
    p
}

/// The converted bags, made once per test binary: `target/ros2-fixtures/NAME-STYLE/`.
fn fixtures() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let out = repo().join("target/ros2-fixtures");
        let bags: Vec<PathBuf> = BAGS.iter().map(|(n, ..)| ros1_bag(n)).collect();
        for (style, bags) in [("mcap", &bags[..]), ("mcap-zstd", &bags[..1])] {
            let o = Command::new("bash")
                .arg(repo().join("bench/ros2_fixtures.sh"))
                .arg(&out)
                .arg(style)
                .args(bags)
                .output()
                .expect("bash runs");
            assert!(
                o.status.success(),
                "bench/ros2_fixtures.sh could not convert the bags (it needs python3 -m venv and pip install rosbags): {}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
        }
        out
    })
}

fn ros2_bag(name: &str, style: &str) -> PathBuf {
    fixtures().join(format!("{name}-{style}"))
}

fn run(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_slamcorr")).args(args).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `slamcorr info LOG --json -` without the lines that name the file and its format.
fn info_json(log: &Path) -> String {
    let (code, out, err) = run(&["info".as_ref(), log.as_os_str(), "--json".as_ref(), "-".as_ref()]);
    assert_eq!(code, 0, "{}: {err}", log.display());
    out.lines().filter(|l| !l.contains("\"file\"") && !l.contains("\"format\"")).collect::<Vec<_>>().join("\n")
}

/// The count rosbags' metadata.yaml gives for a topic (`message_count` just before its `name`).
fn metadata_count(bag: &Path, topic: &str) -> u64 {
    let text = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let at = lines.iter().position(|l| l.trim() == format!("name: {topic}")).expect("topic in metadata.yaml");
    let count = lines[..at].iter().rev().find_map(|l| l.trim().strip_prefix("- message_count: ")).unwrap();
    count.parse().unwrap()
}

fn field(json: &str, name: &str) -> u64 {
    let line = json.lines().find(|l| l.trim_start().starts_with(&format!("\"{name}\":"))).unwrap();
    line.split(':').nth(1).unwrap().trim().trim_end_matches(',').parse().unwrap()
}

#[test]
fn info_counts_what_rosbags_wrote_and_equals_the_ros1_bag() {
    for (name, scans, odometry) in BAGS {
        let ros2 = ros2_bag(name, "mcap");
        assert_eq!(metadata_count(&ros2, "/scan"), scans, "{name}");
        assert_eq!(metadata_count(&ros2, "/odom"), odometry, "{name}");
        let ros2_info = info_json(&ros2);
        assert_eq!(field(&ros2_info, "scans"), scans, "{name}");
        assert_eq!(field(&ros2_info, "odometry"), odometry, "{name}");
        assert_eq!(ros2_info, info_json(&ros1_bag(name)), "{name}: info of the ROS 2 bag differs from the ROS1 bag's");
    }
    let zstd = ros2_bag("mit-csail", "mcap-zstd");
    assert_eq!(info_json(&zstd), info_json(&ros1_bag("mit-csail")));
}

#[test]
fn every_record_equals_the_ros1_readers() {
    let mut cases: Vec<(String, PathBuf)> = BAGS.iter().map(|(n, ..)| (n.to_string(), ros2_bag(n, "mcap"))).collect();
    cases.push(("mit-csail".into(), ros2_bag("mit-csail", "mcap-zstd")));
    // The .mcap file itself, not only its rosbag2 directory.
    cases.push(("aces".into(), ros2_bag("aces", "mcap").join("aces-mcap.mcap")));
    for (name, ros2) in cases {
        assert_eq!(LogFormat::detect(&ros2).unwrap(), LogFormat::Ros2Mcap);
        let read = |p: &Path| -> Vec<LogRecord> {
            LaserLog::open(p, &LogOptions::default()).unwrap().collect::<Result<_, _>>().unwrap()
        };
        let (a, b) = (read(&ros1_bag(&name)), read(&ros2));
        assert_eq!(a.len(), b.len(), "{}", ros2.display());
        // Scans, odometry and their interleaving (what the SLAM sees), with the stamps and ranges.
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(x, y, "{}: record {i}", ros2.display());
        }
    }
}

#[test]
fn slam_writes_the_same_bytes_from_both_bags() {
    let tmp = std::env::temp_dir().join(format!("slamcorr-ros2-slam-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    for (name, ..) in BAGS {
        let mut outputs = Vec::new();
        for (tag, log) in [("ros1", ros1_bag(name)), ("ros2", ros2_bag(name, "mcap"))] {
            let out = tmp.join(format!("{name}-{tag}"));
            let (code, _, err) = run(&[
                "slam".as_ref(),
                "--quiet".as_ref(),
                "--log".as_ref(),
                log.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
            ]);
            assert_eq!(code, 0, "{}: {err}", log.display());
            outputs.push(out);
        }
        for file in ["trajectory.tum", "likelihoods.npy"] {
            let a = std::fs::read(outputs[0].join(file)).unwrap();
            let b = std::fs::read(outputs[1].join(file)).unwrap();
            assert!(a.len() > 1000, "{name}: {file} has {} bytes", a.len());
            assert!(a == b, "{name}: {file} differs between the ROS1 and the ROS 2 bag");
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

/// Top-level records of an MCAP file: (offset, opcode, body length).
fn records(bytes: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() - 8 {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        out.push((pos, bytes[pos], len));
        pos += 9 + len;
    }
    out
}

fn broken(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slamcorr-ros2-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn info_err(path: &Path, extra: &[&str]) -> String {
    let mut args: Vec<&std::ffi::OsStr> = vec!["info".as_ref(), path.as_os_str()];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    let (code, _, err) = run(&args);
    assert_eq!(code, 2, "{}: {err}", path.display());
    assert!(err.contains(&path.display().to_string()), "{err}");
    err
}

#[test]
fn broken_mcap_files_exit_2_naming_the_file_and_byte() {
    let bytes = std::fs::read(ros2_bag("mit-csail", "mcap").join("mit-csail-mcap.mcap")).unwrap();
    let recs = records(&bytes);
    let chunk = recs.iter().find(|r| r.1 == 0x06).unwrap().0;
    let stats = recs.iter().find(|r| r.1 == 0x0b).unwrap().0;

    // Cut inside the first chunk: the chunk's length runs past the end.
    let err = info_err(&broken("cut.mcap", &bytes[..chunk + 1000]), &[]);
    assert!(err.contains(&format!("byte {chunk}: ")) && err.contains("truncated"), "{err}");
    // Cut after the data: no footer.
    let err = info_err(&broken("no-footer.mcap", &bytes[..stats]), &[]);
    assert!(err.contains(&format!("byte {stats}: ")) && err.contains("footer"), "{err}");
    // A statistics record that counts one message more than the file holds.
    let mut more = bytes.clone();
    let count_at = stats + 9;
    let n = u64::from_le_bytes(more[count_at..count_at + 8].try_into().unwrap());
    more[count_at..count_at + 8].copy_from_slice(&(n + 1).to_le_bytes());
    let err = info_err(&broken("stats.mcap", &more), &[]);
    assert!(err.contains(&format!("counts {} messages; the file holds {n}", n + 1)), "{err}");
    // The first message's encapsulation says big-endian CDR.
    let mut be = bytes.clone();
    let records_at = chunk + 9 + 8 + 8 + 8 + 4 + 4 + 8; // the chunk's records (no compression name)
    let mut first_message = records_at;
    while be[first_message] != 0x05 {
        first_message += 9 + u64::from_le_bytes(be[first_message + 1..first_message + 9].try_into().unwrap()) as usize;
    }
    let cdr = first_message + 9 + 2 + 4 + 8 + 8;
    assert_eq!(&be[cdr..cdr + 2], &[0x00, 0x01]);
    be[cdr + 1] = 0x00;
    let err = info_err(&broken("big-endian.mcap", &be), &[]);
    let inner = first_message - records_at;
    assert!(err.contains(&format!("byte {chunk}: chunk: uncompressed byte {inner}: message 1 ")), "{err}");
    assert!(err.contains("big-endian"), "{err}");
    // Not an MCAP file at all, and a topic of the wrong type.
    let err = info_err(&broken("not.mcap", b"hello world"), &[]);
    assert!(err.contains("byte 0") && err.contains("MCAP magic"), "{err}");
    let err = info_err(&ros2_bag("mit-csail", "mcap"), &["--scan-topic", "/odom"]);
    assert!(err.contains("wrong message type") && err.contains("nav_msgs/msg/Odometry"), "{err}");
    let err = info_err(&ros2_bag("mit-csail", "mcap"), &["--odom-topic", "/wheel"]);
    assert!(err.contains("\"/wheel\" is not in the bag"), "{err}");
}

/// The MCAP file with each chunk's records recompressed as one LZ4 frame (compression "lz4"),
/// `uncompressed_size` as given by `declared(true size)`; the summary's offsets are left stale
/// (the reader streams and does not seek).
fn with_lz4_chunks(bytes: &[u8], declared: impl Fn(u64) -> u64) -> Vec<u8> {
    let mut out = bytes[..8].to_vec();
    for (pos, opcode, len) in records(bytes) {
        let body = &bytes[pos + 9..pos + 9 + len];
        if opcode != 0x06 {
            out.extend_from_slice(&bytes[pos..pos + 9 + len]);
            continue;
        }
        let size = u64::from_le_bytes(body[16..24].try_into().unwrap());
        assert_eq!(&body[28..32], &[0, 0, 0, 0], "an uncompressed chunk");
        let records = &body[40..];
        assert_eq!(records.len() as u64, size);
        let mut enc = lz4_flex::frame::FrameEncoder::new(Vec::new());
        std::io::Write::write_all(&mut enc, records).unwrap();
        let packed = enc.finish().unwrap();
        let mut chunk = body[..16].to_vec();
        chunk.extend(declared(size).to_le_bytes());
        chunk.extend(0u32.to_le_bytes()); // no CRC
        chunk.extend(3u32.to_le_bytes());
        chunk.extend(b"lz4");
        chunk.extend((packed.len() as u64).to_le_bytes());
        chunk.extend(&packed);
        out.push(0x06);
        out.extend((chunk.len() as u64).to_le_bytes());
        out.extend(chunk);
    }
    out.extend_from_slice(&bytes[bytes.len() - 8..]);
    out
}

#[test]
fn lz4_chunks_read_as_the_uncompressed_ones_and_a_bomb_is_refused() {
    let bytes = std::fs::read(ros2_bag("mit-csail", "mcap").join("mit-csail-mcap.mcap")).unwrap();
    let lz4 = broken("lz4.mcap", &with_lz4_chunks(&bytes, |n| n));
    assert!(std::fs::metadata(&lz4).unwrap().len() < bytes.len() as u64 / 2, "the chunks are compressed");
    assert_eq!(info_json(&lz4), info_json(&ros1_bag("mit-csail")));
    // Each chunk declares 1000 bytes and inflates to a megabyte: refused after 1001 bytes.
    let bomb = broken("lz4-bomb.mcap", &with_lz4_chunks(&bytes, |_| 1000));
    let err = info_err(&bomb, &[]);
    assert!(err.contains("corrupt lz4 data: decompresses to 1001+ bytes, the header says 1000"), "{err}");
}

#[test]
fn mutated_mcap_files_never_panic_and_every_error_names_the_file() {
    use slamcorr_io::log::{bag::BagTopics, mcap::McapLog};
    let bytes = std::fs::read(ros2_bag("mit-csail", "mcap-zstd").join("mit-csail-mcap-zstd.mcap")).unwrap();
    let recs = records(&bytes);
    // Fibonacci hashing of a counter: a fixed, well-spread sequence of positions and values.
    let mut k = 20261218u64;
    let mut below = |n: usize| {
        k += 1;
        (k.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 17) as usize % n
    };
    let (mut ok, mut errors) = (0, 0);
    for i in 0..400 {
        let mut m = bytes.clone();
        // Half the mutations hit the record heads (opcodes and lengths), half any byte; some cut.
        for _ in 0..1 + below(4) {
            let at = if i % 2 == 0 { recs[below(recs.len())].0 + below(9) } else { below(m.len()) };
            m[at] = below(256) as u8;
        }
        if i % 10 == 0 {
            m.truncate(below(m.len()));
        }
        let result = McapLog::from_reader(&m[..], Path::new("m.mcap"), m.len() as u64, &BagTopics::default())
            .and_then(|log| log.collect::<Result<Vec<_>, _>>());
        match result {
            Ok(_) => ok += 1,
            Err(e) => {
                assert!(e.to_string().starts_with("m.mcap: "), "{e}");
                errors += 1;
            }
        }
    }
    assert!(errors > ok, "{errors} errors, {ok} accepted");
}
