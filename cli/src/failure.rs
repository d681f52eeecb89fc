//! How the tool fails: [`Failure`] with its exit status, and the wording of
//! the library's errors in the terms of the command line (its flags, the
//! files named on it).

use dymesh_decoder::Error as DecodeError;
use dymesh_encoder::io::InputError;
use dymesh_encoder::{EncodeError, OptionError, Options};
use std::fmt;
use std::path::{Path, PathBuf};

/// A failure with its exit status: 2 for bad input, 1 for everything else.
pub(crate) enum Failure {
    BadInput(String),
    Other(String),
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::BadInput(m) | Failure::Other(m) => f.write_str(m),
        }
    }
}

impl From<InputError> for Failure {
    fn from(e: InputError) -> Self {
        Failure::BadInput(e.to_string())
    }
}

impl From<EncodeError> for Failure {
    fn from(e: EncodeError) -> Self {
        match e {
            EncodeError::Internal(_) => Failure::Other(e.to_string()),
            EncodeError::Option(o) => {
                Failure::BadInput(format!("invalid option: {}", flag_message(o)))
            }
            EncodeError::Unreachable { .. } => {
                Failure::BadInput(format!("{e} (try a larger --grid-bits or --basis)"))
            }
            _ => Failure::BadInput(e.to_string()),
        }
    }
}

/// An option error in the words of the command line.
fn flag_message(e: OptionError) -> String {
    match e {
        OptionError::Kg(_) => "--kg must be a positive number".into(),
        OptionError::ErrorBound(_) => "--error must be a positive number".into(),
        OptionError::NoClusters => "--clusters must be at least 1".into(),
        OptionError::TooManyClusters { max, .. } => format!("--clusters must be at most {max}"),
        OptionError::DistanceNorm(_) => "--distance-norm must be a number >= 1".into(),
        OptionError::GridBits(_) => format!(
            "--grid-bits must be between {} and {}",
            Options::GRID_BITS.start(),
            Options::GRID_BITS.end()
        ),
    }
}

/// An encoder error about the animation (its mesh or its coordinates),
/// naming the input files it came from.
pub(crate) fn about_inputs(inputs: &[PathBuf], e: EncodeError) -> Failure {
    match e {
        EncodeError::Connectivity(_) | EncodeError::Animation(_) => {
            let names: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
            Failure::BadInput(format!("{}: {e}", names.join(" + ")))
        }
        _ => Failure::from(e),
    }
}

pub(crate) fn bad_file(path: &Path, e: DecodeError) -> Failure {
    Failure::BadInput(format!("{}: {e}", path.display()))
}

pub(crate) fn write_failed(path: &Path, e: std::io::Error) -> Failure {
    Failure::Other(format!("{}: cannot write: {e}", path.display()))
}

pub(crate) fn read_dym(path: &Path) -> Result<Vec<u8>, Failure> {
    std::fs::read(path)
        .map_err(|e| Failure::BadInput(format!("{}: cannot read: {e}", path.display())))
}
