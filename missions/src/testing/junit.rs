//! JUnit XML for CI systems (`roomtour test --junit FILE`): one `testsuite` per test file, one
//! `testcase` per case, a `failure` with the mismatches for failing cases.

use std::fmt::Write as _;

/// One case's result.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The case's name.
    pub name: String,
    /// Wall-clock seconds.
    pub time_s: f64,
    /// The mismatches (empty: passed).
    pub failures: Vec<String>,
    /// The run's path, shown with a failure.
    pub details: String,
}

/// One test file's results.
#[derive(Debug, Clone)]
pub struct SuiteResult {
    /// The test file.
    pub name: String,
    /// Its cases.
    pub cases: Vec<CaseResult>,
}

/// `text` with the five XML special characters escaped, and control characters (not allowed
/// in XML 1.0) dropped.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' | '\t' | '\r' => out.push(c),
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out
}

/// The JUnit XML document of `suites`.
pub fn render(suites: &[SuiteResult]) -> String {
    let total: usize = suites.iter().map(|s| s.cases.len()).sum();
    let failed: usize = suites
        .iter()
        .flat_map(|s| &s.cases)
        .filter(|c| !c.failures.is_empty())
        .count();
    let time: f64 = suites.iter().flat_map(|s| &s.cases).map(|c| c.time_s).sum();
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<testsuites name=\"roomtour test\" tests=\"{total}\" failures=\"{failed}\" errors=\"0\" time=\"{time:.3}\">"
    );
    for s in suites {
        let f = s.cases.iter().filter(|c| !c.failures.is_empty()).count();
        let t: f64 = s.cases.iter().map(|c| c.time_s).sum();
        let _ = writeln!(
            out,
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{f}\" errors=\"0\" time=\"{t:.3}\">",
            escape(&s.name),
            s.cases.len()
        );
        for c in &s.cases {
            let head = format!(
                "    <testcase name=\"{}\" classname=\"{}\" time=\"{:.3}\"",
                escape(&c.name),
                escape(&s.name),
                c.time_s
            );
            if c.failures.is_empty() {
                let _ = writeln!(out, "{head}/>");
                continue;
            }
            let _ = writeln!(out, "{head}>");
            let _ = writeln!(
                out,
                "      <failure message=\"{}\">{}\n{}</failure>",
                escape(&c.failures[0]),
                escape(&c.failures.join("\n")),
                escape(&c.details)
            );
            let _ = writeln!(out, "    </testcase>");
        }
        let _ = writeln!(out, "  </testsuite>");
    }
    out.push_str("</testsuites>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup() {
        assert_eq!(escape("a<b & \"c\"\u{1}"), "a&lt;b &amp; &quot;c&quot;");
        let xml = render(&[SuiteResult {
            name: "t.yaml".into(),
            cases: vec![
                CaseResult {
                    name: "ok".into(),
                    time_s: 0.01,
                    failures: vec![],
                    details: String::new(),
                },
                CaseResult {
                    name: "bad <one>".into(),
                    time_s: 0.02,
                    failures: vec!["outcome: expected `a`, got `b`".into()],
                    details: "path: A=x".into(),
                },
            ],
        }]);
        assert!(xml.contains("tests=\"2\" failures=\"1\""), "{xml}");
        assert!(xml.contains("name=\"bad &lt;one&gt;\""), "{xml}");
        assert_eq!(xml.matches("<testcase ").count(), 2);
    }
}
