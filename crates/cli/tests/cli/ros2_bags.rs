//! ROS 2 bags in MCAP and SQLite storage against the ROS1 bags they come from: the four real
//! Freiburg bags are converted by the independent `rosbags` library (`bench/ros2_fixtures.sh`,
//! which makes its own venv; cached in `target/ros2-fixtures/`; the messages in the source's file
//! order), to MCAP with uncompressed chunks, to SQLite (`.db3`) and, for mit-csail, to MCAP with
//! zstd chunks. `info` must count what rosbags' `metadata.yaml` counts (and the numbers of the
//! ROS1 bags), the stream of records must equal the ROS1 reader's record by record, `slam` must
//! write the same bytes, and broken files must be refused with exit code 2 naming the file and
//! the byte (MCAP) or the message row (SQLite).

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
    let p = crate::pinned_figures::shared_data().join(format!("freiburg/bags/{name}.orig.bag"));
    assert!(p.is_file(), "shared data missing: {}", p.display());
    p
}

/// The converted bags, made once per test binary: `target/ros2-fixtures/NAME-STYLE/`.
fn fixtures() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let out = repo().join("target/ros2-fixtures");
        let bags: Vec<PathBuf> = BAGS.iter().map(|(n, ..)| ros1_bag(n)).collect();
        for (style, bags) in [("mcap", &bags[..]), ("sqlite3", &bags[..]), ("mcap-zstd", &bags[..1])] {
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
        let ros1_info = info_json(&ros1_bag(name));
        for style in ["mcap", "sqlite3"] {
            let ros2 = ros2_bag(name, style);
            assert_eq!(metadata_count(&ros2, "/scan"), scans, "{name}-{style}");
            assert_eq!(metadata_count(&ros2, "/odom"), odometry, "{name}-{style}");
            let ros2_info = info_json(&ros2);
            assert_eq!(field(&ros2_info, "scans"), scans, "{name}-{style}");
            assert_eq!(field(&ros2_info, "odometry"), odometry, "{name}-{style}");
            assert_eq!(ros2_info, ros1_info, "{name}-{style}: info of the ROS 2 bag differs from the ROS1 bag's");
        }
    }
    let zstd = ros2_bag("mit-csail", "mcap-zstd");
    assert_eq!(info_json(&zstd), info_json(&ros1_bag("mit-csail")));
}

#[test]
fn every_record_equals_the_ros1_readers() {
    let mut cases: Vec<(String, PathBuf, LogFormat)> = Vec::new();
    for (n, ..) in BAGS {
        cases.push((n.to_string(), ros2_bag(n, "mcap"), LogFormat::Ros2Mcap));
        cases.push((n.to_string(), ros2_bag(n, "sqlite3"), LogFormat::Ros2Sqlite));
    }
    cases.push(("mit-csail".into(), ros2_bag("mit-csail", "mcap-zstd"), LogFormat::Ros2Mcap));
    // The storage file itself, not only its rosbag2 directory.
    cases.push(("aces".into(), ros2_bag("aces", "mcap").join("aces-mcap.mcap"), LogFormat::Ros2Mcap));
    cases.push(("aces".into(), ros2_bag("aces", "sqlite3").join("aces-sqlite3.db3"), LogFormat::Ros2Sqlite));
    for (name, ros2, format) in cases {
        assert_eq!(LogFormat::detect(&ros2).unwrap(), format, "{}", ros2.display());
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
        for (tag, log) in
            [("ros1", ros1_bag(name)), ("mcap", ros2_bag(name, "mcap")), ("sqlite3", ros2_bag(name, "sqlite3"))]
        {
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
            assert!(a.len() > 1000, "{name}: {file} has {} bytes", a.len());
            for ros2 in &outputs[1..] {
                let b = std::fs::read(ros2.join(file)).unwrap();
                assert!(a == b, "{name}: {file} differs between the ROS1 bag and {}", ros2.display());
            }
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

/// Every file of a directory and its bytes.
fn files_of(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    files.sort();
    files
}

/// A copy of the mit-csail SQLite bag (the `.db3` only) in its own directory, changed by `sql`.
fn db3_copy(name: &str, sql: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slamcorr-db3-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let db = dir.join(format!("{name}.db3"));
    std::fs::copy(ros2_bag("mit-csail", "sqlite3").join("mit-csail-sqlite3.db3"), &db).unwrap();
    rusqlite::Connection::open(&db).unwrap().execute_batch(sql).unwrap();
    db
}

#[test]
fn reading_an_sqlite_bag_leaves_its_directory_unchanged() {
    // The bag in WAL mode (the header says so; the WAL is checkpointed and gone): a read-only
    // open that is not immutable creates -wal and -shm files beside it.
    let db = db3_copy("wal-mode", "PRAGMA journal_mode = WAL;");
    std::fs::copy(ros2_bag("mit-csail", "sqlite3").join("metadata.yaml"), db.with_file_name("metadata.yaml")).unwrap();
    let dir = db.parent().unwrap().to_path_buf();
    assert_eq!(std::fs::read(&db).unwrap()[18..20], [2, 2], "the copy is in WAL mode");
    let before = files_of(&dir);
    assert_eq!(before.len(), 2);
    assert_eq!(info_json(&dir), info_json(&ros1_bag("mit-csail")));
    let out = std::env::temp_dir().join(format!("slamcorr-db3-{}-out.log", std::process::id()));
    let (code, _, err) = run(&["convert".as_ref(), "--in".as_ref(), db.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert_eq!(code, 0, "{err}");
    let _ = std::fs::remove_file(&out);
    let after = files_of(&dir);
    assert_eq!(before.iter().map(|f| &f.0).collect::<Vec<_>>(), after.iter().map(|f| &f.0).collect::<Vec<_>>());
    assert!(before == after, "a file of {} changed", dir.display());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn broken_sqlite_bags_exit_2_naming_the_file_and_the_row() {
    let good = ros2_bag("mit-csail", "sqlite3").join("mit-csail-sqlite3.db3");
    let bytes = std::fs::read(&good).unwrap();
    let len = bytes.len();
    // Cut in the middle: the header's page count says how long it was.
    let err = info_err(&broken("cut.db3", &bytes[..len / 2]), &[]);
    assert!(err.contains(&format!("the file ends at {}: the file is truncated", len / 2)), "{err}");
    assert!(err.contains(&format!("({len} bytes)")), "{err}");
    // Not a database, with the .db3 name and inside a rosbag2 directory.
    let err = info_err(&broken("not.db3", b"hello world, not SQLite"), &[]);
    assert!(err.contains("byte 0") && err.contains("not an SQLite database"), "{err}");
    let dir = broken("not.db3", b"x").with_file_name("dir");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("metadata.yaml"), "rosbag2_bagfile_information:\n").unwrap();
    std::fs::write(dir.join("bag.db3"), b"SQLite format 2\0 no").unwrap();
    let err = info_err(&dir.join("bag.db3"), &[]);
    assert!(err.contains("not an SQLite database"), "{err}");
    let err = info_err(&dir, &[]);
    assert!(err.contains("bag.db3") && err.contains("not an SQLite database"), "{err}");

    let db = db3_copy("no-messages", "ALTER TABLE messages RENAME TO msgs;");
    let err = info_err(&db, &[]);
    assert!(err.contains("no table messages: not a rosbag2 SQLite bag"), "{err}");
    let db = db3_copy("no-data", "ALTER TABLE messages RENAME COLUMN data TO payload;");
    let err = info_err(&db, &[]);
    assert!(err.contains("table messages has no column data (columns: id, topic_id, timestamp, payload)"), "{err}");
    let db = db3_copy(
        "text-data",
        "CREATE TABLE m2(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data TEXT);
         INSERT INTO m2 SELECT * FROM messages; DROP TABLE messages; ALTER TABLE m2 RENAME TO messages;",
    );
    let err = info_err(&db, &[]);
    assert!(err.contains("column messages.data is declared \"TEXT\", expected BLOB"), "{err}");
    // A row whose value has another type than its column's.
    let db = db3_copy("text-row", "UPDATE messages SET data = 'not a blob' WHERE id = 7;");
    let err = info_err(&db, &[]);
    assert!(err.contains("table messages, message id 7: data is TEXT, expected a BLOB"), "{err}");
    let db = db3_copy("topic-row", "UPDATE messages SET topic_id = 99 WHERE id = 9;");
    let err = info_err(&db, &[]);
    assert!(err.contains("message id 9: topic_id 99 is not in table topics"), "{err}");
    let db = db3_copy("topic-type", "UPDATE topics SET type = 'std_msgs/msg/String' WHERE name = '/scan';");
    let err = info_err(&db, &["--scan-topic", "/scan"]);
    assert!(
        err.contains("table topics, row id 4: wrong message type: topic \"/scan\" is std_msgs/msg/String"),
        "{err}"
    );
    // Bad CDR: the first scan says big-endian; another scan is cut inside its ranges.
    let conn = rusqlite::Connection::open(&good).unwrap();
    let scan_ids: Vec<i64> = conn
        .prepare("SELECT messages.id FROM messages JOIN topics ON topics.id = topic_id WHERE name = '/scan' ORDER BY messages.id LIMIT 2")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    drop(conn);
    let db = db3_copy(
        "big-endian",
        &format!("UPDATE messages SET data = CAST(X'00000000' || substr(data, 5) AS BLOB) WHERE id = {};", scan_ids[0]),
    );
    let err = info_err(&db, &[]);
    assert!(
        err.contains(&format!("message id {}: on \"/scan\": byte 0 of the message: big-endian", scan_ids[0])),
        "{err}"
    );
    let db =
        db3_copy("cut-cdr", &format!("UPDATE messages SET data = substr(data, 1, 200) WHERE id = {};", scan_ids[1]));
    let err = info_err(&db, &[]);
    assert!(err.contains(&format!("message id {}: on \"/scan\": byte ", scan_ids[1])), "{err}");
    assert!(err.contains("message ends inside ranges"), "{err}");
}

#[test]
fn an_sqlite_bag_with_a_write_ahead_log_is_refused() {
    // A writer holds the database open in WAL mode with a change not yet checkpointed.
    let db = db3_copy("wal", "PRAGMA journal_mode = WAL;");
    let writer = rusqlite::Connection::open(&db).unwrap();
    writer.execute_batch("PRAGMA wal_autocheckpoint = 0; DELETE FROM messages WHERE id > 100;").unwrap();
    let wal = db.with_file_name("wal.db3-wal");
    assert!(std::fs::metadata(&wal).unwrap().len() > 0);
    let err = info_err(&db, &[]);
    assert!(err.contains(&format!("{} (", wal.display())) && err.contains("write-ahead log"), "{err}");
    drop(writer);
    assert!(!wal.exists(), "closing the writer checkpoints and removes the WAL");
    let scans: u64 = rusqlite::Connection::open(&db)
        .unwrap()
        .query_row("SELECT count(*) FROM messages JOIN topics ON topics.id = topic_id WHERE name = '/scan'", [], |r| {
            r.get(0)
        })
        .unwrap();
    assert!(scans > 0 && scans < 1988, "{scans}");
    assert_eq!(field(&info_json(&db), "scans"), scans);
}

/// A KITTI raw drive and its PointCloud2 bags (MCAP, SQLite) written by rosbags. The raw sample
/// `kitti/raw_2011_09_26_drive_0001` holds the sweep stamps but no `.bin` sweeps, so the drive
/// is its `velodyne_points/timestamps*.txt` with the six real HDL-64 sweeps of `kitti/velodyne/`
/// as `velodyne_points/data/0000000000.bin …`: (drive, [mcap bag, sqlite bag]).
fn kitti_drive_and_bags() -> (PathBuf, [PathBuf; 2]) {
    let shared = crate::pinned_figures::shared_data().join("kitti");
    let raw = shared.join("raw_2011_09_26_drive_0001/velodyne_points");
    assert!(raw.is_dir(), "shared data missing: {}", raw.display());
    let drive = repo().join("target/kitti-drive/drive_0001");
    if !drive.is_dir() {
        let tmp = drive.with_extension(format!("tmp{}", std::process::id()));
        std::fs::create_dir_all(tmp.join("velodyne_points/data")).unwrap();
        for f in ["timestamps.txt", "timestamps_start.txt", "timestamps_end.txt"] {
            std::fs::copy(raw.join(f), tmp.join("velodyne_points").join(f)).unwrap();
        }
        for i in 0..6 {
            let src = shared.join(format!("velodyne/{i:06}.bin"));
            assert!(src.is_file(), "shared data missing: {}", src.display());
            std::fs::copy(src, tmp.join(format!("velodyne_points/data/{i:010}.bin"))).unwrap();
        }
        std::fs::rename(&tmp, &drive).unwrap();
    }
    let out = repo().join("target/ros2-fixtures");
    for style in ["kitti-mcap", "kitti-sqlite3"] {
        let o = Command::new("bash")
            .arg(repo().join("bench/ros2_fixtures.sh"))
            .args([out.as_os_str(), style.as_ref(), drive.as_os_str()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    }
    (drive, [out.join("drive_0001-kitti-mcap"), out.join("drive_0001-kitti-sqlite3")])
}

#[test]
fn point_cloud_bags_convert_and_slam_to_the_bytes_of_the_kitti_drive() {
    let (drive, bags) = kitti_drive_and_bags();
    let tmp = std::env::temp_dir().join(format!("slamcorr-ros2-cloud-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let cloud = ["--cloud-topic", "/velodyne_points"];
    let mut outputs = Vec::new();
    for (tag, input, extra) in
        [("drive", &drive, &[][..]), ("mcap", &bags[0], &cloud[..]), ("sqlite3", &bags[1], &cloud[..])]
    {
        let carmen = tmp.join(format!("{tag}.log"));
        let mut args: Vec<&std::ffi::OsStr> =
            vec!["convert".as_ref(), "--in".as_ref(), input.as_os_str(), "--out".as_ref(), carmen.as_os_str()];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        let (code, out, err) = run(&args);
        assert_eq!(code, 0, "{tag}: {err}");
        assert!(out.contains(": 6 scans, 0 odometry, 0 ground truth"), "{tag}: {out}");
        let slam = tmp.join(format!("{tag}-slam"));
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "slam".as_ref(),
            "--quiet".as_ref(),
            "--log".as_ref(),
            input.as_os_str(),
            "--out".as_ref(),
            slam.as_os_str(),
        ];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        let (code, _, err) = run(&args);
        assert_eq!(code, 0, "{tag}: {err}");
        outputs.push((carmen, slam));
    }
    let carmen = std::fs::read(&outputs[0].0).unwrap();
    assert!(carmen.len() > 6 * 4000, "{} bytes", carmen.len());
    for (carmen_b, slam_b) in &outputs[1..] {
        assert!(carmen == std::fs::read(carmen_b).unwrap(), "{} differs from the drive's", carmen_b.display());
        for file in ["trajectory.tum", "likelihoods.npy"] {
            let a = std::fs::read(outputs[0].1.join(file)).unwrap();
            assert!(a == std::fs::read(slam_b.join(file)).unwrap(), "{}: {file} differs", slam_b.display());
        }
    }
    // Without the topic the bag holds no scan; the topic of another type is refused.
    let err = info_err(&bags[1], &[]);
    assert!(err.contains("no scans"), "{err}");
    let err = info_err(&bags[0], &["--cloud-topic", "/scan"]);
    assert!(err.contains("\"/scan\" is not in the bag"), "{err}");
    let err = info_err(&ros1_bag("mit-csail"), &["--cloud-topic", "/scan"]);
    assert!(err.contains("only ROS 2 bags are read for point clouds"), "{err}");
    let err = info_err(&ros2_bag("mit-csail", "sqlite3"), &["--cloud-topic", "/scan"]);
    assert!(
        err.contains(
            "wrong message type: topic \"/scan\" is sensor_msgs/msg/LaserScan, expected sensor_msgs/msg/PointCloud2"
        ),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&tmp);
}
