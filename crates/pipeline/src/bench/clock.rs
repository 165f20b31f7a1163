//! What the benches time with: the CPU time of the calling thread, medians.

/// CPU time this thread has run, seconds (first field of `/proc/thread-self/schedstat`, ns;
/// Linux). Other processes sharing the cores do not inflate it.
pub fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse::<f64>().ok().map(|ns| ns * 1e-9)
}

/// The median (upper middle for an even count) of `v`; NaN for none.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}
