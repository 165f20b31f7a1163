use slamcorr_sim::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let world: WorldKind = args[1].parse().unwrap();
    let sensor: SensorPreset = args[2].parse().unwrap();
    let len: f64 = args[3].parse().unwrap();
    let frames_max: usize = args[4].parse().unwrap();
    let spec = TrackSpec::new("peek", world, sensor, len, 7, None).unwrap();
    let t = std::time::Instant::now();
    let mut sim = Simulation::new(&spec).unwrap();
    println!("setup {:?} meta {:?}", t.elapsed(), sim.meta);
    let gt = sim.groundtruth();
    let png = render_png(&sim.world, &gt, 1400).unwrap();
    std::fs::write(format!("/tmp/peek-{}.png", world.name()), png).unwrap();
    let n = sim.frames().min(frames_max);
    let t = std::time::Instant::now();
    let mut hits = 0usize; let mut maxr = 0usize; let mut nan = 0usize; let mut tot=0usize;
    for k in 0..n { let s = sim.scan(k); for &r in &s.ranges_m { tot+=1; if r.is_nan() {nan+=1} else if r >= s.range_max_m {maxr+=1} else {hits+=1} } }
    let el = t.elapsed().as_secs_f64();
    println!("{n} scans in {el:.3}s = {:.1} scans/s; hits {:.3} max {:.3} nan {:.3}", n as f64/el, hits as f64/tot as f64, maxr as f64/tot as f64, nan as f64/tot as f64);
    // dump one scan as xy for viewing
    let s = sim.scan(n.min(sim.frames()-1));
    let pts: Vec<String> = s.hits_in_robot().map(|p| format!("{:.2} {:.2}", p[0], p[1])).collect();
    std::fs::write("/tmp/peek-scan.txt", pts.join("\n")).unwrap();
}
