//! XML text that both editions' `modelDescription.xml` writers share: attribute escaping, the
//! round-trip form of a Real, `<UnitDefinitions>`, `<LogCategories>`, `<DefaultExperiment>`.

use crate::fmu::description::UnitDef;
use crate::fmu::log::LOG_CATEGORIES;
use std::fmt::Write;

/// Escapes text for an XML attribute value (double-quoted).
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            // Other C0 controls are not allowed in XML 1.0 at all.
            c if (c as u32) < 0x20 => out.push('?'),
            c => out.push(c),
        }
    }
    out
}

/// An xs:double that round-trips: shortest representation, exponent form for very large or
/// small magnitudes.
pub fn real(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 {
        "0".into()
    } else if !(1e-4..1e7).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// `<UnitDefinitions>` (the same in FMI 2.0 and 3.0).
pub fn unit_definitions(out: &mut String, units: &[UnitDef]) {
    out.push_str("  <UnitDefinitions>\n");
    for u in units {
        let _ = write!(
            out,
            "    <Unit name=\"{}\">\n      <BaseUnit",
            escape(u.name)
        );
        for (n, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
            if e != 0 {
                let _ = write!(out, " {n}=\"{e}\"");
            }
        }
        out.push_str("/>\n");
        for (name, factor, offset) in u.display {
            let _ = writeln!(
                out,
                "      <DisplayUnit name=\"{}\" factor=\"{}\" offset=\"{}\"/>",
                escape(name),
                real(*factor),
                real(*offset)
            );
        }
        out.push_str("    </Unit>\n");
    }
    out.push_str("  </UnitDefinitions>\n");
}

/// `<LogCategories>`, the descriptions naming the functions of FMI version `prefix`
/// (`fmi2` or `fmi3`).
pub fn log_categories(out: &mut String, prefix: &str) {
    out.push_str("  <LogCategories>\n");
    for (name, desc) in LOG_CATEGORIES {
        let _ = writeln!(
            out,
            "    <Category name=\"{}\" description=\"{}\"/>",
            escape(name),
            escape(&desc.replace('@', prefix))
        );
    }
    out.push_str("  </LogCategories>\n");
}

/// `<DefaultExperiment>` of (start, stop, step).
pub fn default_experiment(out: &mut String, (t0, t1, h): (f64, f64, f64)) {
    let _ = writeln!(
        out,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
        real(t0),
        real(t1),
        real(h)
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_round_trip() {
        for x in [
            0.0,
            1.0,
            -2.5,
            1e-7,
            3.107e9,
            200.0 / 3.6,
            0.015,
            26.105e3,
            5e-324,
            1.7e308,
        ] {
            let s = real(x);
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
        }
        assert_eq!(
            escape("a<b & \"c\" 'd'"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;"
        );
    }
}
