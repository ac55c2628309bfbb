//! What every section of the run config shares, whichever crate owns it: the error that
//! names the offending key and says what is allowed, and the range checks that write it.
//! A solver crate defines its own sections with these (`dem::settings`,
//! `fluid::settings`); `slurry-scene` composes them into the run's config.

/// A config that cannot be used: which key, and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// Dotted path of the offending key (empty if the whole file is wrong).
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl ConfigError {
    /// The error at `key` (a dotted path; empty for the whole file).
    pub fn new(key: &str, message: impl Into<String>) -> Self {
        Self {
            key: key.to_owned(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.key.is_empty() {
            write!(f, "config error: {}", self.message)
        } else {
            write!(f, "config error at '{}': {}", self.key, self.message)
        }
    }
}

impl std::error::Error for ConfigError {}

/// `v` must be a finite number (`unit` for the message).
pub fn finite(key: &str, v: f64, unit: &str) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("{v} is not a finite number {unit}"),
        ))
    }
}

/// `v` must be finite and above 0 (`what` it is, for the message).
pub fn positive(key: &str, v: f64, what: &str) -> Result<(), ConfigError> {
    finite(key, v, "")?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(key, format!("{v}: must be > 0 ({what})")))
    }
}

/// `v` must be finite and within `lo ..= hi` (`unit` for the message).
pub fn in_range(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), ConfigError> {
    finite(key, v, unit)?;
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("{v}: allowed {lo:e} ..= {hi:e} {unit}"),
        ))
    }
}
