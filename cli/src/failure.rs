//! How the tool fails: [`Failure`] with its exit status, and the wording of
//! the library's errors in the terms of the command line (its flags, the
//! files named on it).

use dymesh_decoder::Error as DecodeError;
use dymesh_encoder::error::{Change, Reached, Unreachable};
use dymesh_encoder::io::InputError;
use dymesh_encoder::{ClusterCount, EncodeError, OptionError, Options, Target};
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
            EncodeError::Internal(_) | EncodeError::Unverified { .. } => {
                Failure::Other(e.to_string())
            }
            EncodeError::Option(o) => {
                Failure::BadInput(format!("invalid option: {}", flag_message(o)))
            }
            EncodeError::Unreachable(u) => Failure::Other(unreachable_message(&u)),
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
        OptionError::SegmentFrames => "--segment-frames must be at least 1".into(),
    }
}

/// The target as given on the command line.
fn target_flag(t: Target) -> String {
    match t {
        Target::Kg(kg) => format!("--kg {kg}"),
        Target::ErrorBound(d) => format!("--error {d}"),
    }
}

/// An error figure in the target's measure.
fn error_words(t: Target, r: &Reached) -> String {
    match t {
        Target::Kg(_) => format!("KG {:.4} %", r.kg),
        Target::ErrorBound(_) => format!("{:.4e} average edge lengths", r.edge_error),
    }
}

/// One change of options as flags.
fn change_flag(c: &Change) -> String {
    match c {
        Change::GridBits(b) => format!("--grid-bits {b}"),
        Change::Clusters(ClusterCount::Auto) => "--clusters auto".into(),
        Change::Clusters(ClusterCount::Fixed(k)) => format!("--clusters {k}"),
        Change::BasisSize(None) => "dropping --basis".into(),
        Change::BasisSize(Some(n)) => format!("--basis {n}"),
    }
}

fn changes_flags(cs: &[Change]) -> String {
    cs.iter().map(change_flag).collect::<Vec<_>>().join(" and ")
}

/// "No setting reaches the target" in the words of the command line: the
/// target as given, the closest file measured and with what, and the
/// change of flags the encoder verified to reach it (it encoded and
/// measured that file), or the ones it tried in vain.
fn unreachable_message(u: &Unreachable) -> String {
    let t = u.target;
    let mut m = match t {
        Target::Kg(kg) => format!(
            "no setting reaches {} (KG error at most {kg} %)",
            target_flag(t)
        ),
        Target::ErrorBound(d) => format!(
            "no setting reaches {} (mean absolute error at most {d} average edge lengths)",
            target_flag(t)
        ),
    };
    match &u.closest {
        Some(c) => m.push_str(&format!(
            "; the smallest error reached is {} ({} cluster(s), basis sizes {:?}, {} bytes)",
            error_words(t, c),
            c.clusters,
            c.basis_sizes,
            c.bytes
        )),
        None => m.push_str("; no file could be built at all"),
    }
    match &u.suggestion {
        Some(s) => m.push_str(&format!(
            "; {} reaches it: {}, {} bytes (encoded and measured)",
            changes_flags(&s.changes),
            error_words(t, &s.reached),
            s.reached.bytes
        )),
        None if u.tried.is_empty() => {}
        None => {
            let tried: Vec<String> = u.tried.iter().map(|c| changes_flags(c)).collect();
            m.push_str(&format!("; tried in vain: {}", tried.join("; ")));
        }
    }
    m
}

/// An encoder error about the animation (its mesh, its coordinates, or a
/// target it cannot meet), naming the input files it came from.
pub(crate) fn about_inputs(inputs: &[PathBuf], e: EncodeError) -> Failure {
    let names: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
    match e {
        EncodeError::Connectivity(_) | EncodeError::Animation(_) => {
            Failure::BadInput(format!("{}: {e}", names.join(" + ")))
        }
        EncodeError::Unreachable(u) => Failure::Other(format!(
            "{}: {}",
            names.join(" + "),
            unreachable_message(&u)
        )),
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
