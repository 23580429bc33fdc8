//! The calling thread's CPU time, for what a whole planner cycle costs: the solve times the
//! planners report leave out their own work around the solves (the guide's path search, the
//! plan's evaluation), and a wall clock around the call would also count the time the
//! operating system gives to other threads. (On a virtual machine the time the hypervisor
//! takes still counts: the guest cannot see it.)

/// CPU time consumed so far by the calling thread (s), `None` where the platform has no such clock.
pub fn thread_cpu_time() -> Option<f64> {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: `ts` is a valid, writable timespec; the call only writes it.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
    }
    #[cfg(not(unix))]
    {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::thread_cpu_time;
    use std::time::{Duration, Instant};

    #[test]
    fn the_thread_clock_advances_with_work_and_not_with_sleep() {
        let start = thread_cpu_time().expect("unix has a thread CPU clock");
        // busy work until the clock has advanced 2 ms (a clock that never advances fails here)
        let wall = Instant::now();
        let mut x = 1.0f64;
        while thread_cpu_time().unwrap() - start < 2e-3 {
            for _ in 0..1000 {
                x = (x * 1.000001).sqrt() + 1e-9;
            }
            assert!(wall.elapsed() < Duration::from_secs(10), "the thread CPU clock did not advance");
        }
        assert!(x.is_finite());
        // a sleeping thread uses (almost) no CPU: a wall clock would advance by the full 200 ms
        let before = thread_cpu_time().unwrap();
        std::thread::sleep(Duration::from_millis(200));
        let slept = thread_cpu_time().unwrap() - before;
        assert!((0.0..0.1).contains(&slept), "{slept} s of CPU while sleeping");
    }
}
