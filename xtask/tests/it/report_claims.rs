//! The claims `docs/report.md` makes, checked on the numbers it prints (which
//! `report.rs` keeps current with the code): MP within its stds of the truth, its stds honest
//! in the Monte Carlo, SPS and RLS degrading with the levelling error while MP does not.

fn report() -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/report.md"),
    )
    .unwrap()
}

/// The rows of the first table after `heading`, as cells.
fn table(text: &str, heading: &str) -> Vec<Vec<String>> {
    let start = text
        .find(heading)
        .unwrap_or_else(|| panic!("no `{heading}`"));
    text[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

fn num(s: &str) -> f64 {
    s.trim()
        .parse()
        .unwrap_or_else(|_| panic!("`{s}` is not a number"))
}

/// `value ± std`.
fn with_std(s: &str) -> (f64, f64) {
    let (v, e) = s.split_once('±').unwrap_or_else(|| panic!("`{s}`"));
    (num(v), num(e))
}

#[test]
fn mp_is_within_its_stds_of_the_truth_and_sps_rls_are_not() {
    let rows = table(&report(), "**Table 4 shape");
    let params: Vec<&Vec<String>> = rows.iter().filter(|r| r[2].contains('±')).collect();
    assert_eq!(params.len(), 9);
    let mut sps_beyond = 0;
    for r in &params {
        let truth = num(&r[1]);
        let (mp, mp_std) = with_std(&r[6]);
        assert!(
            (mp - truth).abs() < 4.0 * mp_std,
            "{}: MP {mp} vs {truth} ({mp_std})",
            r[0]
        );
        let (sps, _) = with_std(&r[2]);
        if (sps - truth).abs() > 10.0 * mp_std {
            sps_beyond += 1;
        }
    }
    // The levelling error pulls SPS far beyond MP's precision on most parameters.
    assert!(sps_beyond >= 6, "{sps_beyond}");
}

#[test]
fn monte_carlo_stds_of_mp_are_honest() {
    let rows = table(&report(), "## 3. Monte Carlo");
    for r in &rows {
        let name = &r[0];
        // DD's variance factor takes the poses' scatter from before the denoising.
        if name == "mp/rd" || name == "mp/md" || name == "mp/dd" {
            for (c, cell) in r.iter().enumerate().take(7).skip(4) {
                let ratio = num(cell);
                assert!((0.75..1.3).contains(&ratio), "{name} column {c}: {ratio}");
            }
        }
    }
    assert!(rows.iter().any(|r| r[0] == "mp/md") && rows.iter().any(|r| r[0] == "mp/dd"));
}

#[test]
fn sps_and_rls_degrade_with_levelling_and_mp_does_not() {
    let rows = table(&report(), "## 4. Why SPS and RLS lose");
    assert!(rows.len() >= 4);
    let split = |s: &str| -> Vec<f64> { s.split('/').map(num).collect() };
    let mut last_sps = 0.0;
    let mp_check0 = split(&rows[0][4])[2];
    for r in &rows {
        let sps = split(&r[1]);
        let rls = split(&r[2]);
        let mp = split(&r[3]);
        let check = split(&r[4]);
        assert!(
            sps[0] > last_sps,
            "SPS bias error grows with levelling: {r:?}"
        );
        last_sps = sps[0];
        assert!(
            (rls[0] / sps[0] - 1.0).abs() < 0.2,
            "RLS follows SPS: {r:?}"
        );
        assert!(
            mp[0] < 5e-4,
            "MP bias error independent of levelling: {r:?}"
        );
        assert!(
            (check[2] / mp_check0 - 1.0).abs() < 0.01,
            "MP RMSE check: {r:?}"
        );
    }
    // Levelled perfectly, SPS is as good as MP (within a factor of two).
    let first = split(&rows[0][1]);
    assert!(first[0] < 2.0 * split(&rows[0][3])[0]);
}
