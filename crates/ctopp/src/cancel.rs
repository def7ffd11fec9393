//! Cancelling a solve from another thread (Ctrl-C in Python, SIGINT in the CLI): a [`Cancel`]
//! token in [`SolveOptions`](crate::pipeline::SolveOptions) that the pipeline installs on its
//! thread for the solve, and [`checkpoint`], which the long loops (guarantee rounds, SCP
//! iterations, interior-point iterations, reachability passes) call to stop with
//! [`Error::Cancelled`]. Installing it per thread keeps the token out of every solver's and
//! strategy's signature; the library runs a solve on the thread that called it.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::error::{Error, Result};

/// A shared flag: set it ([`Cancel::cancel`]) from any thread, and the solve it was given to
/// returns [`Error::Cancelled`] at its next check. Clones share the flag.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

/// Tokens compare equal: a token says nothing about what is solved (so options with different
/// tokens are the same options).
impl PartialEq for Cancel {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Cancel {
    /// A token not set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks the solve to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether [`Cancel::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Makes this the token [`checkpoint`] reads on this thread until the guard is dropped
    /// (the previous one is restored then).
    pub fn install(&self) -> Installed {
        let previous = CURRENT.with(|c| c.replace(Some(self.clone())));
        Installed { previous }
    }
}

thread_local! {
    static CURRENT: RefCell<Option<Cancel>> = const { RefCell::new(None) };
}

/// The installation of a token on a thread ([`Cancel::install`]); dropping it restores the
/// previous token.
#[derive(Debug)]
pub struct Installed {
    previous: Option<Cancel>,
}

impl Drop for Installed {
    fn drop(&mut self) {
        let previous = self.previous.take();
        CURRENT.with(|c| *c.borrow_mut() = previous);
    }
}

/// [`Error::Cancelled`] if the token installed on this thread is set; `Ok` without one.
pub fn checkpoint() -> Result<()> {
    let cancelled = CURRENT.with(|c| c.borrow().as_ref().is_some_and(Cancel::is_cancelled));
    match cancelled {
        true => Err(Error::Cancelled),
        false => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_token_stops_only_while_installed() {
        let token = Cancel::new();
        assert!(checkpoint().is_ok());
        {
            let _installed = token.install();
            assert!(checkpoint().is_ok());
            token.clone().cancel();
            assert!(matches!(checkpoint(), Err(Error::Cancelled)));
        }
        assert!(checkpoint().is_ok(), "the guard uninstalls it");
    }
}
