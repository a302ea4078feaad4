//! Render progress on standard error: indicatif's bar on a terminal; anywhere else (a render
//! farm's log, a pipe, a file) plain lines at a steady interval. indicatif draws nothing off a
//! terminal, and a bar redrawn with carriage returns would be noise in a log, so without the
//! lines a farm log showed nothing between the cache reports and the summary.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A progress line at least every tenth of the rows...
const LINE_STEPS: u64 = 10;

/// ...and sooner when this long has passed since the last one (a line is written when a row
/// finishes, so a slow row delays it).
const LINE_INTERVAL: Duration = Duration::from_secs(10);

/// How a render reports the rows it has finished.
pub enum RenderProgress {
    /// `-q`: nothing.
    Hidden,
    /// Standard error is a terminal: a bar redrawn in place.
    Bar(ProgressBar),
    /// Standard error is not a terminal: one line now and then.
    Lines(Lines),
}

impl RenderProgress {
    /// The progress of a render of `rows` rows: hidden when `quiet`, else a bar or lines as
    /// standard error is a terminal or not.
    pub fn new(rows: u64, quiet: bool) -> Self {
        if quiet {
            RenderProgress::Hidden
        } else if std::io::stderr().is_terminal() {
            let b = ProgressBar::with_draw_target(Some(rows), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template(
                    "{spinner} rendering [{bar:40}] {percent:>3}% rows {pos}/{len}, {elapsed} elapsed, ~{eta} left",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            RenderProgress::Bar(b)
        } else {
            RenderProgress::Lines(Lines::new(rows, Instant::now()))
        }
    }

    /// `done` rows are finished (called from the render's worker threads).
    pub fn rows_done(&self, done: u64) {
        match self {
            RenderProgress::Hidden => {}
            RenderProgress::Bar(b) => b.set_position(done),
            RenderProgress::Lines(l) => l.rows_done(done, Instant::now()),
        }
    }

    /// The render is over: the bar is cleared (the summary line replaces it).
    pub fn finish(&self) {
        if let RenderProgress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}

/// Plain progress lines, each written to standard error by the worker that finished the row.
pub struct Lines {
    rows: u64,
    start: Instant,
    state: Mutex<LineState>,
}

/// What the last line reported.
#[derive(Debug)]
struct LineState {
    /// Rows done at the last line.
    done: u64,
    /// Tenths of the rows done at the last line.
    step: u64,
    /// When the last line was written (the start before the first).
    at: Instant,
}

impl Lines {
    /// Lines for a render of `rows` rows that starts at `start`.
    pub fn new(rows: u64, start: Instant) -> Self {
        Lines {
            rows: rows.max(1),
            start,
            state: Mutex::new(LineState {
                done: 0,
                step: 0,
                at: start,
            }),
        }
    }

    fn rows_done(&self, done: u64, now: Instant) {
        // Printed under the lock, so that lines from different workers come in order.
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(line) = self.next_line(&mut state, done, now) {
            errln!("{line}");
        }
    }

    /// The line to write now that `done` rows are finished, if one is due: at each new tenth
    /// of the rows, or when [`LINE_INTERVAL`] has passed since the last line. Counts that
    /// arrive late from another worker (not above the last line's) write nothing.
    fn next_line(&self, state: &mut LineState, done: u64, now: Instant) -> Option<String> {
        if done <= state.done {
            return None;
        }
        let step = done.min(self.rows) * LINE_STEPS / self.rows;
        if step <= state.step && now.saturating_duration_since(state.at) < LINE_INTERVAL {
            return None;
        }
        *state = LineState { done, step, at: now };
        Some(line(done, self.rows, now.saturating_duration_since(self.start)))
    }
}

/// `rendering: rows 6/12 (50%), 1.2 s elapsed, ~1.2 s left`: the remaining time assumes the
/// rows left take as long as the rows done.
pub fn line(done: u64, rows: u64, elapsed: Duration) -> String {
    let rows = rows.max(1);
    let done = done.min(rows);
    let left = if done == 0 {
        0.0
    } else {
        elapsed.as_secs_f64() * (rows - done) as f64 / done as f64
    };
    format!(
        "rendering: rows {done}/{rows} ({}%), {} elapsed, ~{} left",
        done * 100 / rows,
        duration(elapsed.as_secs_f64()),
        duration(left)
    )
}

/// `4.2 s`, `3 min 07 s`, `2 h 05 min`.
fn duration(secs: f64) -> String {
    if secs < 60.0 {
        format!("{secs:.1} s")
    } else if secs < 3600.0 {
        let s = secs as u64;
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        let m = secs as u64 / 60;
        format!("{} h {:02} min", m / 60, m % 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rows counts for which `lines` writes a line when rows finish in order, `dt` apart.
    fn lines_at(rows: u64, dt: Duration) -> Vec<u64> {
        let start = Instant::now();
        let lines = Lines::new(rows, start);
        let mut state = lines.state.lock().unwrap();
        let mut at = Vec::new();
        for done in 1..=rows {
            let now = start + dt * done as u32;
            if lines.next_line(&mut state, done, now).is_some() {
                at.push(done);
            }
        }
        at
    }

    #[test]
    fn a_fast_render_gets_one_line_per_tenth_of_its_rows() {
        assert_eq!(
            lines_at(100, Duration::from_millis(1)),
            (1..=10).map(|k| 10 * k).collect::<Vec<_>>()
        );
        // Fewer rows than tenths: a line per row that starts a new tenth.
        assert_eq!(lines_at(4, Duration::from_millis(1)), vec![1, 2, 3, 4]);
        assert_eq!(lines_at(1, Duration::ZERO), vec![1]);
    }

    #[test]
    fn a_slow_render_gets_a_line_at_least_every_interval() {
        // 1000 rows of 4 s: a tenth takes 400 s, so the interval (10 s) decides: every 3 rows.
        let at = lines_at(1000, Duration::from_secs(4));
        assert_eq!(&at[..3], &[3, 6, 9]);
        assert!(at.len() > 300, "{}", at.len());
    }

    #[test]
    fn a_late_count_from_another_worker_writes_nothing() {
        let start = Instant::now();
        let lines = Lines::new(10, start);
        let mut state = lines.state.lock().unwrap();
        assert!(lines.next_line(&mut state, 2, start).is_some());
        assert!(lines.next_line(&mut state, 1, start + LINE_INTERVAL * 2).is_none());
        assert!(lines.next_line(&mut state, 3, start).is_some());
    }

    #[test]
    fn a_line_gives_rows_percent_elapsed_and_remaining() {
        assert_eq!(
            line(6, 12, Duration::from_millis(1500)),
            "rendering: rows 6/12 (50%), 1.5 s elapsed, ~1.5 s left"
        );
        assert_eq!(
            line(1, 4, Duration::from_secs(75)),
            "rendering: rows 1/4 (25%), 1 min 15 s elapsed, ~3 min 45 s left"
        );
        assert_eq!(
            line(1, 2, Duration::from_secs(7500)),
            "rendering: rows 1/2 (50%), 2 h 05 min elapsed, ~2 h 05 min left"
        );
    }
}
