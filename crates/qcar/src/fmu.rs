//! `qcar fmu`: a damper file of any model packed as an FMI 2.0 Co-Simulation FMU — the
//! model description and the resource file of `qcar-fmu`, its `cdylib` as the binary, and a
//! documentation page — written atomically as one zip file.

use std::hash::{Hash, Hasher};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result, refuse};
use qcar_core::scenario::DamperSpec;
use qcar_fmu::spec::{Causality, FmuDamper, FmuSpec, Kind};

/// The file name of the FMU binary that `cargo build -p qcar-fmu` writes (Linux).
pub const LIBRARY_FILE: &str = "libqcar_fmu.so";

/// The environment variable that names the FMU binary to pack (else it is looked for beside
/// the `qcar` executable).
pub const LIBRARY_ENV: &str = "QCAR_FMU_LIBRARY";

/// The FMU damper of a resolved damper spec (`qcar_core::scenario::damper_from_file`'s),
/// the twin-tube with `law`.
pub fn fmu_damper(spec: &DamperSpec, law: damper::OrificeLaw) -> Result<FmuDamper> {
    Ok(match spec {
        DamperSpec::TwinTube { params } => FmuDamper::TwinTube {
            params: params.clone(),
            orifice_law: law,
        },
        DamperSpec::Linear { c_n_s_m } => FmuDamper::Linear { c_n_s_m: *c_n_s_m },
        DamperSpec::PiecewiseLinear(p) => FmuDamper::PiecewiseLinear(*p),
        DamperSpec::Map(m) => FmuDamper::Map {
            table: m.table.clone().ok_or_else(|| {
                Error::refused("the map damper has no table after reading its file")
            })?,
            interpolation: m.interpolation,
            rebound_scale: m.rebound_scale,
            compression_scale: m.compression_scale,
        },
        DamperSpec::File { path } => refuse!(
            "a damper file that names another damper file ({}): give that file to `qcar fmu`",
            path.display()
        ),
    })
}

/// The FMI model identifier of a damper file: `qcar_` and its stem, every character that is
/// not an ASCII letter, digit or `_` replaced by `_` (a C identifier and a file name).
pub fn model_identifier(damper_file: &Path) -> String {
    let stem = damper_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let clean: String = stem
        .chars()
        .take(64)
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("qcar_{clean}")
}

/// A GUID for `spec`'s content (its damper, tolerance and name, and qcar's version): the
/// same damper packed again gets the same GUID, another damper another.
pub fn guid_of(damper: &FmuDamper, model_name: &str, rtol: f64) -> String {
    let text = serde_json::to_string(&(damper, model_name, rtol, env!("CARGO_PKG_VERSION")))
        .unwrap_or_default();
    let word = |salt: u64| {
        let mut h = std::hash::DefaultHasher::new();
        salt.hash(&mut h);
        text.hash(&mut h);
        h.finish()
    };
    let (a, b) = (word(1), word(2));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// The FMU binary to pack: `explicit` (`--library`), else `from_env` (the file that
/// [`LIBRARY_ENV`] names, read by the caller), else [`LIBRARY_FILE`] in `exe_dir` (the
/// running executable's folder, where cargo puts both) or its `deps/`.
pub fn find_library(
    explicit: Option<&Path>,
    from_env: Option<&Path>,
    exe_dir: &Path,
) -> Result<PathBuf> {
    if let Some(p) = explicit {
        if !p.is_file() {
            refuse!("--library {}: no such file", p.display());
        }
        return Ok(p.to_path_buf());
    }
    if let Some(p) = from_env {
        if !p.is_file() {
            refuse!("{LIBRARY_ENV}={}: no such file", p.display());
        }
        return Ok(p.to_path_buf());
    }
    // (found beside the executable: cargo's own output, checked by check_library below)
    for candidate in [
        exe_dir.join(LIBRARY_FILE),
        exe_dir.join("deps").join(LIBRARY_FILE),
    ] {
        if candidate.is_file() {
            return Ok(candidate);
        }
    }
    refuse!(
        "the FMU binary {LIBRARY_FILE} is not in {} (build it with `cargo build --release -p \
         qcar-fmu`, or name it with --library or {LIBRARY_ENV})",
        exe_dir.display()
    )
}

/// An error unless `library` is an FMI 2.0 binary for Linux: an ELF shared object whose
/// dynamic symbol table defines `fmi2Instantiate` and `fmi2DoStep`.
/// `--library` given a JSON file, a Windows DLL or an executable (`/bin/true` is an ELF file)
/// would pack an FMU no host can load.
pub fn check_library(library: &Path) -> Result<()> {
    let not_fmu = |why: &str| -> Result<()> {
        refuse!(
            "{}: {why}; the FMU's binaries/linux64/ needs an FMI 2.0 Co-Simulation binary, a Linux \
             shared object such as libqcar_fmu.so (cargo build --release -p qcar-fmu)",
            library.display()
        )
    };
    let size = std::fs::metadata(library).map(|m| m.len()).unwrap_or(0);
    if size > MAX_LIBRARY_BYTES {
        return not_fmu(&format!("{size} bytes, more than {MAX_LIBRARY_BYTES}"));
    }
    let Ok(bytes) = std::fs::read(library) else {
        return not_fmu("it cannot be read");
    };
    if bytes.get(..4) != Some(b"\x7fELF") {
        return not_fmu("not an ELF file");
    }
    // e_type at byte 16 (little-endian on x86-64): 3 is ET_DYN, a shared object (or a
    // position-independent executable, which exports no fmi2 function: below)
    if bytes.get(16..18) != Some(&[3, 0]) {
        return not_fmu("an ELF file that is not a shared object");
    }
    let Some(exports) = elf64_exports(&bytes) else {
        return not_fmu("a shared object whose dynamic symbol table cannot be read (not ELF64)");
    };
    for name in ["fmi2Instantiate", "fmi2DoStep"] {
        if !exports.contains(&name.as_bytes()) {
            return not_fmu(&format!(
                "it exports no function {name} (an executable, or no FMI 2.0 binary)"
            ));
        }
    }
    Ok(())
}

/// The names of the symbols an ELF64 little-endian file defines in its dynamic symbol table
/// (`.dynsym`: what a host's `dlsym` finds), or `None` when the file's headers or the table
/// do not fit in it. Written out rather than with an ELF crate: these two tables of a format
/// fixed since the System V ABI are all the check reads, and a crate for them would be
/// compiled into every build of `qcar`.
fn elf64_exports(b: &[u8]) -> Option<Vec<&[u8]>> {
    // every offset is the file's own: checked arithmetic, so no header makes it overflow
    let bytes_at = |at: usize, n: usize| b.get(at..at.checked_add(n)?);
    let u16_at = |at: usize| Some(u16::from_le_bytes(bytes_at(at, 2)?.try_into().ok()?));
    let u32_at = |at: usize| Some(u32::from_le_bytes(bytes_at(at, 4)?.try_into().ok()?));
    let u64_at = |at: usize| {
        let v = u64::from_le_bytes(bytes_at(at, 8)?.try_into().ok()?);
        usize::try_from(v).ok()
    };
    // EI_CLASS 2 (64-bit) and EI_DATA 1 (little-endian)
    if b.get(4..6) != Some(&[2, 1]) {
        return None;
    }
    let (shoff, shentsize, shnum) = (
        u64_at(0x28)?,
        usize::from(u16_at(0x3a)?),
        usize::from(u16_at(0x3c)?),
    );
    let section = |i: usize| -> Option<(u32, u32, usize, usize, usize)> {
        let h = shoff.checked_add(i.checked_mul(shentsize)?)?;
        // sh_type, sh_link, sh_offset, sh_size, sh_entsize
        let field = |k: usize| h.checked_add(k);
        Some((
            u32_at(field(4)?)?,
            u32_at(field(40)?)?,
            u64_at(field(24)?)?,
            u64_at(field(32)?)?,
            u64_at(field(56)?)?,
        ))
    };
    const SHT_DYNSYM: u32 = 11;
    let (_, link, off, size, entsize) =
        (0..shnum).filter_map(section).find(|s| s.0 == SHT_DYNSYM)?;
    let (_, _, str_off, str_size, _) = section(link as usize)?;
    let strings = b.get(str_off..str_off.checked_add(str_size)?)?;
    let table = b.get(off..off.checked_add(size)?)?;
    let mut names = Vec::new();
    for sym in table.chunks_exact(entsize.max(24)) {
        let name = u32::from_le_bytes(sym[0..4].try_into().ok()?) as usize;
        let shndx = u16::from_le_bytes(sym[6..8].try_into().ok()?);
        // defined here (not SHN_UNDEF), a function or an object with a name
        if shndx != 0 && name > 0 {
            let rest = strings.get(name..)?;
            let end = rest.iter().position(|&c| c == 0)?;
            names.push(&rest[..end]);
        }
    }
    Some(names)
}

/// The largest FMU binary `qcar fmu` packs [bytes]: 256 MiB (`libqcar_fmu.so` is a few MB).
pub const MAX_LIBRARY_BYTES: u64 = 256 << 20;

/// An error if writing `out` would replace something else than an FMU: a device, a link, a
/// folder (`qcar_core::formats::atomic::refuse_non_regular`), or one of the command's own
/// inputs (the damper file, the binary).
pub fn check_out(out: &Path, inputs: &[&Path]) -> Result<()> {
    qcar_core::formats::atomic::refuse_non_regular(out)
        .map_err(|e| Error::System(e).for_arg(format!("--out {}", out.display())))?;
    if let Ok(target) = out.canonicalize() {
        for input in inputs {
            if input.canonicalize().is_ok_and(|i| i == target) {
                refuse!(
                    "--out {}: it is the input {}; allowed is a new file or an FMU to replace",
                    out.display(),
                    input.display()
                );
            }
        }
    }
    Ok(())
}

/// What [`write_fmu`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The FMU file.
    pub path: PathBuf,
    /// Its model identifier.
    pub model_identifier: String,
    /// Its GUID.
    pub guid: String,
    /// Number of variables (inputs, outputs, parameters).
    pub variables: usize,
}

/// Writes the FMU of `spec` with the binary `library` to `out` (atomically: a temporary file
/// beside it, renamed when complete).
pub fn write_fmu(
    spec: &FmuSpec,
    model_identifier: &str,
    library: &Path,
    out: &Path,
) -> Result<Written> {
    let binary =
        std::fs::read(library).map_err(|e| Error::io("read the FMU binary", library, e))?;
    let tool = format!("qcar {}", env!("CARGO_PKG_VERSION"));
    let xml = qcar_fmu::model_description(spec, model_identifier, &tool);
    let resource = serde_json::to_string_pretty(spec)?;
    let doc = documentation(spec, model_identifier);
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io("create the folder", dir, e))?;
    let tmp = tempfile::Builder::new()
        .prefix(&format!("{}fmu.", qcar_core::formats::atomic::TMP_PREFIX))
        .suffix(".fmu")
        .tempfile_in(dir)
        .map_err(|e| Error::io("write in", dir, e))?;
    {
        let mut zip = zip::ZipWriter::new(tmp.as_file());
        let deflate = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .unix_permissions(0o644);
        let files: [(String, &[u8], u32); 4] = [
            ("modelDescription.xml".into(), xml.as_bytes(), 0o644),
            (
                format!("binaries/linux64/{model_identifier}.so"),
                &binary,
                0o755,
            ),
            (
                format!("resources/{}", qcar_fmu::RESOURCE_FILE),
                resource.as_bytes(),
                0o644,
            ),
            ("documentation/index.html".into(), doc.as_bytes(), 0o644),
        ];
        let zip_error = |cause| Error::Zip {
            path: out.to_path_buf(),
            cause,
        };
        for (name, bytes, mode) in files {
            zip.start_file(name, deflate.unix_permissions(mode))
                .map_err(zip_error)?;
            zip.write_all(bytes)
                .map_err(|e| Error::io("write", out, e))?;
        }
        zip.finish().map_err(zip_error)?;
    }
    // readable by the host's user as any file of the umask 022 (a temporary file is 0600)
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644))
            .map_err(|e| Error::io("write", out, e))?;
    }
    // the persist error's source is its own io error: only that is kept, so it prints once
    tmp.persist(out)
        .map_err(|e| Error::io("write", out, e.error))?;
    Ok(Written {
        path: out.to_path_buf(),
        model_identifier: model_identifier.to_string(),
        guid: spec.guid.clone(),
        variables: spec.variables().len(),
    })
}

/// `text` escaped for HTML.
fn html(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The FMU's `documentation/index.html`: what the damper is, the sign conventions, the
/// variables with their units and start values, and how the step is computed.
fn documentation(spec: &FmuSpec, model_identifier: &str) -> String {
    let mut rows = String::new();
    for v in spec.variables() {
        let causality = match v.causality {
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Parameter => "parameter",
        };
        let kind = match v.kind {
            Kind::Real => "Real",
            Kind::Boolean => "Boolean",
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{causality}</td><td>{kind}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            html(&v.name),
            v.unit.unwrap_or("–"),
            v.start.map_or("–".to_string(), |s| format!("{s:?}")),
            html(&v.description)
        ));
    }
    format!(
        r#"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{name}: qcar damper FMU</title></head>
<body>
<h1>{name} — a qcar damper as an FMI 2.0 Co-Simulation FMU</h1>
<p>Model: {label}. Model identifier <code>{id}</code>, GUID <code>{guid}</code>.</p>
<h2>Conventions</h2>
<ul>
<li>SI units; pressures absolute.</li>
<li>The stroke <code>x</code> is the piston's displacement from mid-stroke, positive in extension
(rebound); <code>v = dx/dt</code>. Set both at every communication point.</li>
<li>The force <code>F</code> is positive in rebound (tension): the damper resists extension with
<code>F &gt; 0</code> and compression with <code>F &lt; 0</code>, and absorbs the energy of every cycle
(<code>F v</code> can be slightly negative just after a reversal, where the compressed oil gives a
little back).
Apply <code>+F</code> to pull the two ends together (a host whose strut force is positive in
compression uses <code>-F</code>).</li>
</ul>
<h2>Between communication points</h2>
<p>The stroke is continued from the inputs at the step's start as <code>v(t) = v_n + a (t - t_n)</code>,
<code>x(t) = x_n + v_n (t - t_n) + a (t - t_n)^2 / 2</code>, with <code>a</code> the host's input
derivative of <code>v</code> (<code>fmi2SetRealInputDerivatives</code>) or the difference of the last two
velocities set. The twin-tube's three chamber pressures are integrated over the step by qcar's
Rosenbrock method (Rodas4P2, relative tolerance <code>rtol</code>, absolute <code>rtol · p0</code>). A step
it cannot take, or a stroke beyond the damper's length, is an <code>fmi2Error</code> with the reason in
the log. Parameters are checked at <code>fmi2ExitInitializationMode</code>. A tolerance the host
gives in <code>fmi2SetupExperiment</code> is used only where it is tighter than <code>rtol</code>. A
step that takes a chamber pressure below 10 kPa absolute (where the oil would cavitate, outside
the model) returns <code>fmi2Warning</code> once, on entry.</p>
<h2>Variables</h2>
<table border="1" cellspacing="0" cellpadding="3">
<tr><th>name</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>
{rows}</table>
<p>Written by qcar {version}; the model is Ferdek &amp; Łuczko, <i>Modeling and analysis of a twin-tube
hydraulic shock absorber</i>, J. Theor. Appl. Mech. 50(2), 2012.</p>
</body></html>
"#,
        name = html(&spec.model_name),
        label = html(spec.damper.model_label()),
        id = html(model_identifier),
        guid = html(&spec.guid),
        version = env!("CARGO_PKG_VERSION"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A damaged or forged ELF header never panics the reader: offsets near `u64::MAX`, a
    /// section table past the file's end, an empty file.
    #[test]
    fn a_forged_elf_header_is_refused_not_a_panic() {
        let mut elf = vec![0u8; 64];
        elf[..6].copy_from_slice(b"\x7fELF\x02\x01");
        for shoff in [u64::MAX - 8, u64::MAX, 1 << 40, 60] {
            elf[0x28..0x30].copy_from_slice(&shoff.to_le_bytes());
            elf[0x3a..0x3c].copy_from_slice(&64u16.to_le_bytes());
            elf[0x3c..0x3e].copy_from_slice(&u16::MAX.to_le_bytes());
            assert_eq!(elf64_exports(&elf), None, "{shoff}");
        }
        assert_eq!(elf64_exports(&[]), None);
    }
}
