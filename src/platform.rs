//! Which math library code path this process runs. Every run is deterministic,
//! but `sin`, `cos`, `exp` and `tanh` come from the platform's libm, and its
//! builds round the last bit differently: glibc on x86-64 picks, when the
//! program starts, an FMA build of them on CPUs with FMA and AVX2 and an SSE2/AVX
//! build otherwise (`GLIBC_TUNABLES=glibc.cpu.hwcaps=...` can force either). A
//! run that stays on its reference agrees across them to round-off; a run that
//! diverges amplifies the difference, so its crash time differs. The behaviour
//! fingerprint and `docs/results.md` therefore name the platform they hold on.

/// One line: architecture, OS, C library and libm code path, e.g.
/// `x86_64-linux, glibc 2.36, libm FMA path`.
pub fn math_platform() -> String {
    let mut s = format!("{}-{}", std::env::consts::ARCH, std::env::consts::OS);
    let Some(v) = glibc_version() else {
        return s;
    };
    s += &format!(", glibc {v}");
    let tunables = std::env::var("GLIBC_TUNABLES").unwrap_or_default();
    if tunables.contains("hwcaps") {
        // the CPU's features no longer decide glibc's choice
        s += &format!(", libm path as GLIBC_TUNABLES={tunables} sets it");
        return s;
    }
    #[cfg(target_arch = "x86_64")]
    {
        let fma = std::arch::is_x86_feature_detected!("fma")
            && std::arch::is_x86_feature_detected!("avx2");
        s += if fma {
            ", libm FMA path"
        } else {
            ", libm SSE2/AVX path (no FMA)"
        };
    }
    s
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn glibc_version() -> Option<String> {
    // SAFETY: gnu_get_libc_version returns a pointer to a static NUL-terminated string.
    let p = unsafe { libc::gnu_get_libc_version() };
    if p.is_null() {
        return None;
    }
    // SAFETY: non-null, static and NUL-terminated (above).
    let c = unsafe { std::ffi::CStr::from_ptr(p) };
    Some(c.to_string_lossy().into_owned())
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn glibc_version() -> Option<String> {
    None
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_platform_line_names_the_architecture_and_os() {
        let p = super::math_platform();
        assert!(p.starts_with(&format!(
            "{}-{}",
            std::env::consts::ARCH,
            std::env::consts::OS
        )));
        assert!(!p.contains('\n'), "{p}");
    }
}
