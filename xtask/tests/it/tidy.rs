//! Tidy checks over the whole workspace, run by `cargo test`.

use std::fs;
use std::path::{Path, PathBuf};

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the workspace root")
        .to_path_buf()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name();
        let name = name.to_string_lossy();
        if p.is_dir() {
            if name != "target" && !name.starts_with('.') {
                rust_files(&p, out);
            }
        } else if name.ends_with(".rs") {
            out.push(p);
        }
    }
}

/// Every `.rs` file opens with a `//!` module doc that says what it is for.
#[test]
fn every_rust_file_opens_with_a_module_doc() {
    let root = workspace_root();
    let mut files = Vec::new();
    for top in ["crates", "xtask"] {
        rust_files(&root.join(top), &mut files);
    }
    assert!(
        files.len() > 5,
        "tidy found only {} files: wrong root {}",
        files.len(),
        root.display()
    );
    let offenders: Vec<String> = files
        .iter()
        .filter(|p| {
            let text = fs::read_to_string(p).unwrap_or_default();
            !text.trim_start().starts_with("//!")
        })
        .map(|p| p.strip_prefix(&root).unwrap_or(p).display().to_string())
        .collect();
    assert!(
        offenders.is_empty(),
        "these files do not open with a `//!` doc: {offenders:?}"
    );
}

/// Library crates never print or exit: that is the command line's job.
#[test]
fn library_crates_do_not_print_or_exit() {
    let root = workspace_root();
    let mut offenders = Vec::new();
    for krate in LIBRARY_CRATES {
        let mut files = Vec::new();
        rust_files(&root.join("crates").join(krate).join("src"), &mut files);
        for f in files {
            let text = fs::read_to_string(&f).unwrap_or_default();
            for (i, line) in text.lines().enumerate() {
                let code = line.trim_start();
                if code.starts_with("//") {
                    continue;
                }
                if [
                    "println!(",
                    "eprintln!(",
                    "print!(",
                    "eprint!(",
                    "std::process::exit",
                    "dbg!(",
                ]
                .iter()
                .any(|bad| code.contains(bad))
                {
                    offenders.push(format!(
                        "{}:{}",
                        f.strip_prefix(&root).unwrap_or(&f).display(),
                        i + 1
                    ));
                }
            }
        }
    }
    assert!(
        offenders.is_empty(),
        "library code prints or exits at {offenders:?}"
    );
}

/// The dependency table of docs/ARCHITECTURE.md: every dependency of every crate (ours
/// and third-party) is named in its row; ours point one way (a library crate on none
/// beside or above it); the front ends depend on no crate of ours but `imu-calibrate`.
#[test]
fn dependencies_are_those_of_the_architecture_table() {
    let root = workspace_root();
    let text = fs::read_to_string(root.join("docs/ARCHITECTURE.md")).unwrap();
    let table = text
        .split("| crate | may depend on |")
        .nth(1)
        .expect("docs/ARCHITECTURE.md has the dependency table");
    let table = table.split("\n\n").next().unwrap();
    let mut rows = 0;
    for line in table.lines().filter(|l| l.starts_with("| `")) {
        let (krate, allowed) = line[3..].split_once("` | ").unwrap();
        let words: Vec<&str> = allowed
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '_'))
            .collect();
        let dir = if krate == "xtask" {
            root.join("xtask")
        } else {
            root.join("crates").join(krate)
        };
        let manifest: toml::Value =
            toml::from_str(&fs::read_to_string(dir.join("Cargo.toml")).unwrap()).unwrap();
        // The dependencies of every platform: `[dependencies]` and each
        // `[target.'cfg(..)'.dependencies]`.
        let mut deps = manifest
            .get("dependencies")
            .and_then(|d| d.as_table())
            .cloned()
            .unwrap_or_default();
        for platform in manifest
            .get("target")
            .and_then(|t| t.as_table())
            .into_iter()
            .flat_map(|t| t.values())
        {
            if let Some(more) = platform.get("dependencies").and_then(|d| d.as_table()) {
                deps.extend(more.clone());
            }
        }
        assert!(
            !deps.is_empty() || allowed.starts_with("nothing"),
            "{krate}: no dependencies read"
        );
        for name in deps.keys() {
            assert!(
                words.contains(&name.as_str()),
                "{krate} depends on {name}, which its row of docs/ARCHITECTURE.md does not name"
            );
        }
        if matches!(krate, "imu-cli" | "imu-py") {
            let ours: Vec<&String> = deps.keys().filter(|n| n.starts_with("imu-")).collect();
            assert_eq!(
                ours,
                ["imu-calibrate"],
                "{krate}: a front end of imu-calibrate alone"
            );
        }
        rows += 1;
    }
    assert_eq!(rows, 12, "a row for every crate of the workspace");
}

/// A library crate's code includes no file from outside its own folder, except in a
/// `#[cfg(doctest)]` item (doctests run from the workspace, never from the package). CI
/// packages the crates without building them (`cargo package --no-verify`); this is the
/// failure a build of the package alone would catch that the file list does not.
#[test]
fn library_code_includes_only_files_of_its_own_package() {
    let root = workspace_root();
    let mut offenders = Vec::new();
    let mut includes = 0;
    for krate in LIBRARY_CRATES.iter().chain(&["imu-cli"]) {
        let dir = root.join("crates").join(krate);
        let mut files = Vec::new();
        rust_files(&dir.join("src"), &mut files);
        for f in files {
            let text = fs::read_to_string(&f).unwrap_or_default();
            let lines: Vec<&str> = text.lines().collect();
            for (i, line) in lines.iter().enumerate() {
                for mac in ["include_str!(\"", "include_bytes!(\"", "include!(\""] {
                    let Some(at) = line.find(mac) else { continue };
                    includes += 1;
                    let rel = &line[at + mac.len()..];
                    let rel = &rel[..rel.find('"').unwrap_or(rel.len())];
                    let target = f.parent().unwrap().join(rel);
                    let inside = fs::canonicalize(&target)
                        .map(|t| t.starts_with(fs::canonicalize(&dir).unwrap()))
                        .unwrap_or(false);
                    let doctest_only = lines[..i]
                        .iter()
                        .rev()
                        .take_while(|l| {
                            l.trim_start().starts_with("#[") || l.trim_start().starts_with("///")
                        })
                        .any(|l| l.contains("#[cfg(doctest)]"));
                    if !inside && !doctest_only {
                        offenders.push(format!(
                            "{}:{} includes {rel}",
                            f.strip_prefix(&root).unwrap_or(&f).display(),
                            i + 1
                        ));
                    }
                }
            }
        }
    }
    assert!(
        includes > 0,
        "no include found: the check reads the wrong files"
    );
    assert!(
        offenders.is_empty(),
        "these includes leave the package (they build in the workspace, not from crates.io): {offenders:?}"
    );
}

/// No library message names a command-line flag: a library error or warning says which
/// setting would help ([`imu_calibrate::Hint`]) and each front end words it (a flag, a
/// Python keyword). Any `--word` (or `--{name}`, a flag formatted) outside a comment of a
/// library crate's source is a flag in a message.
#[test]
fn library_messages_name_no_flag() {
    let root = workspace_root();
    let mut offenders = Vec::new();
    let mut lines_seen = 0;
    for krate in LIBRARY_CRATES {
        let mut files = Vec::new();
        rust_files(&root.join("crates").join(krate).join("src"), &mut files);
        for f in files {
            let text = fs::read_to_string(&f).unwrap_or_default();
            for (i, line) in text.lines().enumerate() {
                if line.trim_start().starts_with("//") {
                    continue;
                }
                lines_seen += 1;
                let flag = line.match_indices("--").any(|(at, _)| {
                    line[at + 2..]
                        .chars()
                        .next()
                        .is_some_and(|c| c.is_ascii_lowercase() || c == '{')
                });
                if flag {
                    offenders.push(format!(
                        "{}:{}: {}",
                        f.strip_prefix(&root).unwrap_or(&f).display(),
                        i + 1,
                        line.trim()
                    ));
                }
            }
        }
    }
    assert!(lines_seen > 1000, "tidy read only {lines_seen} lines");
    assert!(
        offenders.is_empty(),
        "library code names flags (give the error a hint instead):\n{}",
        offenders.join("\n")
    );
}

/// The crates whose code is a library (every front end's, not the command line's).
const LIBRARY_CRATES: [&str; 8] = [
    "imu-model",
    "imu-threads",
    "imu-wavelet",
    "imu-lsq",
    "imu-io-oars",
    "imu-allan",
    "imu-plot",
    "imu-calibrate",
];

/// Unsafe code lives in `imu-alloc` alone: every other crate takes the workspace's lints,
/// which forbid it, and `imu-alloc`'s own lints deny it outside the items that allow it.
#[test]
fn unsafe_code_is_forbidden_outside_the_allocator() {
    let root = workspace_root();
    let workspace: toml::Value =
        toml::from_str(&fs::read_to_string(root.join("Cargo.toml")).unwrap()).unwrap();
    assert_eq!(
        workspace["workspace"]["lints"]["rust"]["unsafe_code"].as_str(),
        Some("forbid")
    );
    let members = workspace["workspace"]["members"].as_array().unwrap();
    assert_eq!(members.len(), 12);
    for member in members {
        let member = member.as_str().unwrap();
        let manifest: toml::Value =
            toml::from_str(&fs::read_to_string(root.join(member).join("Cargo.toml")).unwrap())
                .unwrap();
        let lints = &manifest["lints"];
        if member == "crates/imu-alloc" {
            assert_eq!(lints["rust"]["unsafe_code"].as_str(), Some("deny"));
            assert_eq!(
                lints["clippy"]["undocumented_unsafe_blocks"].as_str(),
                Some("deny")
            );
        } else {
            assert_eq!(
                lints.get("workspace").and_then(|w| w.as_bool()),
                Some(true),
                "{member}: [lints] workspace = true (which forbids unsafe code)"
            );
        }
    }
}
