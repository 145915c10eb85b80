//! Decimal text to `f64`, correctly rounded, with a fast path for the common case.

/// Parse a decimal number, correctly rounded (the same bits as `str::parse`).
///
/// Fast path (Clinger): up to 19 significant digits with a value below 2^53 and
/// a decimal exponent within +-22 are exact as f64, so one multiplication or
/// division by an exact power of ten rounds correctly. Everything else (more
/// digits, large exponents, `inf`, `NaN`, malformed text) goes to std.
pub fn parse_number(cell: &[u8]) -> Option<f64> {
    const POW10: [f64; 23] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
        1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
    ];
    // Cells are cut at ASCII commas of valid UTF-8, so they are valid UTF-8 too.
    let slow = || std::str::from_utf8(cell).ok()?.parse().ok();
    let (negative, digits) = match cell.first() {
        Some(b'-') => (true, &cell[1..]),
        Some(b'+') => (false, &cell[1..]),
        _ => (false, cell),
    };
    let mut mantissa: u64 = 0;
    let mut significant = 0;
    let mut exponent: i64 = 0;
    let mut i = 0;
    let mut seen_digit = false;
    while i < digits.len() && digits[i].is_ascii_digit() {
        mantissa = mantissa
            .wrapping_mul(10)
            .wrapping_add(u64::from(digits[i] - b'0'));
        significant += usize::from(mantissa != 0);
        seen_digit = true;
        i += 1;
    }
    if i < digits.len() && digits[i] == b'.' {
        i += 1;
        while i < digits.len() && digits[i].is_ascii_digit() {
            mantissa = mantissa
                .wrapping_mul(10)
                .wrapping_add(u64::from(digits[i] - b'0'));
            significant += usize::from(mantissa != 0);
            exponent -= 1;
            seen_digit = true;
            i += 1;
        }
    }
    if i < digits.len() && (digits[i] == b'e' || digits[i] == b'E') {
        i += 1;
        let (sign, start) = match digits.get(i) {
            Some(b'-') => (-1, i + 1),
            Some(b'+') => (1, i + 1),
            _ => (1, i),
        };
        let mut e: i64 = 0;
        let mut j = start;
        while j < digits.len() && digits[j].is_ascii_digit() && e < 100_000 {
            e = e * 10 + i64::from(digits[j] - b'0');
            j += 1;
        }
        if j == start {
            return slow();
        }
        exponent += sign * e;
        i = j;
    }
    if !seen_digit
        || i != digits.len()
        || significant > 19
        || mantissa >= 1 << 53
        || exponent.abs() > 22
    {
        return slow();
    }
    let magnitude = mantissa as f64;
    let value = if exponent >= 0 {
        magnitude * POW10[exponent as usize]
    } else {
        magnitude / POW10[(-exponent) as usize]
    };
    Some(if negative { -value } else { value })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_number_parsing_matches_std_bit_for_bit() {
        let mut cases: Vec<String> = [
            "0",
            "-0",
            "+1",
            "1.",
            ".5",
            "-.5",
            "1e5",
            "1E-5",
            "2.5e+3",
            "123456789012345678",
            "9007199254740993",
            "1e22",
            "1e23",
            "4.9e-324",
            "1.7976931348623157e308",
            "0.1",
            "-3.0000001",
            "1e",
            "e5",
            ".",
            "-",
            "",
            "1.2.3",
            "1e5x",
            "inf",
            "-infinity",
            "NaN",
            "00012.50",
            "1_000",
            "0x10",
            "12345678901234567890123",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let digits = (x % 17) as usize + 1;
            let mantissa = x >> 11;
            let point = (x >> 5) as usize % (digits + 1);
            let mut text: String = format!("{mantissa:019}")[..digits].to_string();
            text.insert(point, '.');
            if x.is_multiple_of(3) {
                text = format!("-{text}e{}", (x >> 40) as i64 % 30 - 15);
            }
            cases.push(text);
        }
        for case in &cases {
            let want: Option<f64> = case.parse().ok();
            let got = parse_number(case.as_bytes());
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "`{case}`");
        }
    }
}
