//! Where an encoding spends its time: [`StageTimes`], and the clock behind
//! it that times each stage through one `Clock::timed` call.

use serde::Serialize;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Where an encoding spent its time, in seconds, and how many candidate
/// files the rate control built and decoded.
///
/// The stages are wall-clock times of steps the encoder runs one after the
/// other (each may use every thread inside): `connectivity` (EdgeBreaker
/// coding and the permutation), `global_pca` (trajectories, the PCA of all
/// of them and their subspace coordinates), `clustering` (the clustering
/// method, repair and k-subspace refinement), `cluster_pca` (the PCA of
/// every cluster of every clustering tried) and `rate_search` (the search
/// over truncation levels and steps, building and decoding included).
/// `entropy_coding` and `decoding` are the time spent building candidate
/// files (quantisation and range coding) and decoding them to measure their
/// error, summed over the threads that did it: they are parts of
/// `rate_search` and may add up to more than its wall time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Connectivity and permutation coding.
    pub connectivity: f64,
    /// Global PCA and subspace coordinates.
    pub global_pca: f64,
    /// Clustering and refinement.
    pub clustering: f64,
    /// Cluster PCAs.
    pub cluster_pca: f64,
    /// Rate search (includes `entropy_coding` and `decoding`).
    pub rate_search: f64,
    /// Building candidate files, summed over threads.
    pub entropy_coding: f64,
    /// Decoding candidate files for their KG error, summed over threads.
    pub decoding: f64,
    /// Candidate files built.
    pub files_built: u64,
    /// Candidate files decoded.
    pub files_decoded: u64,
}

impl StageTimes {
    /// Adds `other`'s times and counts (the segments of one file).
    pub fn add(&mut self, other: &StageTimes) {
        self.connectivity += other.connectivity;
        self.global_pca += other.global_pca;
        self.clustering += other.clustering;
        self.cluster_pca += other.cluster_pca;
        self.rate_search += other.rate_search;
        self.entropy_coding += other.entropy_coding;
        self.decoding += other.decoding;
        self.files_built += other.files_built;
        self.files_decoded += other.files_decoded;
    }
}

/// A timed stage of the encoder (see [`StageTimes`]).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Stage {
    Connectivity,
    GlobalPca,
    Clustering,
    ClusterPca,
    RateSearch,
    /// Building one candidate file.
    Coding,
    /// Decoding one candidate file.
    Decoding,
}

const STAGES: usize = 7;

/// Nanoseconds and calls per [`Stage`], shared by the threads.
#[derive(Debug, Default)]
pub(crate) struct Clock {
    nanos: [AtomicU64; STAGES],
    calls: [AtomicU64; STAGES],
}

impl Clock {
    /// Runs `f`, adding its wall time and one call to `stage`.
    pub(crate) fn timed<T>(&self, stage: Stage, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        let ns = start.elapsed().as_nanos().min(u64::MAX as u128) as u64;
        self.nanos[stage as usize].fetch_add(ns, Ordering::Relaxed);
        self.calls[stage as usize].fetch_add(1, Ordering::Relaxed);
        out
    }

    /// The times so far.
    pub(crate) fn times(&self) -> StageTimes {
        let s = |st: Stage| self.nanos[st as usize].load(Ordering::Relaxed) as f64 * 1e-9;
        let calls = |st: Stage| self.calls[st as usize].load(Ordering::Relaxed);
        StageTimes {
            connectivity: s(Stage::Connectivity),
            global_pca: s(Stage::GlobalPca),
            clustering: s(Stage::Clustering),
            cluster_pca: s(Stage::ClusterPca),
            rate_search: s(Stage::RateSearch),
            entropy_coding: s(Stage::Coding),
            decoding: s(Stage::Decoding),
            files_built: calls(Stage::Coding),
            files_decoded: calls(Stage::Decoding),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timed_adds_time_and_calls_to_its_stage() {
        let clock = Clock::default();
        assert_eq!(clock.timed(Stage::Coding, || 7), 7);
        clock.timed(Stage::Coding, || {
            std::thread::sleep(std::time::Duration::from_millis(2))
        });
        clock.timed(Stage::Decoding, || ());
        let t = clock.times();
        assert_eq!((t.files_built, t.files_decoded), (2, 1));
        assert!(t.entropy_coding >= 0.002 && t.rate_search == 0.0, "{t:?}");
    }
}
