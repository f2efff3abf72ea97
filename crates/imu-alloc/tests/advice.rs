//! The allocator as a program's global allocator: large blocks carry the kernel's huge-page
//! advice (`hg` in the mapping's `VmFlags` of `/proc/self/smaps`), small ones do not, and
//! every block holds what was written to it.

#[global_allocator]
static ALLOCATOR: imu_alloc::HugePageAlloc = imu_alloc::HugePageAlloc;

/// The `VmFlags` of the mapping of this process that holds `address`.
#[cfg(target_os = "linux")]
fn vm_flags_at(address: usize) -> Vec<String> {
    mapping_at(address).1
}

/// The address range and the `VmFlags` of the mapping of this process that holds `address`.
#[cfg(target_os = "linux")]
fn mapping_at(address: usize) -> (std::ops::Range<usize>, Vec<String>) {
    let smaps = std::fs::read_to_string("/proc/self/smaps").expect("/proc/self/smaps");
    let mut inside = None;
    for line in smaps.lines() {
        let first = line.split_whitespace().next().unwrap_or("");
        if let Some((start, end)) = first.split_once('-')
            && let (Ok(start), Ok(end)) = (
                usize::from_str_radix(start, 16),
                usize::from_str_radix(end, 16),
            )
        {
            inside = (start..end).contains(&address).then_some(start..end);
        } else if let Some(range) = &inside
            && let Some(flags) = line.strip_prefix("VmFlags:")
        {
            let flags = flags.split_whitespace().map(str::to_owned).collect();
            return (range.clone(), flags);
        }
    }
    panic!("no mapping of this process holds {address:#x}");
}

#[cfg(target_os = "linux")]
#[test]
fn large_blocks_are_advised_as_huge_pages_and_small_ones_are_not() {
    if !std::path::Path::new("/sys/kernel/mm/transparent_hugepage").exists() {
        eprintln!("this kernel has no transparent huge pages: nothing to advise");
        return;
    }
    let advised = |address: usize| vm_flags_at(address).iter().any(|f| f == "hg");

    // One test function: the checks share the process's mappings, which tests running
    // beside each other would change.
    let small = vec![1u8; 1 << 20];
    assert!(
        !advised(small.as_ptr() as usize + (1 << 19)),
        "a 1 MiB block was advised"
    );

    let n = imu_alloc::LARGE_BLOCK_BYTES / 8 + 4096;
    let large: Vec<u64> = (0..n as u64).collect();
    let middle = large.as_ptr() as usize + n * 4;
    assert!(
        advised(middle),
        "a {} MiB block was not advised",
        (n * 8) >> 20
    );
    assert!(large.iter().enumerate().all(|(i, v)| *v == i as u64));

    let zeroed = vec![0.0_f64; n];
    assert!(advised(zeroed.as_ptr() as usize + n * 4));
    assert!(zeroed.iter().all(|v| *v == 0.0));

    // Grown past the threshold by reallocation: the block the growth ends in is advised,
    // and holds what was written before.
    let mut grown: Vec<u64> = Vec::with_capacity(16);
    for i in 0..(imu_alloc::LARGE_BLOCK_BYTES / 8 * 3) as u64 {
        grown.push(i);
    }
    assert!(advised(grown.as_ptr() as usize + grown.len() * 4));
    assert!(grown.iter().enumerate().all(|(i, v)| *v == i as u64));

    // The advice covers every page of a block, its first and last included: a block the
    // system allocator mapped on its own stays one mapping, which its reallocation moves
    // without a copy.
    for (what, first, bytes) in [
        ("allocated", large.as_ptr() as usize, large.len() * 8),
        ("grown", grown.as_ptr() as usize, grown.len() * 8),
    ] {
        let (range, flags) = mapping_at(first);
        assert!(
            flags.iter().any(|f| f == "hg") && range.contains(&(first + bytes - 1)),
            "the {what} block's first byte is in {range:x?} ({flags:?}), not in one advised \
             mapping with its last"
        );
    }
}

#[test]
fn blocks_of_any_alignment_hold_what_was_written() {
    #[repr(align(4096))]
    struct Page([u8; 4096]);
    let pages: Vec<Page> = (0..1200).map(|i| Page([i as u8; 4096])).collect();
    assert!((pages.as_ptr() as usize).is_multiple_of(4096));
    assert!(
        pages
            .iter()
            .enumerate()
            .all(|(i, p)| p.0.iter().all(|b| *b == i as u8))
    );
}

/// With `IMU_CALIB_HUGE_PAGES=0` no block is advised: checked in a process of this test
/// binary started with the variable set, running this test alone.
#[cfg(target_os = "linux")]
#[test]
fn the_variable_set_to_zero_turns_the_advice_off() {
    const NAME: &str = "the_variable_set_to_zero_turns_the_advice_off";
    if std::env::var_os(imu_alloc::OPT_OUT_VARIABLE).is_some_and(|v| v == "0") {
        let large = vec![1.0_f64; imu_alloc::LARGE_BLOCK_BYTES / 8 * 2];
        let flags = vm_flags_at(large.as_ptr() as usize + large.len() * 4);
        assert!(!flags.iter().any(|f| f == "hg"), "advised: {flags:?}");
        return;
    }
    if !std::path::Path::new("/sys/kernel/mm/transparent_hugepage").exists() {
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", NAME, "--nocapture", "--test-threads", "1"])
        .env(imu_alloc::OPT_OUT_VARIABLE, "0")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("1 passed"),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
