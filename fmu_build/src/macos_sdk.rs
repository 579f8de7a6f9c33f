//! A minimal macOS SDK for linking the darwin64 slices with LLVM's `ld64.lld`: just
//! `usr/lib/libSystem.tbd` (with libc and libm, which on macOS are libSystem too).
//!
//! Why: zig's Mach-O linker ignores `-exported_symbols_list`, so its dylibs export linker-made
//! and dependency symbols beside the FMI functions; `ld64.lld` honours the list and signs the
//! arm64 slice ad hoc, as macOS requires. It needs the text stubs of libSystem, which zig ships
//! (`lib/libc/darwin/libSystem.tbd`), but in a form LLVM's stub reader rejects: the umbrella
//! re-exports some forty `/usr/lib/system/*` libraries documented in the same file, and the
//! target lists name architectures it does not know (`arm64e.x1`). This module writes one
//! document instead: libSystem.B.dylib exporting every symbol of those libraries, for the two
//! targets we link. That is what a link against the real SDK records too: the symbols bind to
//! libSystem.B.dylib, which re-exports them at run time.
use std::path::{Path, PathBuf};

/// The targets we link, as the stubs name them; arm64e stubs serve arm64 (same symbols).
fn our_target(name: &str) -> Option<&'static str> {
    match name {
        "x86_64-macos" => Some("x86_64-macos"),
        "arm64-macos" | "arm64e-macos" => Some("arm64-macos"),
        _ => None,
    }
}

/// The export items (`- targets: [...]` with their symbol lists) of every document of `text`,
/// exported or re-exported (libsystem_c re-exports libsystem_platform's `_memcpy`), their target
/// lists cut to [`our_target`]; items for no target of ours are dropped.
fn export_items(text: &str) -> Result<Vec<String>, String> {
    let mut items: Vec<String> = Vec::new();
    for document in text.split("--- !tapi-tbd") {
        let mut in_exports = false;
        for line in document.lines() {
            if line.starts_with(|c: char| c.is_ascii_lowercase()) || line.starts_with("...") {
                in_exports = line.starts_with("exports:") || line.starts_with("reexports:");
                continue;
            }
            if !in_exports {
                continue;
            }
            if line.trim_start().starts_with("- ") {
                items.push(String::new());
            }
            let item = items.last_mut().ok_or_else(|| format!("an exports block begins with {line:?}, not an item"))?;
            item.push_str(line);
            item.push('\n');
        }
    }
    let mut kept = Vec::with_capacity(items.len());
    for item in items {
        let start = item.find("targets:").ok_or("an export item has no targets")?;
        let open = start + item[start..].find('[').ok_or("a target list has no [")?;
        let close = open + item[open..].find(']').ok_or("a target list has no ]")?;
        let mut targets: Vec<&str> = item[open + 1..close].split(',').filter_map(|t| our_target(t.trim())).collect();
        targets.sort_unstable();
        targets.dedup();
        if !targets.is_empty() {
            kept.push(format!("{}[ {} ]{}", &item[..open], targets.join(", "), &item[close + 1..]));
        }
    }
    Ok(kept)
}

fn flattened(text: &str) -> Result<String, String> {
    let items = export_items(text)?;
    if !items.iter().any(|item| item.contains(" _memcpy,")) {
        return Err("the libSystem stubs export no _memcpy: not the file expected".into());
    }
    let mut out = String::from(
        "--- !tapi-tbd\ntbd-version:     4\ntargets:         [ x86_64-macos, arm64-macos ]\n\
         install-name:    '/usr/lib/libSystem.B.dylib'\ncurrent-version: 1351\nexports:\n",
    );
    for item in items {
        out.push_str(&item);
    }
    out.push_str("...\n");
    Ok(out)
}

/// Writes the SDK under `dir` (once; again when zig's stubs change) from zig's `stubs`, and
/// returns its path. rustc takes it from SDKROOT only when the folder is named `MacOSX.sdk`.
pub fn prepare(dir: &Path, stubs: &Path) -> Result<PathBuf, String> {
    let text = std::fs::read_to_string(stubs).map_err(|e| format!("cannot read {}: {e}", stubs.display()))?;
    let sdk = dir.join("MacOSX.sdk");
    let lib = sdk.join("usr").join("lib");
    std::fs::create_dir_all(&lib).map_err(|e| format!("cannot create {}: {e}", lib.display()))?;
    let flat = flattened(&text).map_err(|e| format!("{}: {e}", stubs.display()))?;
    for name in ["libSystem.tbd", "libc.tbd", "libm.tbd"] {
        let path = lib.join(name);
        let current = std::fs::symlink_metadata(&path).ok().filter(|m| m.is_file()).and_then(|_| std::fs::read_to_string(&path).ok());
        if current.as_deref() != Some(flat.as_str()) {
            // Replace, never write through: an older layout had links to zig's own file here.
            let _ = std::fs::remove_file(&path);
            std::fs::write(&path, &flat).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
    }
    Ok(sdk)
}

#[cfg(test)]
mod tests {
    const STUBS: &str = "--- !tapi-tbd
tbd-version:     4
targets:         [ x86_64-macos, arm64e-macos, arm64e.x1-macos ]
install-name:    '/usr/lib/libSystem.B.dylib'
reexported-libraries:
  - targets:         [ x86_64-macos, arm64e-macos ]
    libraries:       [ '/usr/lib/system/libsystem_c.dylib' ]
exports:
  - targets:         [ x86_64-macos, arm64e-macos,
                       arm64e.x1-macos ]
    symbols:         [ R8289209$_close ]
...
--- !tapi-tbd
tbd-version:     4
targets:         [ x86_64-macos, arm64e-macos ]
install-name:    '/usr/lib/system/libsystem_c.dylib'
parent-umbrella:
  - targets:         [ x86_64-macos, arm64e-macos ]
    umbrella:        System
exports:
  - targets:         [ x86_64-maccatalyst, arm64e-maccatalyst ]
    symbols:         [ _catalyst_only ]
  - targets:         [ arm64e-macos, x86_64-macos, arm64-macos ]
    symbols:         [ _memset, _strlen ]
    weak-symbols:    [ _weak ]
reexports:
  - targets:         [ x86_64-macos, arm64e-macos ]
    symbols:         [ _bzero, _memcpy, _memmove ]
...
";

    #[test]
    fn one_document_with_every_library_symbol_for_our_targets() {
        let flat = super::flattened(STUBS).unwrap();
        assert_eq!(flat.matches("--- !tapi-tbd").count(), 1);
        assert!(!flat.contains("reexported-libraries") && !flat.contains("parent-umbrella"), "{flat}");
        assert!(flat.contains("_memset, _strlen") && flat.contains(" _memcpy,") && flat.contains("_weak") && flat.contains("R8289209$_close"), "{flat}");
        assert!(!flat.contains("_catalyst_only") && !flat.contains("arm64e") && !flat.contains("maccatalyst"), "{flat}");
        assert_eq!(flat.matches("[ arm64-macos, x86_64-macos ]").count(), 3, "{flat}");
    }

    #[test]
    fn other_files_are_refused() {
        assert!(super::flattened("--- !tapi-tbd\nexports:\n  - targets: [ x86_64-macos ]\n    symbols: [ _open ]\n").is_err());
    }
}
