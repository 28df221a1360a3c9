//! What a win64 DLL needs at load time: the DLLs named in its PE import tables (the ordinary
//! import directory and the delay-load one). An FMU's DLL must load on a bare Windows: every
//! name has to be a library that Windows itself ships ([`is_windows_system_dll`]), never a
//! toolchain runtime such as `libgcc_s_seh-1.dll` or `libwinpthread-1.dll` that would have to
//! be shipped beside it.

fn u16_at(b: &[u8], off: usize) -> Result<u16, String> {
    b.get(off..off + 2)
        .map(|s| u16::from_le_bytes([s[0], s[1]]))
        .ok_or_else(|| format!("PE file truncated at {off}"))
}

fn u32_at(b: &[u8], off: usize) -> Result<u32, String> {
    b.get(off..off + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
        .ok_or_else(|| format!("PE file truncated at {off}"))
}

fn c_str(b: &[u8], off: usize) -> Result<String, String> {
    let rest = b.get(off..).ok_or("PE string out of range")?;
    let end = rest
        .iter()
        .position(|&c| c == 0)
        .ok_or("unterminated PE string")?;
    String::from_utf8(rest[..end].to_vec()).map_err(|_| "PE string is not UTF-8".to_owned())
}

/// Magic of the PE32+ optional header (64-bit images).
const PE32_PLUS: u16 = 0x20b;
/// Data directory indices (PE/COFF specification, "Optional Header Data Directories").
const IMPORT_DIRECTORY: usize = 1;
const DELAY_IMPORT_DIRECTORY: usize = 13;

/// Every DLL name the PE32+ image imports from, in table order (ordinary imports first).
pub fn imported_dlls(b: &[u8]) -> Result<Vec<String>, String> {
    if b.get(..2) != Some(b"MZ".as_slice()) {
        return Err("not a PE file (no MZ header)".to_owned());
    }
    let pe = u32_at(b, 0x3c)? as usize;
    if b.get(pe..pe + 4) != Some(b"PE\0\0".as_slice()) {
        return Err("not a PE file (no PE signature)".to_owned());
    }
    let coff = pe + 4;
    let sections = usize::from(u16_at(b, coff + 2)?);
    let optional = coff + 20;
    let optional_size = usize::from(u16_at(b, coff + 16)?);
    if u16_at(b, optional)? != PE32_PLUS {
        return Err("not a PE32+ (64-bit) image".to_owned());
    }
    let directories = u32_at(b, optional + 108)? as usize;
    // (VirtualAddress, VirtualSize, PointerToRawData) of each section.
    let table = optional + optional_size;
    let section_list = (0..sections)
        .map(|i| {
            let h = table + 40 * i;
            Ok((u32_at(b, h + 12)?, u32_at(b, h + 8)?, u32_at(b, h + 20)?))
        })
        .collect::<Result<Vec<_>, String>>()?;
    let offset_of = |rva: u32| -> Result<usize, String> {
        section_list
            .iter()
            .find(|(va, size, _)| rva >= *va && rva < va + size)
            .map(|(va, _, raw)| (rva - va + raw) as usize)
            .ok_or_else(|| format!("RVA {rva:#x} is in no section"))
    };
    let directory = |i: usize| -> Result<u32, String> {
        if i < directories {
            u32_at(b, optional + 112 + 8 * i)
        } else {
            Ok(0)
        }
    };
    let mut names = Vec::new();
    // IMAGE_IMPORT_DESCRIPTOR: 20 bytes, Name RVA at +12; IMAGE_DELAYLOAD_DESCRIPTOR: 32
    // bytes, DllNameRVA at +4. Both tables end with an all-zero entry.
    for (dir, entry_size, name_at) in [(IMPORT_DIRECTORY, 20, 12), (DELAY_IMPORT_DIRECTORY, 32, 4)]
    {
        let rva = directory(dir)?;
        if rva == 0 {
            continue;
        }
        let mut d = offset_of(rva)?;
        loop {
            let name = u32_at(b, d + name_at)?;
            if name == 0 {
                break;
            }
            names.push(c_str(b, offset_of(name)?)?);
            d += entry_size;
        }
    }
    Ok(names)
}

/// Whether `dll` is part of every Windows installation: KERNEL32, ntdll, the C runtimes that
/// ship with Windows (msvcrt, the Universal CRT's ucrtbase) and the `api-ms-win-*` API sets.
pub fn is_windows_system_dll(dll: &str) -> bool {
    let d = dll.to_ascii_lowercase();
    ["kernel32.dll", "ntdll.dll", "msvcrt.dll", "ucrtbase.dll"].contains(&d.as_str())
        || (d.starts_with("api-ms-win-") && d.ends_with(".dll"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn system_libraries_are_told_from_toolchain_runtimes() {
        for ok in [
            "KERNEL32.dll",
            "msvcrt.dll",
            "ntdll.dll",
            "api-ms-win-core-synch-l1-2-0.dll",
            "ucrtbase.dll",
        ] {
            assert!(is_windows_system_dll(ok), "{ok}");
        }
        for bad in [
            "libgcc_s_seh-1.dll",
            "libwinpthread-1.dll",
            "libstdc++-6.dll",
            "vcruntime140.dll",
        ] {
            assert!(!is_windows_system_dll(bad), "{bad}");
        }
    }

    #[test]
    fn rejects_what_is_not_a_pe32_plus_image() {
        assert!(imported_dlls(b"\x7fELF").is_err());
        let mut dos = vec![0u8; 0x80];
        dos[..2].copy_from_slice(b"MZ");
        dos[0x3c] = 0x40;
        assert!(imported_dlls(&dos).is_err());
    }
}
