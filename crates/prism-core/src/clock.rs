//! The pipeline's stopwatch. `std::time::Instant::now` panics on
//! `wasm32-unknown-unknown` (the target has no clock without JavaScript),
//! so there every step measures zero and the browser front end times the
//! steps itself; everywhere else this is `std::time::Instant`.

#[cfg(not(all(target_arch = "wasm32", target_os = "unknown")))]
pub(crate) use std::time::Instant;

#[cfg(all(target_arch = "wasm32", target_os = "unknown"))]
pub(crate) use no_clock::Instant;

#[cfg(all(target_arch = "wasm32", target_os = "unknown"))]
mod no_clock {
    use std::time::Duration;

    /// A point in time that cannot be read: every span measures zero.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Instant;

    impl Instant {
        pub(crate) fn now() -> Instant {
            Instant
        }

        pub(crate) fn elapsed(&self) -> Duration {
            Duration::ZERO
        }
    }
}
