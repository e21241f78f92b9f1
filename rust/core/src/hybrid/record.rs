//! A generic observer that records a run: every accepted step end, every event, and the state at
//! requested sample times taken from the step interpolants (dense output, not nearest step).

use crate::hybrid::system::{Observer, State};

/// One logged event: time, label, state before and after the reset.
#[derive(Clone, Debug)]
pub struct EventRecord<const N: usize> {
    pub t: f64,
    pub label: &'static str,
    pub before: State<N>,
    pub after: State<N>,
}

/// Records step ends, events and dense samples.
#[derive(Clone, Debug, Default)]
pub struct Recorder<const N: usize> {
    /// Record every accepted step end (off: only events and samples are kept).
    pub keep_steps: bool,
    pub t: Vec<f64>,
    pub y: Vec<State<N>>,
    pub events: Vec<EventRecord<N>>,
    /// Requested sample times, increasing.
    sample_times: Vec<f64>,
    /// States at the sample times reached so far.
    pub samples: Vec<State<N>>,
}

impl<const N: usize> Recorder<N> {
    /// A recorder that keeps step ends, and samples at `sample_times` (must be increasing).
    pub fn new(keep_steps: bool, sample_times: Vec<f64>) -> Self {
        Recorder { keep_steps, t: Vec::new(), y: Vec::new(), events: Vec::new(), samples: Vec::with_capacity(sample_times.len()), sample_times }
    }

    /// Record the initial point.
    pub fn start(&mut self, t0: f64, y0: &State<N>) {
        if self.keep_steps {
            self.t.push(t0);
            self.y.push(*y0);
        }
        while self.samples.len() < self.sample_times.len() && self.sample_times[self.samples.len()] <= t0 {
            self.samples.push(*y0);
        }
    }

    /// Sample times not reached by the run (it ended before them) get the final state: the
    /// system is at rest or its run is over; the caller decides whether that is meaningful.
    pub fn finish(&mut self, y_end: &State<N>) {
        while self.samples.len() < self.sample_times.len() {
            self.samples.push(*y_end);
        }
    }
}

impl<const N: usize> Observer<N> for Recorder<N> {
    fn step(&mut self, t0: f64, t1: f64, dense: &dyn Fn(f64) -> State<N>) {
        while self.samples.len() < self.sample_times.len() {
            let ts = self.sample_times[self.samples.len()];
            if ts > t1 {
                break;
            }
            // ts < t0 can only happen for times at or before the start: take the step start.
            self.samples.push(dense(ts.max(t0)));
        }
        if self.keep_steps {
            self.t.push(t1);
            self.y.push(dense(t1));
        }
    }

    fn event(&mut self, t: f64, label: &'static str, before: &State<N>, after: &State<N>) {
        self.events.push(EventRecord { t, label, before: *before, after: *after });
        if self.keep_steps {
            // The reset is a jump: record the state after it at the same time.
            self.t.push(t);
            self.y.push(*after);
        }
    }
}
