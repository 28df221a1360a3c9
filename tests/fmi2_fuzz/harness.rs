//! Children: shared memory for the record, fork, time limit; a sequence generated or replayed
//! in a child, and its outcome.

use crate::calls::{Call, Rec};
use crate::executor::Exec;
use crate::generator::Rng;
use crate::oracle::{Fail, Rule};
use crate::target::Target;
use crate::MAX_CALLS;
use eha::rng::NormalRng;
use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// What a child leaves for its parent (an anonymous shared mapping, so it survives a crash).
#[repr(C)]
pub(crate) struct Shared {
    pub(crate) count: AtomicUsize,
    pub(crate) rule: AtomicU32,
    pub(crate) msg_len: AtomicUsize,
    pub(crate) msg: [u8; 4096],
    pub(crate) recs: [Rec; MAX_CALLS],
}

pub(crate) struct SharedMap(pub(crate) *mut Shared);

impl SharedMap {
    pub(crate) fn new() -> SharedMap {
        // SAFETY: an anonymous shared mapping of the struct's size; zeroed by the kernel, which is
        // a valid (empty) Shared.
        let p = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                std::mem::size_of::<Shared>(),
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED | libc::MAP_ANONYMOUS,
                -1,
                0,
            )
        };
        assert_ne!(p, libc::MAP_FAILED);
        SharedMap(p as *mut Shared)
    }
    pub(crate) fn get(&self) -> &Shared {
        // SAFETY: mapped for the life of self; atomics for the fields written concurrently.
        unsafe { &*self.0 }
    }
    pub(crate) fn recs(&self) -> Vec<Rec> {
        let n = self.get().count.load(Ordering::Acquire).min(MAX_CALLS);
        // SAFETY: the child wrote recs[..n] completely before publishing n (same binary, Copy data).
        (0..n)
            .map(|i| unsafe { std::ptr::read(std::ptr::addr_of!((*self.0).recs[i])) })
            .collect()
    }
    pub(crate) fn push(&self, rec: Rec) {
        let n = self.get().count.load(Ordering::Relaxed);
        if n < MAX_CALLS {
            // SAFETY: only the child writes, one record at a time, before publishing it.
            unsafe { std::ptr::write(std::ptr::addr_of_mut!((*self.0).recs[n]), rec) };
            self.get().count.store(n + 1, Ordering::Release);
        }
    }
    pub(crate) fn set_failure(&self, f: &Fail) {
        let bytes = f.msg.as_bytes();
        let n = bytes.len().min(4096);
        // SAFETY: only the child writes, before it exits.
        unsafe {
            std::ptr::copy_nonoverlapping(
                bytes.as_ptr(),
                std::ptr::addr_of_mut!((*self.0).msg) as *mut u8,
                n,
            )
        };
        self.get().msg_len.store(n, Ordering::Release);
        self.get().rule.store(f.rule as u32, Ordering::Release);
    }
    pub(crate) fn failure(&self) -> String {
        let n = self.get().msg_len.load(Ordering::Acquire).min(4096);
        String::from_utf8_lossy(&self.get().msg[..n]).into_owned()
    }
    pub(crate) fn clear(&self) {
        self.get().count.store(0, Ordering::Release);
        self.get().rule.store(0, Ordering::Release);
        self.get().msg_len.store(0, Ordering::Release);
    }
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Outcome {
    Pass,
    Broke(Rule, String),
    Crashed(i32),
    Hung,
    ChildError(i32),
}

impl Outcome {
    pub(crate) fn same_kind(&self, other: &Outcome) -> bool {
        match (self, other) {
            (Outcome::Broke(a, _), Outcome::Broke(b, _)) => a == b,
            (Outcome::Crashed(_), Outcome::Crashed(_)) => true,
            _ => std::mem::discriminant(self) == std::mem::discriminant(other),
        }
    }
    pub(crate) fn describe(&self) -> String {
        match self {
            Outcome::Pass => "passed".into(),
            Outcome::Broke(rule, msg) => format!("{rule:?}: {msg}"),
            Outcome::Crashed(sig) => format!("crashed with signal {sig}"),
            Outcome::Hung => "hung: killed after the time limit".into(),
            Outcome::ChildError(code) => format!("child exited with code {code}"),
        }
    }
}

pub(crate) enum Plan<'a> {
    /// Generate a sequence from this seed.
    Generate(u64),
    /// Replay these calls.
    Replay(&'a [Rec]),
}

/// The child's work: generate or replay, check, record.
pub(crate) fn child(t: &Target, plan: &Plan, shared: &SharedMap) -> Result<(), Fail> {
    let mut ex = Exec::new(t);
    {
        match plan {
            Plan::Generate(seed) => {
                let mut g = Rng(NormalRng::new(*seed));
                let len = 10 + g.below(MAX_CALLS - 40);
                for id in 0..len {
                    let (slot, call) = ex.generate(&mut g);
                    let rec = Rec {
                        id: id as u16,
                        slot: slot as u8,
                        call,
                    };
                    shared.push(rec);
                    ex.run(&rec)?;
                }
                for slot in 0..2 {
                    let rec = Rec {
                        id: (len + slot) as u16,
                        slot: slot as u8,
                        call: Call::Free,
                    };
                    shared.push(rec);
                    ex.run(&rec)?;
                }
            }
            Plan::Replay(recs) => {
                for rec in recs.iter() {
                    shared.push(*rec);
                    ex.run(rec)?;
                }
                ex.free_slot(0);
                ex.free_slot(1);
            }
        }
    }
    Ok(())
}

/// Runs one plan in a forked child with a time limit.
pub(crate) fn run_in_child(
    t: &Target,
    plan: &Plan,
    shared: &SharedMap,
    timeout: Duration,
) -> Outcome {
    shared.clear();
    // SAFETY: plain syscalls; the child only runs the fuzzer's code and the FMU, then _exits
    // (no destructors, no stdio of the test harness).
    unsafe {
        let pid = libc::fork();
        assert!(pid >= 0, "fork failed");
        if pid == 0 {
            let code = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                child(t, plan, shared)
            })) {
                Ok(Ok(())) => 0,
                Ok(Err(f)) => {
                    shared.set_failure(&f);
                    1
                }
                Err(_) => 2,
            };
            libc::_exit(code);
        }
        // Wait for the exit or the time limit: a pidfd becomes readable when the child exits
        // (Linux 5.3); without one, poll waitpid.
        let pidfd = libc::syscall(libc::SYS_pidfd_open, pid, 0) as i32;
        let deadline = Instant::now() + timeout;
        let mut status = 0i32;
        let hung = loop {
            if libc::waitpid(pid, &mut status, libc::WNOHANG) == pid {
                break false;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                libc::kill(pid, libc::SIGKILL);
                libc::waitpid(pid, &mut status, 0);
                break true;
            }
            if pidfd >= 0 {
                let mut pfd = libc::pollfd {
                    fd: pidfd,
                    events: libc::POLLIN,
                    revents: 0,
                };
                libc::poll(&mut pfd, 1, left.as_millis().clamp(1, 1000) as i32);
            } else {
                std::thread::sleep(Duration::from_micros(500));
            }
        };
        if pidfd >= 0 {
            libc::close(pidfd);
        }
        if hung {
            return Outcome::Hung;
        }
        if libc::WIFSIGNALED(status) {
            return Outcome::Crashed(libc::WTERMSIG(status));
        }
        match libc::WEXITSTATUS(status) {
            0 => Outcome::Pass,
            1 => {
                let rule = Rule::from_u32(shared.get().rule.load(Ordering::Acquire));
                rule.map_or(Outcome::ChildError(1), |r| {
                    Outcome::Broke(r, shared.failure())
                })
            }
            code => Outcome::ChildError(code),
        }
    }
}
