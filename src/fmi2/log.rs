//! Logging through the environment's logger, without heap allocation.
//!
//! Messages are formatted in Rust into a fixed stack buffer (truncated beyond
//! [`MESSAGE_CAPACITY`] bytes, marked with "..."), every '%' is doubled because the logger is
//! printf-like, every '#' is doubled because FMI 2.0 §2.1.5 reserves it for value references
//! (`#r12#`: none of our messages uses one, so every '#' is literal text, e.g. from a resource
//! location or a category name the environment passed), interior NULs are replaced, and the
//! string is passed with no variadic arguments.
//!
//! FMI 3.0's `fmi3LogMessageCallback` is neither printf-like nor given the instance name, and
//! FMI 3.0 has no `#r12#` syntax: its messages go out as formatted, with only NULs replaced and
//! the same truncation ([`MessageBuf::plain`]); a NULL callback logs nothing.
//!
//! Filtering (decided from FMI 2.0 §2.1.3/§2.1.5; the FMU's `documentation/index.html` lists
//! the categories):
//! * fmi2Error and fmi2Fatal messages are always sent: the standard ties these return codes to
//!   a logger call that has shown the message to the user.
//! * fmi2Warning and fmi2Discard messages are sent while debug logging is off (for the same
//!   reason), and, while it is on, only if their category is enabled.
//! * Debug messages (the `logCalls` trace of every call with its arguments) are sent only while
//!   their category is enabled.
//!
//! Which categories are enabled:
//! * `loggingOn = fmi2True` at fmi2Instantiate enables the status categories only
//!   ([`LogMask::STATUS`]: logStatusWarning, logStatusDiscard, logStatusError, logStatusFatal),
//!   not `logCalls`. §2.1.5 says only that debug logging "is enabled" there, not which
//!   categories; many importers (libcosim, OMSimulator) pass fmi2True by default, and a trace
//!   of every fmi2Get/Set/DoStep that nobody asked for costs several times the step itself.
//!   `loggingOn = fmi2False` disables every category (warnings, discards and errors are still
//!   sent, as above).
//! * fmi2SetDebugLogging(c, fmi2True, n > 0, categories) enables exactly the listed categories
//!   (`logAll` names all of them): naming `logCalls` is how an importer asks for the trace.
//! * fmi2SetDebugLogging(c, fmi2True, 0, NULL) enables every category, `logCalls` included:
//!   §2.1.5 says "If loggingOn = fmi2True and nCategories = 0, then all debug messages shall be
//!   output" (the Reference-FMUs do the same: every category of theirs on).
//! * fmi2SetDebugLogging(c, fmi2False, 0, NULL) disables every category;
//!   fmi2SetDebugLogging(c, fmi2False, n > 0, categories) disables the listed ones.
//! * fmi2Reset restores the categories given at instantiation.
//!
//! Cost: with a category disabled a message costs one test of a bit in the mask; the formatting
//! and the call of the environment's logger are out of line ([`Logger::log`] inlines only the
//! filter), so the `logCalls` trace of fmi2Get/Set/DoStep is one branch when it is off.

use super::types::*;
use std::ffi::CStr;
use std::fmt;

/// Bytes available for one message, including the terminating NUL.
pub const MESSAGE_CAPACITY: usize = 1024;

/// The declared log categories, as bit positions of [`LogMask`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Category {
    /// logStatusWarning.
    Warning = 0,
    /// logStatusDiscard.
    Discard = 1,
    /// logStatusError.
    Error = 2,
    /// logStatusFatal.
    Fatal = 3,
    /// logCalls.
    Calls = 4,
}

impl Category {
    /// NUL-terminated category name, as declared in LogCategories.
    pub fn c_name(self) -> &'static CStr {
        match self {
            Category::Warning => c"logStatusWarning",
            Category::Discard => c"logStatusDiscard",
            Category::Error => c"logStatusError",
            Category::Fatal => c"logStatusFatal",
            Category::Calls => c"logCalls",
        }
    }

    /// Parses a category name given to fmi2SetDebugLogging; `logAll` yields every bit.
    pub fn mask_of(name: &[u8]) -> Option<LogMask> {
        let all = [
            Category::Warning,
            Category::Discard,
            Category::Error,
            Category::Fatal,
            Category::Calls,
        ];
        if name == b"logAll" {
            return Some(LogMask::ALL);
        }
        all.iter()
            .find(|c| c.c_name().to_bytes() == name)
            .map(|c| LogMask(1 << *c as u8))
    }
}

/// Set of enabled debug categories.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogMask(pub u8);

impl LogMask {
    /// Every category.
    pub const ALL: LogMask = LogMask(0b1_1111);
    /// None (debug logging off).
    pub const NONE: LogMask = LogMask(0);
    /// The status categories (logStatusWarning, logStatusDiscard, logStatusError,
    /// logStatusFatal): what `loggingOn = fmi2True` at instantiation enables.
    pub const STATUS: LogMask = LogMask(0b0_1111);

    /// Whether `c` is enabled.
    #[inline(always)]
    pub fn has(self, c: Category) -> bool {
        self.0 & (1 << c as u8) != 0
    }
}

/// A fixed-capacity, NUL-terminated, '%'-escaping message buffer on the stack.
pub struct MessageBuf {
    buf: [u8; MESSAGE_CAPACITY],
    len: usize,
    truncated: bool,
    /// Double '%' and '#' (FMI 2.0's printf-like logger); FMI 3.0's logger takes the text as is.
    escape: bool,
}

impl Default for MessageBuf {
    fn default() -> Self {
        Self::new()
    }
}

impl MessageBuf {
    /// An empty buffer that escapes '%' and '#' (for FMI 2.0's printf-like logger).
    pub fn new() -> Self {
        Self {
            buf: [0; MESSAGE_CAPACITY],
            len: 0,
            truncated: false,
            escape: true,
        }
    }

    /// An empty buffer that keeps '%' and '#' as they are (FMI 3.0's logger is not printf-like
    /// and has no value-reference syntax).
    pub fn plain() -> Self {
        Self {
            escape: false,
            ..Self::new()
        }
    }

    fn push(&mut self, b: u8) -> bool {
        // Keep 4 bytes: "..." and the NUL.
        if self.len + 4 >= MESSAGE_CAPACITY {
            self.truncated = true;
            return false;
        }
        self.buf[self.len] = b;
        self.len += 1;
        true
    }

    /// The finished C string (with "..." appended if truncated).
    pub fn as_cstr(&mut self) -> &CStr {
        let mut end = self.len;
        if self.truncated {
            // Never cut a UTF-8 sequence (or a "%%" pair) in half.
            while end > 0 && (self.buf[end - 1] & 0xC0) == 0x80 {
                end -= 1;
            }
            if end > 0 && self.buf[end - 1] >= 0xC0 {
                end -= 1;
            }
            if let Some(&last) = self.buf[..end]
                .last()
                .filter(|&&b| self.escape && is_escaped(b))
            {
                let run = self.buf[..end]
                    .iter()
                    .rev()
                    .take_while(|&&b| b == last)
                    .count();
                if run % 2 == 1 {
                    end -= 1;
                }
            }
            self.buf[end..end + 3].copy_from_slice(b"...");
            end += 3;
        }
        self.buf[end] = 0;
        // The buffer holds no interior NUL (replaced on write) and ends with one.
        CStr::from_bytes_until_nul(&self.buf[..=end]).unwrap_or(c"")
    }

    /// The message text without escaping artefacts removed (for tests and diagnostics).
    pub fn raw(&self) -> &[u8] {
        &self.buf[..self.len]
    }
}

/// Bytes written twice: '%' (the logger is printf-like) and '#' (FMI 2.0 §2.1.5 reserves it
/// for value references, `#r12#`; a literal '#' is written "##").
fn is_escaped(b: u8) -> bool {
    b == b'%' || b == b'#'
}

impl fmt::Write for MessageBuf {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        for &b in s.as_bytes() {
            let ok = match b {
                b'%' | b'#' if self.escape => {
                    if self.len + 5 >= MESSAGE_CAPACITY {
                        self.truncated = true;
                        false
                    } else {
                        self.push(b) && self.push(b)
                    }
                }
                0 => self.push(b'?'),
                _ => self.push(b),
            };
            if !ok {
                return Ok(());
            }
        }
        Ok(())
    }
}

/// The logger function type inside [`fmi2CallbackLogger`].
pub type LoggerFn = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);

/// The logger function type of FMI 3.0 (`fmi3LogMessageCallback`): no instance name, not
/// printf-like.
pub type Fmi3LoggerFn = unsafe extern "C" fn(
    super::types3::fmi3InstanceEnvironment,
    super::types3::fmi3Status,
    super::types3::fmi3String,
    super::types3::fmi3String,
);

/// The environment's logging callback, by standard.
#[derive(Clone, Copy)]
pub enum LoggerCallback {
    /// FMI 2.0 `fmi2CallbackLogger` (printf-like, with the instance name).
    Fmi2(LoggerFn),
    /// FMI 3.0 `fmi3LogMessageCallback`; `None`: the importer gave none, nothing is logged.
    Fmi3(Option<Fmi3LoggerFn>),
}

/// The environment's logger and the instance's filter.
#[derive(Clone, Copy)]
pub struct Logger {
    f: LoggerCallback,
    env: fmi2ComponentEnvironment,
    /// Enabled debug categories; [`LogMask::NONE`]: debug logging off.
    pub mask: LogMask,
}

impl Logger {
    /// A logger calling `f` with `env`; `logging_on` enables the status categories
    /// ([`LogMask::STATUS`]), not `logCalls` (see the module docs).
    pub fn new(f: LoggerFn, env: fmi2ComponentEnvironment, logging_on: bool) -> Self {
        Self::with_callback(LoggerCallback::Fmi2(f), env, logging_on)
    }

    /// A logger for an FMI 3.0 instance (`f` may be NULL: nothing is logged).
    pub fn new_fmi3(
        f: Option<Fmi3LoggerFn>,
        env: fmi2ComponentEnvironment,
        logging_on: bool,
    ) -> Self {
        Self::with_callback(LoggerCallback::Fmi3(f), env, logging_on)
    }

    /// A logger calling `f` with `env`; `logging_on` enables the status categories.
    pub fn with_callback(
        f: LoggerCallback,
        env: fmi2ComponentEnvironment,
        logging_on: bool,
    ) -> Self {
        Self {
            f,
            env,
            mask: if logging_on {
                LogMask::STATUS
            } else {
                LogMask::NONE
            },
        }
    }

    /// Whether a message of `status` in `category` passes the filter (see the module docs).
    #[inline(always)]
    pub fn enabled(&self, status: fmi2Status, category: Category) -> bool {
        match status {
            fmi2Error | fmi2Fatal => true,
            fmi2Warning | fmi2Discard => self.mask == LogMask::NONE || self.mask.has(category),
            _ => self.mask.has(category),
        }
    }

    /// Whether the `logCalls` trace is on (one test of a bit).
    #[inline(always)]
    pub fn traces(&self) -> bool {
        self.mask.has(Category::Calls)
    }

    /// Formats and sends one message (no allocation) if it passes the filter; only the filter
    /// is inlined, the formatting is out of line ([`Logger::send`]).
    #[inline(always)]
    pub fn log(
        &self,
        instance_name: &CStr,
        status: fmi2Status,
        category: Category,
        args: fmt::Arguments<'_>,
    ) {
        if self.enabled(status, category) {
            self.send(instance_name, status, category, args);
        }
    }

    /// Formats and sends one message, unfiltered (no allocation).
    #[cold]
    #[inline(never)]
    pub fn send(
        &self,
        instance_name: &CStr,
        status: fmi2Status,
        category: Category,
        args: fmt::Arguments<'_>,
    ) {
        match self.f {
            LoggerCallback::Fmi2(f) => {
                let mut m = MessageBuf::new();
                let _ = fmt::write(&mut m, args);
                // SAFETY: `f` is the environment's logger given at instantiation; every string
                // argument is a valid NUL-terminated C string that outlives the call, and the
                // message contains no unescaped '%', so the printf-like logger reads no
                // variadic argument.
                unsafe {
                    f(
                        self.env,
                        instance_name.as_ptr(),
                        status,
                        category.c_name().as_ptr(),
                        m.as_cstr().as_ptr(),
                    );
                }
            }
            LoggerCallback::Fmi3(Some(f)) => {
                let mut m = MessageBuf::plain();
                let _ = fmt::write(&mut m, args);
                // SAFETY: `f` is the environment's fmi3LogMessageCallback; both strings are
                // valid NUL-terminated C strings that outlive the call.
                unsafe {
                    f(
                        self.env,
                        status as super::types3::fmi3Status,
                        category.c_name().as_ptr(),
                        m.as_cstr().as_ptr(),
                    );
                }
            }
            LoggerCallback::Fmi3(None) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fmt::Write;

    #[test]
    fn percent_is_doubled_and_nul_replaced() {
        let mut m = MessageBuf::new();
        write!(m, "50% of {} a\0b", 3).unwrap();
        assert_eq!(m.as_cstr().to_bytes(), b"50%% of 3 a?b");
    }

    #[test]
    fn plain_messages_keep_percent_and_hash() {
        let mut m = MessageBuf::plain();
        write!(m, "50% of 'arm#1' a\0b").unwrap();
        assert_eq!(m.as_cstr().to_bytes(), b"50% of 'arm#1' a?b");
    }

    #[test]
    fn hash_is_doubled() {
        let mut m = MessageBuf::new();
        write!(m, "instance 'arm#1' #r3#").unwrap();
        assert_eq!(m.as_cstr().to_bytes(), b"instance 'arm##1' ##r3##");
    }

    #[test]
    fn long_messages_are_truncated_without_splitting_escapes_or_utf8() {
        for filler in ["%", "#", "é", "x"] {
            let mut m = MessageBuf::new();
            for _ in 0..2000 {
                m.write_str(filler).unwrap();
            }
            let s = m.as_cstr().to_bytes().to_vec();
            assert!(s.len() < MESSAGE_CAPACITY);
            assert!(s.ends_with(b"..."));
            let body = &s[..s.len() - 3];
            assert!(std::str::from_utf8(body).is_ok());
            for c in [b'%', b'#'] {
                assert_eq!(body.iter().filter(|&&b| b == c).count() % 2, 0);
            }
        }
    }

    extern "C" fn ignore(
        _: fmi2ComponentEnvironment,
        _: fmi2String,
        _: fmi2Status,
        _: fmi2String,
        _: fmi2String,
    ) {
    }

    fn logger(logging_on: bool) -> Logger {
        type Fixed =
            extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);
        let f: Fixed = ignore;
        // SAFETY: the same argument passing as the variadic type when no variadic argument is
        // passed (the layer never passes one); these tests only filter, nothing is sent.
        let f = unsafe { std::mem::transmute::<Fixed, LoggerFn>(f) };
        Logger::new(f, std::ptr::null_mut(), logging_on)
    }

    #[test]
    fn logging_on_enables_the_status_categories_not_the_trace() {
        let on = logger(true);
        assert_eq!(on.mask, LogMask::STATUS);
        assert!(!on.traces());
        assert!(!on.enabled(fmi2OK, Category::Calls));
        for (status, category) in [
            (fmi2Warning, Category::Warning),
            (fmi2Discard, Category::Discard),
            (fmi2Error, Category::Error),
            (fmi2Fatal, Category::Fatal),
        ] {
            assert!(on.enabled(status, category), "{category:?}");
        }
    }

    #[test]
    fn logging_off_still_sends_warnings_discards_and_errors_but_no_trace() {
        let off = logger(false);
        assert_eq!(off.mask, LogMask::NONE);
        assert!(!off.traces());
        assert!(!off.enabled(fmi2OK, Category::Calls));
        assert!(off.enabled(fmi2Warning, Category::Warning));
        assert!(off.enabled(fmi2Discard, Category::Discard));
        assert!(off.enabled(fmi2Error, Category::Error));
        assert!(off.enabled(fmi2Fatal, Category::Fatal));
    }

    #[test]
    fn the_trace_is_on_only_with_logcalls_in_the_mask() {
        let mut l = logger(true);
        l.mask = Category::mask_of(b"logCalls").unwrap();
        assert!(l.traces() && l.enabled(fmi2OK, Category::Calls));
        // Only the listed categories: a warning is filtered, an error is not.
        assert!(!l.enabled(fmi2Warning, Category::Warning));
        assert!(l.enabled(fmi2Error, Category::Error));
        l.mask = LogMask::ALL;
        assert!(l.traces());
        assert_eq!(
            LogMask(LogMask::STATUS.0 | 1 << Category::Calls as u8),
            LogMask::ALL
        );
    }

    /// Counts how often it is formatted.
    struct Counted<'a>(&'a std::cell::Cell<u32>);

    impl fmt::Display for Counted<'_> {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            self.0.set(self.0.get() + 1);
            f.write_str("x")
        }
    }

    #[test]
    fn a_filtered_message_is_never_formatted() {
        let n = std::cell::Cell::new(0);
        let trace = |l: &Logger| {
            l.log(
                c"i",
                fmi2OK,
                Category::Calls,
                format_args!("{}", Counted(&n)),
            )
        };
        trace(&logger(true));
        assert_eq!(n.get(), 0, "the trace is off: nothing formatted");
        let mut l = logger(false);
        trace(&l);
        assert_eq!(n.get(), 0);
        l.mask = LogMask::ALL;
        trace(&l);
        assert_eq!(n.get(), 1, "the trace is on: formatted once");
    }

    #[test]
    fn category_names_parse() {
        assert_eq!(Category::mask_of(b"logAll"), Some(LogMask::ALL));
        assert_eq!(Category::mask_of(b"logStatusError"), Some(LogMask(1 << 2)));
        assert_eq!(Category::mask_of(b"logNothing"), None);
    }
}
