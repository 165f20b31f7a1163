//! `slamcorr info LOG [--json OUT]`: what a laser log holds, like `rosbag info`.

use anyhow::Result;
use slamcorr_io::log::bag::BagTopics;
use slamcorr_io::log::carmen::{CarmenOdometry, CarmenOptions};
use slamcorr_io::{LaserLog, LogOptions, LogSummary};
use std::path::PathBuf;

/// Options shared by the commands that read a laser log.
#[derive(clap::Args, Debug, Clone)]
pub struct LogInputArgs {
    /// Bag topic (ROS1 or ROS 2) of the scans (sensor_msgs/LaserScan); default: every LaserScan topic.
    #[arg(long)]
    pub scan_topic: Option<String>,
    /// Bag topic of the odometry (nav_msgs/Odometry); default: every Odometry topic.
    #[arg(long)]
    pub odom_topic: Option<String>,
    /// Bag topic (nav_msgs/Odometry) read as ground truth.
    #[arg(long)]
    pub ground_truth_topic: Option<String>,
    /// ROS 2 bag topic of sensor_msgs/msg/PointCloud2 clouds, cut into 2D scans as KITTI raw
    /// Velodyne sweeps are (then LaserScan topics are read only when --scan-topic names one).
    #[arg(long)]
    pub cloud_topic: Option<String>,
    /// CARMEN odometry: the ODOM lines, the pose embedded in the laser lines, or auto (ODOM
    /// lines when the log has any).
    #[arg(long, value_enum, default_value_t = CarmenOdom::Auto)]
    pub carmen_odometry: CarmenOdom,
}

#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum CarmenOdom {
    Auto,
    Odom,
    Embedded,
}

impl LogInputArgs {
    pub fn options(&self) -> LogOptions {
        LogOptions {
            bag: BagTopics {
                scan: self.scan_topic.clone(),
                odometry: self.odom_topic.clone(),
                ground_truth: self.ground_truth_topic.clone(),
                cloud: self.cloud_topic.clone(),
            },
            carmen: CarmenOptions {
                odometry: match self.carmen_odometry {
                    CarmenOdom::Auto => CarmenOdometry::Auto,
                    CarmenOdom::Odom => CarmenOdometry::OdomLines,
                    CarmenOdom::Embedded => CarmenOdometry::Embedded,
                },
                ..CarmenOptions::default()
            },
            kitti: Default::default(),
        }
    }
}

#[derive(clap::Args, Debug, Clone)]
pub struct InfoArgs {
    /// The log: a ROS1 bag, a ROS 2 bag (`.mcap`, `.db3` or a rosbag2 directory in MCAP or SQLite storage), a CARMEN
    /// log (plain or gzip), a KITTI raw drive directory or Velodyne `.bin`.
    pub log: PathBuf,
    /// Also write the summary as JSON to this file (`-` for standard output).
    #[arg(long, value_name = "OUT")]
    pub json: Option<PathBuf>,
    #[command(flatten)]
    pub input: LogInputArgs,
}

pub fn run(args: &InfoArgs) -> Result<()> {
    crate::input::refuse_overwrite(&[args.json.as_deref()], &[Some(&args.log)])?;
    let log = LaserLog::open(&args.log, &args.input.options())?;
    let s = LogSummary::of(log)?;
    let json = serde_json::to_string_pretty(&s)? + "\n";
    match args.json.as_deref() {
        Some(p) if p.as_os_str() == "-" => {
            print!("{json}");
            return Ok(());
        }
        Some(p) => slamcorr_io::write_bytes_atomic(p, json.as_bytes())?,
        None => {}
    }
    println!("path:          {}", s.file);
    println!("format:        {}", s.format);
    println!("duration:      {:.1} s ({:.6} .. {:.6})", s.duration_s, s.t_start, s.t_end);
    println!("scans:         {} ({:.2} Hz)", s.scans, s.scan_rate_hz);
    println!("beams:         {} .. {}", s.beams_min, s.beams_max);
    println!("angles:        {:.2} .. {:.2} deg", s.angle_min_deg, s.angle_max_deg);
    println!("odometry:      {}", s.odometry);
    println!("ground truth:  {}", s.ground_truth);
    println!(
        "backward steps: scans {}, odometry {}, ground truth {}",
        s.backward_steps, s.odometry_backward_steps, s.ground_truth_backward_steps
    );
    Ok(())
}
