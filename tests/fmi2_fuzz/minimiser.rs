//! The minimiser: delta debugging over a failing sequence's call list.

use crate::calls::Rec;
use crate::harness::{run_in_child, Outcome, Plan, SharedMap};
use crate::target::Target;
use std::time::{Duration, Instant};

/// Delta debugging (complements only) over the call list: the smallest list found that still
/// fails the same way.
pub(crate) fn minimise(
    t: &Target,
    recs: Vec<Rec>,
    like: &Outcome,
    shared: &SharedMap,
    timeout: Duration,
) -> (Vec<Rec>, Outcome) {
    let mut best = (recs, like.clone());
    let mut n = 2usize;
    let started = Instant::now();
    let mut replays = 0;
    while best.0.len() >= 2 && replays < 600 && started.elapsed() < Duration::from_secs(120) {
        let len = best.0.len();
        let chunk = len.div_ceil(n);
        let mut reduced = false;
        let chunks = n;
        for i in 0..chunks {
            let (a, b) = (i * chunk, ((i + 1) * chunk).min(len));
            if a >= b {
                continue;
            }
            let candidate: Vec<Rec> = best.0[..a].iter().chain(&best.0[b..]).copied().collect();
            replays += 1;
            let o = run_in_child(t, &Plan::Replay(&candidate), shared, timeout);
            if o.same_kind(like) {
                best = (candidate, o);
                n = (n - 1).max(2);
                reduced = true;
                break;
            }
        }
        if !reduced {
            if n >= len {
                break;
            }
            n = (2 * n).min(len);
        }
    }
    best
}
