//! Hostile files made by `vectors/make.rs` (`vectors/hostile/*.dym`, listed
//! in `vectors/hostile/files.txt` with the error each must give): the
//! regression tests of decoder findings that need a hand-made file. Each
//! must be refused with its error, never a panic.

mod common;

fn files() -> Vec<(String, String)> {
    include_str!("vectors/hostile/files.txt")
        .lines()
        .filter_map(|l| l.strip_prefix("file "))
        .map(|l| {
            let (name, error) = l.split_once(' ').unwrap();
            (name.to_string(), error.to_string())
        })
        .collect()
}

/// Decodes hostile file `name` and checks the error `files.txt` gives it.
fn refused(name: &str) {
    let (_, error) = files()
        .into_iter()
        .find(|f| f.0 == name)
        .unwrap_or_else(|| panic!("{name} is not in files.txt"));
    let bytes = common::read(&format!("hostile/{name}"));
    match common::checked(&bytes, &|| name.to_string()) {
        Err(e) => assert_eq!(e.to_string(), error, "{name}"),
        Ok(decoded) => panic!("{name} was not refused (decoded: {decoded})"),
    }
}

/// Finding: the sum of the cluster table's basis sizes (times 3F) was
/// accumulated in `usize` and checked only after the loop. On 32-bit
/// targets (armv7, wasm32) a crafted cluster table overflowed it: a panic
/// with overflow checks, and without them a sum wrapping to exactly the
/// header's basis size, after which a basis slice went out of range (a
/// panic). Now every partial sum is checked against the header's: the table
/// is `Corrupt { CLUS }` on every target. (Was in `tests/corruption.rs`,
/// built with the encoder.)
#[test]
fn cluster_basis_sizes_overflowing_32_bits_are_corrupt() {
    let bytes = common::read("hostile/clus-sum-overflow.dym");
    let info = dymesh_decoder::Info::parse(&bytes).expect("the header is within the limits");
    assert!(info.work_words() < 1 << 24, "{}", info.work_words());
    refused("clus-sum-overflow.dym");
}

/// Every hostile file is refused as `files.txt` says, and every file of
/// the directory is listed.
#[test]
fn every_hostile_file_is_refused() {
    let listed = files();
    for (name, _) in &listed {
        refused(name);
    }
    let mut on_disk: Vec<String> = std::fs::read_dir(common::vectors("hostile"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".dym"))
        .collect();
    on_disk.sort();
    let mut names: Vec<String> = listed.into_iter().map(|f| f.0).collect();
    names.sort();
    assert_eq!(on_disk, names);
}
