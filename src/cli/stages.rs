//! Wall time and peak memory per pipeline stage, for `atoll bench` and `-v` timings.
//!
//! Peak memory is the process's peak resident set (`VmHWM` in `/proc/self/status`), reset at
//! the start of every stage by writing `5` to `/proc/self/clear_refs` (Linux 4.0 and later).
//! Elsewhere, or where the reset is refused, peaks are not reported.

use std::sync::Mutex;
use std::time::Instant;

/// One finished stage.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StageRecord {
    /// Stage name (`read`, `align`, `vote`, `grid`, `contour`, `products`).
    pub name: String,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Peak resident memory during the stage, bytes, where the platform tells.
    pub peak_rss_bytes: Option<u64>,
}

/// Times consecutive stages; shared by reference with the code that runs them.
#[derive(Debug, Default)]
pub struct StageClock {
    state: Mutex<ClockState>,
}

#[derive(Debug, Default)]
struct ClockState {
    current: Option<(String, Instant, bool)>,
    done: Vec<StageRecord>,
}

impl StageClock {
    /// Ends the current stage, if any, and starts `name` (nothing happens when `name` is
    /// already the current stage).
    pub fn start(&self, name: &str) {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if st.current.as_ref().is_some_and(|(n, _, _)| n == name) {
            return;
        }
        end_current(&mut st);
        let reset = reset_peak_rss();
        st.current = Some((name.to_string(), Instant::now(), reset));
    }

    /// Ends the current stage and returns every stage in order.
    pub fn finish(&self) -> Vec<StageRecord> {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        end_current(&mut st);
        std::mem::take(&mut st.done)
    }
}

fn end_current(st: &mut ClockState) {
    if let Some((name, t, reset)) = st.current.take() {
        st.done.push(StageRecord {
            name,
            seconds: t.elapsed().as_secs_f64(),
            peak_rss_bytes: if reset { peak_rss_bytes() } else { None },
        });
    }
}

/// Resets the kernel's peak-RSS counter of this process to its current RSS.
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The process's peak resident set since the last reset, bytes.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
