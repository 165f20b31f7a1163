//! The job runner of the study: `n` independent jobs on up to `jobs` threads, the first error
//! wins and stops the others from starting new work. Results never depend on `jobs` (each job
//! writes its own outputs).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use crate::Result;

/// Runs `work(i)` for `i` in `0..n` on `jobs` threads; returns the first error.
pub fn parallel(n: usize, jobs: usize, work: &(dyn Fn(usize) -> Result<()> + Sync)) -> Result<()> {
    let next = AtomicUsize::new(0);
    let failure: Mutex<Option<crate::Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, n.max(1)) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= n || failure.lock().map(|f| f.is_some()).unwrap_or(true) {
                    break;
                }
                if let Err(e) = work(i) {
                    if let Ok(mut f) = failure.lock() {
                        f.get_or_insert(e);
                    }
                }
            });
        }
    });
    match failure.into_inner().ok().flatten() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    #[test]
    fn every_job_runs_once_and_the_first_error_is_returned() {
        let sum = AtomicU64::new(0);
        parallel(100, 3, &|i| {
            sum.fetch_add(i as u64 + 1, Ordering::SeqCst);
            Ok(())
        })
        .unwrap();
        assert_eq!(sum.into_inner(), 5050);
        let err = parallel(10, 2, &|i| if i == 4 { Err(crate::Error::BadInput(format!("job {i}"))) } else { Ok(()) });
        assert_eq!(err.unwrap_err().to_string(), "job 4");
        parallel(0, 4, &|_| unreachable!()).unwrap();
    }
}
